"""benchmarks._out: default output folder, rows saved as they finish, a missing extra named."""

import json
import sys

import pytest

from benchmarks import _out


def test_results_are_saved_row_by_row_outside_the_committed_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = _out.Results(_out.out_path(None, "b"), {"device": "d", "rows": []},
                       lambda r: f"{len(r['rows'])} rows\n")
    res.add("rows", {"n": 1})
    path = tmp_path / "runs" / "benchmarks" / "b"
    assert json.loads(path.with_suffix(".json").read_text())["rows"] == [{"n": 1}]  # saved at once
    res.add("rows", {"n": 2})
    assert path.with_suffix(".md").read_text() == "2 rows\n"
    assert _out.out_path("benchmarks/results/x", "b").as_posix() == "benchmarks/results/x"  # only when asked


def test_a_missing_extra_is_named_in_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "pymoo", None)  # as if the bench extra were not installed
    with pytest.raises(SystemExit) as exc:
        _out.require("pymoo", instead="--no-pymoo")
    assert exc.value.code == ('error: pymoo is not installed; it comes with the bench extra: pip install -e ".[bench]", '
                              'or pass --no-pymoo to run without it')
    from benchmarks import moea, quality

    for main in (moea.main, quality.main):
        with pytest.raises(SystemExit, match=r'pip install -e "\.\[bench\]"'):
            main(["--out", "never-written"])
