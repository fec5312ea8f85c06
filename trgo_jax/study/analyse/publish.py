"""``trgo publish RUN DEST``: a run folder's results in the compact form a repository keeps.

DEST receives what the report needs and nothing else: ``config.yaml``, the JSON twin of every
finished cell and source run, gzip-compressed (``cells/*.json.gz``, ``source/*.json.gz``:
histories, identity, costs and the final population's objectives, about a fifth of the
``.npz``; ``zcat`` reads them), the throughput records,
and the report rebuilt there (``report.md``, ``summary.csv``). Of its ``plots/`` only those named
by ``--keep-plot`` stay (the ones a results page shows); ``trgo report DEST`` rebuilds the same
report and every plot from DEST alone. Every file is verified before it is copied; a run
folder with unfinished units is refused unless ``--partial`` is given (the report then says how
many cells it holds).

DEST is new, empty or an earlier publication, whose results are replaced. A DEST that holds a run
folder (checkpoints, ``.npz`` results, quarantined files, lock files) is refused: publishing
would delete its results. ``--force`` publishes there all the same and removes every result of
DEST's, so that nothing of two runs is mixed; files outside a run folder's layout are left alone.
DEST is locked while it is written (trgo_jax.study.core.lock): a sweep computing there refuses the
publication, even with ``--force``, and no sweep starts there until the report is rebuilt.
"""

from __future__ import annotations

import argparse
import fnmatch
import shutil
import sys
from pathlib import Path

from trgo_jax.study.analyse.report import rebuild
from trgo_jax.study.core import integrity
from trgo_jax.study.core.cell import json_files
from trgo_jax.study.core.lock import FOLDER as LOCKS
from trgo_jax.study.core.lock import RunFolderLocked, RunLock
from trgo_jax.study.core.runfolder import RunFolder
from trgo_jax.study.core.throughput import FOLDER as THROUGHPUT

PUBLISHED = ("cells", "source", THROUGHPUT, "plots")  # replaced on every publication
RUN_ONLY = ("checkpoints", integrity.QUARANTINE)  # a run folder's, never a publication's: --force removes them
RUN_FILES = ("summary.csv", "report.md", RunFolder.EXTERNAL, integrity.SUMS)  # --force removes them too


def run_folder_parts(dest: Path, own: Path | None = None) -> list[str]:
    """What makes ``dest`` a run folder rather than a publication: its checkpoints/, quarantine/,
    .npz results and lock files other than ``own`` ([]: none)."""
    parts = []
    for sub in ("cells", "source", "checkpoints"):
        npz = sorted((dest / sub).glob("*.npz")) if (dest / sub).is_dir() else []
        if npz:
            parts.append(f"{len(npz)} {sub}/*.npz")
    if (dest / integrity.QUARANTINE).is_dir() and any((dest / integrity.QUARANTINE).rglob("*")):
        parts.append(f"{integrity.QUARANTINE}/")
    locks = [f for f in (dest / LOCKS).glob("*.json") if f != own] if (dest / LOCKS).is_dir() else []
    if locks:
        parts.append(f"{len(locks)} lock file(s) in {LOCKS}/")
    return parts


def _check_dest(run: RunFolder, dest: Path) -> None:
    """Refuse a DEST that cannot be a folder, or that overlaps RUN; ValueError naming it."""
    for d in [dest, *dest.parents]:
        if d.exists():
            if not d.is_dir():
                raise ValueError(f"DEST {str(dest)!r}: {str(d)!r} is a file, not a folder; give a folder to write "
                                 "(it is created where missing)")
            break
    a, b = dest.resolve(), run.root.resolve()
    if a == b or a in b.parents or b in a.parents:
        raise ValueError(f"DEST {str(dest)!r} must lie outside the run folder {str(run.root)!r}, and the run "
                         "folder outside it")


