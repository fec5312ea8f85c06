"""Every committed results folder (``trgo publish``) rebuilds from its own files: ``trgo report``
on a copy writes the same ``summary.csv`` and ``report.md`` (and ``report_vs_*.md``), byte for
byte, but for when and where the report was written. The demo's folder runs by default; the
studies' folders take minutes each on 2 cores and run with ``-m slow``."""

import re
import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
FOLDERS = sorted(p.parent.relative_to(REPO) for pattern in ("docs/results/*/config.yaml",
                                                           "experiments/results/*/config.yaml")
                 for p in REPO.glob(pattern) if (p.parent / "cells").is_dir())
WRITTEN = re.compile(r"^- written .*$|Written \d{4}-\d\d-\d\d \d\d:\d\d UTC", re.M)


def _body(path: Path) -> str:
    return WRITTEN.sub("<written>", path.read_text())


def test_every_published_folder_is_found():
    names = {f.name for f in FOLDERS}
    assert {"demo", "quick", "ablation_cpu", "paper_cpu", "failure_cpu", "failure_rocks_cpu"} <= names, names
    for folder in FOLDERS:  # the compact form: no .npz, no plain cell JSON, no lock files
        files = [p.relative_to(REPO / folder).as_posix() for p in (REPO / folder).rglob("*") if p.is_file()]
        assert not [f for f in files if f.endswith((".npz", ".lock")) or re.match(r"(cells|source)/.*\.json$", f)]


@pytest.mark.parametrize("folder", [f if f.name == "demo" else pytest.param(f, marks=pytest.mark.slow)
                                    for f in FOLDERS], ids=str)
def test_a_published_folder_rebuilds_byte_for_byte(folder, tmp_path):
    from trgo_jax.study.analyse import report

    src = REPO / folder
    copy = tmp_path / folder.name
    shutil.copytree(src, copy)
    references = [p.name[len("report_vs_"):-3] for p in src.glob("report_vs_*.md")]
    argv = [str(copy)] + [a for r in references for a in ("--reference", r)]
    assert report.main(argv) == 0
    for name in ["report.md", "summary.csv"] + [f"report_vs_{r}.md" for r in references]:
        assert _body(copy / name) == _body(src / name), f"{folder}/{name} differs when rebuilt"
    kept = sorted(p.name for p in (src / "plots").glob("*")) if (src / "plots").is_dir() else []
    for name in kept:  # the plots a results page shows, drawn again the same
        assert (copy / "plots" / name).read_bytes() == (src / "plots" / name).read_bytes(), name
