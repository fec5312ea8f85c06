"""``trgo publish RUN DEST``: a run folder's results in the compact form a repository keeps.

DEST receives what the report needs and nothing else: ``config.yaml``, the JSON twin of every
finished cell and source run (``cells/*.json``, ``source/*.json``: histories, identity, costs
and the final population's objectives, about a twentieth of the ``.npz``), the throughput records,
and the report rebuilt there (``report.md``, ``summary.csv``, ``plots/``). ``trgo report DEST``
rebuilds the same report from DEST alone. Every file is verified before it is copied; a run
folder with unfinished units is refused unless ``--partial`` is given (the report then says how
many cells it holds).
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

from . import integrity
from .runfolder import RunFolder
from .throughput import FOLDER as THROUGHPUT


def publish(run_dir: Path, dest: Path, partial: bool = False) -> list[Path]:
    """Copy RUN's compact results into DEST (created; its earlier results replaced). Returns the
    files copied. Raises ValueError naming what is wrong before DEST is touched."""
    run = RunFolder(Path(run_dir))
    if not (run.root / RunFolder.CONFIG).is_file():
        raise ValueError(f"{run.root}: no config.yaml (not a run folder written by trgo sweep)")
    dest = Path(dest)
    if dest.resolve() == run.root.resolve():
        raise ValueError("DEST must differ from the run folder")
    pending = sorted(run.checkpoints.glob("*.npz")) if run.checkpoints.is_dir() else []
    if pending and not partial:
        raise ValueError(f"{run.root}: {len(pending)} unit(s) unfinished (checkpoints/); finish the study, "
                         "or pass --partial to publish the finished cells")
    files = [run.root / RunFolder.CONFIG]
    for folder in (run.cells, run.source, run.root / THROUGHPUT):
        files += sorted(folder.glob("*.json")) if folder.is_dir() else []
    for f in files:
        why = integrity.verify(f)
        if why is not None:
            raise ValueError(f"{f} {why}; run trgo sweep on the folder to repair it first")
    if not any(f.parent == run.cells for f in files):
        raise ValueError(f"{run.root}: no finished target cells to publish")
    for sub in ("cells", "source", THROUGHPUT, "plots"):
        shutil.rmtree(dest / sub, ignore_errors=True)
    copied = []
    for f in files:
        target = dest / f.relative_to(run.root)
        target.parent.mkdir(parents=True, exist_ok=True)
        integrity.write_bytes(target, f.read_bytes())
        copied.append(target)
    return copied


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="trgo publish", description=__doc__.split("\n\n")[1].replace("\n", " "))
    p.add_argument("run_dir", help="a run folder written by trgo sweep")
    p.add_argument("dest", help="the folder to write (e.g. docs/results/NAME)")
    p.add_argument("--partial", action="store_true", help="publish the finished cells of an unfinished study")
    args = p.parse_args(argv)
    try:
        copied = publish(Path(args.run_dir), Path(args.dest), args.partial)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    from .sweep import report_main

    print(f"copied {len(copied)} files into {args.dest}")
    return report_main([args.dest])