def publish(run_dir: Path, dest: Path, *, partial: bool = False, force: bool = False, then=None) -> list[Path]:
    """Copy RUN's compact results into DEST (created; an earlier publication's results replaced).
    Returns the files copied. Raises ValueError naming what is wrong before DEST is touched.
    ``then(copied)`` runs while DEST is still locked (main rebuilds the report there)."""
    run = RunFolder(Path(run_dir))
    if not (run.root / RunFolder.CONFIG).is_file():
        raise ValueError(f"{run.root}: no config.yaml (not a run folder written by trgo sweep)")
    dest = Path(dest)
    _check_dest(run, dest)
    pending = sorted(run.checkpoints.glob("*.npz")) if run.checkpoints.is_dir() else []
    if pending and not partial:
        raise ValueError(f"{run.root}: {len(pending)} unit(s) unfinished (checkpoints/); finish the study, "
                         "or pass --partial to publish the finished cells")
    files = [run.root / RunFolder.CONFIG]
    for folder in (run.cells, run.source):
        files += json_files(folder) if folder.is_dir() else []
    files += sorted((run.root / THROUGHPUT).glob("*.json")) if (run.root / THROUGHPUT).is_dir() else []
    for f in files:
        why = integrity.verify(f)
        if why is not None:
            raise ValueError(f"{f} {why}; run trgo sweep on the folder to repair it first")
    if not any(f.parent == run.cells for f in files):
        raise ValueError(f"{run.root}: no finished target cells to publish")
    lock = RunLock(dest, command="publish")
    try:
        lock.check()  # a live holder: refused even with --force
        _refuse_a_run_folder(dest, force)
        lock.acquire(note=lambda line: print(line, file=sys.stderr))
    except RunFolderLocked as err:
        raise ValueError(str(err)) from None
    with lock:
        _refuse_a_run_folder(dest, force, own=lock.file)  # again, now that no sweep can start there
        for sub in PUBLISHED + (RUN_ONLY if force else ()):
            shutil.rmtree(dest / sub, ignore_errors=True)
        for name in RUN_FILES if force else ():
            (dest / name).unlink(missing_ok=True)
        copied = [_copy(f, dest / f.relative_to(run.root), compress=f.parent in (run.cells, run.source))
                  for f in files]
        if then is not None:
            then(copied)
    return copied


def _copy(f: Path, target: Path, compress: bool) -> Path:
    """Write ``f`` to ``target``; a cell's JSON (``compress``) as ``.json.gz``. Returns the path
    written."""
    data = f.read_bytes()
    if compress and f.suffix == ".json":
        target, data = target.with_name(target.name + ".gz"), integrity.gzip_bytes(data)
    target.parent.mkdir(parents=True, exist_ok=True)
    integrity.write_bytes(target, data)
    return target


def keep_plots(dest: Path, patterns: list[str]) -> list[Path]:
    """Delete the plots of ``dest/plots`` that match none of ``patterns`` (file-name globs), and the
    folder if none is left. Returns the plots kept."""
    folder = dest / "plots"
    kept = []
    for f in sorted(folder.glob("*")) if folder.is_dir() else []:
        if any(fnmatch.fnmatch(f.name, p) for p in patterns):
            kept.append(f)
        else:
            f.unlink()
    if folder.is_dir() and not kept:
        folder.rmdir()
    return kept


def _refuse_a_run_folder(dest: Path, force: bool, own: Path | None = None) -> None:
    parts = run_folder_parts(dest, own)
    if parts and not force:
        raise ValueError(f"DEST {str(dest)!r} holds a run folder ({', '.join(parts)}): publishing would delete "
                         "its results; choose another DEST, or pass --force to replace every result of it with "
                         "RUN's")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="trgo publish", description=__doc__.split("\n\n")[1].replace("\n", " "))
    p.add_argument("run_dir", help="a run folder written by trgo sweep")
    p.add_argument("dest", help="the folder to write (e.g. docs/results/NAME)")
    p.add_argument("--partial", action="store_true", help="publish the finished cells of an unfinished study")
    p.add_argument("--keep-plot", action="append", default=[], metavar="GLOB",
                   help="keep the report's plots whose file name matches GLOB (repeatable; e.g. "
                        "'E1__nsga2__curves.png'); the others are left out, and trgo report DEST draws them")
    p.add_argument("--force", action="store_true",
                   help="publish into a DEST that holds a run folder, removing every result of it (never into "
                        "one a live sweep holds)")
    args = p.parse_args(argv)
    status = {}

    def report(copied: list[Path]) -> None:
        print(f"copied {len(copied)} files into {args.dest}")
        status["report"] = rebuild(Path(args.dest))
        keep_plots(Path(args.dest), args.keep_plot)

    try:
        publish(Path(args.run_dir), Path(args.dest), partial=args.partial, force=args.force, then=report)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        if not integrity.out_of_space(err):
            raise
        print(f"error: {err}; free space there and publish again", file=sys.stderr)
        return 2
    return status["report"]
