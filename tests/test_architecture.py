"""The package's structure: data flows one way. No import cycle among trgo_jax's modules, and the
library never imports the study scripts, the benchmarks or the offline tooling."""

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "trgo_jax"


def _module(path: Path) -> str:
    """Dotted name of a file of the package."""
    parts = path.relative_to(PKG.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path, top_level_only: bool) -> set[str]:
    """Modules ``path`` imports: ``from a import b`` counts as ``a.b`` where that is a module,
    else as ``a``."""
    tree = ast.parse(path.read_text())
    here = _module(path)
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    nodes = tree.body if top_level_only else ast.walk(tree)
    out = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            for a in node.names:
                sub = f"{base}.{a.name}"
                out.add(sub if sub in MODULES else base)
    return out


MODULES = {_module(p): p for p in PKG.rglob("*.py")}


def graph(top_level_only: bool = True) -> dict[str, set[str]]:
    """Module -> the package's modules it imports. A module's own enclosing packages are left out:
    importing ``trgo_jax.moea.registry`` runs ``trgo_jax/moea/__init__.py`` first, which is how
    packages work, not a dependency of the module on its parent."""
    return {m: {i for i in _imports(p, top_level_only)
                if i in MODULES and i != m and not m.startswith(i + ".")}
            for m, p in MODULES.items()}


def _cycle(g: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for n in sorted(g[m]):
            if state.get(n) == 1:
                return stack[stack.index(n):] + [n]
            if n not in state and (c := visit(n)):
                return c
        state[m] = 2
        stack.pop()
        return None

    for m in sorted(g):
        if m not in state and (c := visit(m)):
            return c
    return None


def test_no_import_cycle_among_the_packages_modules():
    g = graph(top_level_only=True)
    assert len(g) > 30  # the walk found the package
    assert _cycle(g) is None, " -> ".join(_cycle(g))


def test_the_cycle_finder_finds_a_cycle():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


def test_the_library_imports_no_script_benchmark_or_tool():
    for path in PKG.rglob("*.py"):
        bad = {i for i in _imports(path, top_level_only=False)
               if i.split(".")[0] in ("experiments", "benchmarks", "tools")}
        assert not bad, (path.name, bad)


MAX_LINES = 400


def test_no_module_is_over_400_lines():
    """One concern per module: `python -m tests.test_architecture` prints the table of sizes."""
    sizes = module_sizes()
    assert len(sizes) > 60
    assert not {p: n for p, n in sizes.items() if n > MAX_LINES}


def module_sizes() -> dict[str, int]:
    """Lines of every Python file of the package, the entry points, benchmarks and tools."""
    root = PKG.parent
    return {str(p.relative_to(root)): len(p.read_text().splitlines())
            for d in ("trgo_jax", "experiments", "benchmarks", "tools") for p in sorted((root / d).rglob("*.py"))}


if __name__ == "__main__":
    for path, n in sorted(module_sizes().items(), key=lambda kv: -kv[1]):
        print(f"{n:5d}  {path}")
