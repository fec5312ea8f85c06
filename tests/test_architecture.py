"""The package's structure: data flows one way (docs/ARCHITECTURE.md). Imports are read from the
source, those inside functions included:

- no import cycle among trgo_jax's modules;
- the study's three parts import one way: ``core`` imports neither ``run`` nor ``analyse``, and
  neither of those two reaches the other, directly or through any other module;
- the library never imports the study scripts, the benchmarks or the offline tooling;
- no module of the package, the entry points (``experiments/``), the benchmarks or the tools is
  over ``MAX_LINES`` (350) lines, and no function of the study takes more than three positional
  parameters.

``python -m tests.test_architecture`` prints the layout: every folder of the package, the entry
points, the benchmarks and the tools with its modules and their lines, the modules over
``MAX_LINES``, then the imports between the study's parts.
"""

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "trgo_jax"
STUDY = "trgo_jax.study"
PARTS = ("core", "run", "analyse")
# the parts of the study each part may import
ALLOWED = {"core": set(), "run": {"core"}, "analyse": {"core"}}
MAX_LINES = 350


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


def graph(top_level_only: bool = False) -> dict[str, set[str]]:
    """Module -> the package's modules it imports (at any depth of its code unless
    ``top_level_only``). A module's own enclosing packages are left out: importing
    ``trgo_jax.moea.registry`` runs ``trgo_jax/moea/__init__.py`` first, which is how packages
    work, not a dependency of the module on its parent."""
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


def part(module: str) -> str | None:
    """The study part a module belongs to ("core", "run", "analyse"), or None."""
    rest = module.removeprefix(STUDY + ".")
    head = rest.split(".")[0]
    return head if rest != module and head in PARTS else None


def reachable(g: dict[str, set[str]], start: str) -> set[str]:
    """Every module ``start`` imports, directly or through others."""
    seen, todo = set(), [start]
    while todo:
        for n in g[todo.pop()] - seen:
            seen.add(n)
            todo.append(n)
    return seen


def part_edges(g: dict[str, set[str]]) -> dict[tuple[str, str], list[tuple[str, str]]]:
    """(importing part, imported part) -> the (module, module) imports between two parts."""
    out: dict = {}
    for m, deps in sorted(g.items()):
        for d in sorted(deps):
            if part(m) and part(d) and part(m) != part(d):
                out.setdefault((part(m), part(d)), []).append((m, d))
    return out


def module_sizes() -> dict[str, int]:
    """Lines of every Python file of the package, the entry points, benchmarks and tools."""
    root = PKG.parent
    return {str(p.relative_to(root)): len(p.read_text().splitlines())
            for d in ("trgo_jax", "experiments", "benchmarks", "tools") for p in sorted((root / d).rglob("*.py"))}


def test_the_cycle_finder_finds_a_cycle():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_cycle_among_the_packages_modules():
    g = graph()
    assert len(g) > 30  # the walk found the package
    assert _cycle(g) is None, " -> ".join(_cycle(g))


def test_no_import_cycle_among_the_study_modules():
    g = {m: {d for d in deps if d.startswith(STUDY)} for m, deps in graph().items() if m.startswith(STUDY)}
    assert _cycle(g) is None, " -> ".join(_cycle(g))


def test_the_study_parts_import_one_way():
    g = graph()
    assert {part(m) for m in g} >= set(PARTS)
    backward = {edge: pairs for edge, pairs in part_edges(g).items() if edge[1] not in ALLOWED[edge[0]]}
    assert not backward
    for m in g:  # nor through any module outside the study (viz, say)
        if part(m):
            reached = {part(d) for d in reachable(g, m)} - {None, part(m)}
            assert reached <= ALLOWED[part(m)], (m, sorted(reached))


def test_the_library_imports_no_script_benchmark_or_tool():
    for path in PKG.rglob("*.py"):
        bad = {i for i in _imports(path, top_level_only=False)
               if i.split(".")[0] in ("experiments", "benchmarks", "tools")}
        assert not bad, (path.name, bad)


def over_limit() -> dict[str, int]:
    """The modules over ``MAX_LINES`` lines, with their lines."""
    return {p: n for p, n in module_sizes().items() if n > MAX_LINES}


def test_no_module_is_over_the_line_limit():
    """One concern per module: every module of the package, the entry points, the benchmarks and
    the tools at most ``MAX_LINES`` lines."""
    sizes = module_sizes()
    assert len(sizes) > 60 and {p.split("/")[0] for p in sizes} >= {"trgo_jax", "experiments", "benchmarks"}
    assert not over_limit()


def test_no_study_function_takes_more_than_three_positional_parameters():
    """Beyond the third, a study function's parameters are keyword-only (``self`` not counted)."""
    wide = []
    for path in sorted((PKG / "study").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                names = [a.arg for a in node.args.posonlyargs + node.args.args]
                n = len(names) - (bool(names) and names[0] in ("self", "cls"))
                if n > 3:
                    wide.append(f"{_module(path)}.{node.name}: {n}")
    assert not wide


def layout() -> str:
    """Every folder of the package, the entry points, the benchmarks and the tools with its modules
    and their lines, the modules over ``MAX_LINES``, then the study's part edges."""
    sizes = module_sizes()
    packages: dict[str, list[str]] = {}
    for p in sizes:
        packages.setdefault(str(Path(p).parent), []).append(p)
    lines = []
    for pkg in sorted(packages):
        files = sorted(packages[pkg])
        lines.append(f"{pkg}/  ({len(files)} modules, {sum(sizes[f] for f in files)} lines)")
        lines += [f"  {sizes[f]:5d}  {Path(f).name}" for f in files]
    over = over_limit()
    lines += ["", f"modules over {MAX_LINES} lines: " + (", ".join(f"{p} ({n})" for p, n in over.items()) or "none")]
    lines += ["", "imports between the study's parts (importer -> imported: module pairs):"]
    for (a, b), pairs in sorted(part_edges(graph()).items()):
        lines.append(f"  {a} -> {b}: {len(pairs)}")
        lines += [f"      {m.removeprefix(STUDY + '.')} -> {d.removeprefix(STUDY + '.')}" for m, d in pairs]
    return "\n".join(lines)


if __name__ == "__main__":
    print(layout())
