"""Where a benchmark writes its results, and how.

- By default into ``runs/benchmarks/NAME.{json,md}``: a run never overwrites the result files
  committed under ``benchmarks/results/`` (which the docs quote) unless ``--out`` names them.
- Every row is saved as it finishes (:class:`Results`), atomically, so an interrupted run keeps
  what it measured.
- A missing optional dependency stops the run before any work with one line naming the extra
  that brings it (:func:`require`).
- The benchmarks of the algorithms against pymoo share their command line's common part
  (:func:`algorithm_args`).
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from pathlib import Path

from trgo_jax.study.core.integrity import write_text

DEFAULT_DIR = Path("runs") / "benchmarks"


def out_path(out: str | None, name: str) -> Path:
    """The results path without suffix: ``--out`` as given, else ``runs/benchmarks/NAME``."""
    return Path(out) if out else DEFAULT_DIR / name


def require(module: str, extra: str = "bench", instead: str | None = None) -> None:
    """Exit (status 2) with one line when ``module`` cannot be imported: it comes with the
    ``[extra]`` extra; ``instead`` names an option that runs without it."""
    try:
        importlib.import_module(module)
    except ImportError:
        alt = f", or pass {instead} to run without it" if instead else ""
        sys.exit(f'error: {module} is not installed; it comes with the {extra} extra: pip install -e ".[{extra}]"{alt}')


def algorithm_args(doc: str, out_default: str, argv, pymoo_rows=lambda args: True, **options) -> argparse.Namespace:
    """The parsed command line of a benchmark of the registered algorithms against pymoo: ``doc``
    as its help, ``options`` (option name -> ``add_argument`` keywords), ``--algorithms``
    (comma-separated registered names, default all three), ``--no-pymoo`` (leave out the pymoo
    rows) and ``--out`` (default ``runs/benchmarks/OUT_DEFAULT``). Exits as :func:`require` does
    when the pymoo rows are wanted (``pymoo_rows(args)`` and no ``--no-pymoo``) without pymoo."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    for name, kw in options.items():
        ap.add_argument(f"--{name}", **kw)
    ap.add_argument("--algorithms", default="nsga2,rmmeda,mopso")
    ap.add_argument("--no-pymoo", action="store_true")
    ap.add_argument("--out", default=None, help=f"results path without suffix (default runs/benchmarks/{out_default})")
    args = ap.parse_args(argv)
    if not args.no_pymoo and pymoo_rows(args):
        require("pymoo", instead="--no-pymoo")
    return args


class Results:
    """A benchmark's results: a JSON record plus its Markdown rendering, both rewritten
    (atomically) each time a row is added.

    ``record``: the JSON object (device, command, and a list per section of rows);
    ``to_markdown(record) -> str``.
    """

    def __init__(self, path: Path, record: dict, to_markdown):
        self.path = Path(path)
        self.record = record
        self.to_markdown = to_markdown
        self.path.parent.mkdir(parents=True, exist_ok=True)

    def add(self, section: str, row: dict) -> None:
        self.record.setdefault(section, []).append(row)
        self.save()

    def save(self) -> None:
        write_text(self.path.with_suffix(".json"), json.dumps(self.record, indent=1) + "\n", record=False)
        write_text(self.path.with_suffix(".md"), self.to_markdown(self.record), record=False)

    def done(self) -> None:
        """Print the Markdown and where the files are."""
        self.save()
        print(self.to_markdown(self.record))
        print(f"wrote {self.path.with_suffix('.json')} and {self.path.with_suffix('.md')}", file=sys.stderr)
