"""experiments.compare: two run folders compared cell by cell over seeds (real files)."""

import csv
import json

import pytest

from experiments import compare
from experiments.report import SUMMARY_FIELDS


def write_folder(root, hv_shift=0.0, seeds=(0, 1, 2, 3, 4), impl="jax", terrains=("E1", "E2")):
    """A results folder as the sweep leaves it: summary.csv and a source run's JSON per seed."""
    (root / "source").mkdir(parents=True)
    with open(root / "summary.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=SUMMARY_FIELDS)
        w.writeheader()
        for t in terrains:
            for s in seeds:
                w.writerow({"terrain": t, "algorithm": "nsga2", "strategy": "random", "seed": s,
                            "hv": 230.0 + s + (hv_shift if t == "E1" else 0.0), "success_rate": 0.5 + 0.1 * s,
                            "walking_fraction": 1.0, "f1_mean_walking": 1.5 + 0.01 * s,
                            "f2_mean_walking": 0.2, "best_wv": 0.7, "gens_to_f2": "", "gens_to_f1": ""})
    for s in seeds:
        hist = {"hv": [200.0, 234.0 + 0.1 * s], "success_rate": [0.1, 0.9], "f1_mean": [5.0, 1.5],
                "f2_mean": [0.5, 0.1 + 0.01 * s]}
        (root / "source" / f"nsga2__s{s}.json").write_text(json.dumps({
            "terrain": "E0", "algorithm": "nsga2", "strategy": "random", "seed": s, "backend": "mjx",
            "impl": impl, "solver": "8:8", "history": hist}))
    return root


def test_a_folder_against_itself_differs_nowhere(tmp_path):
    a = write_folder(tmp_path / "a")
    groups, info = compare.load_folder(a)
    rows = compare.compare(groups, groups)
    # 2 target groups x 6 metrics with values (the benchmark columns are empty) + 1 source x 4
    assert len(rows) == 2 * 6 + 4
    assert all(r["p"] == 1.0 and r["median_a"] == r["median_b"] for r in rows)
    assert info["physics"] == [("mjx", "jax", "8:8")]


def test_a_shifted_metric_is_found_and_only_it(tmp_path, capsys):
    a, b = write_folder(tmp_path / "a"), write_folder(tmp_path / "b", hv_shift=10.0, impl="warp")
    out = tmp_path / "cmp.md"
    assert compare.main([str(a), str(b), "--out", str(out)]) == 0
    rows = compare.compare(compare.load_folder(a)[0], compare.load_folder(b)[0])
    low = [(r["terrain"], r["metric"]) for r in rows if r["p"] < compare.ALPHA]
    assert low == [("E1", "hv")]  # 5 seeds a side, no overlap: the exact p is 2/252
    assert [r["p"] for r in rows if r["terrain"] == "E1" and r["metric"] == "hv"] == [pytest.approx(2 / 252)]
    text = out.read_text()
    assert "**1 of 16 at p < 0.05**" in text and "'warp'" in text
    assert "1 at p < 0.05" in capsys.readouterr().err


def test_bad_folders_are_refused_with_the_fix(tmp_path, capsys):
    a = write_folder(tmp_path / "a")
    (tmp_path / "nosummary").mkdir()
    assert compare.main([str(a), str(tmp_path / "nosummary")]) == 2
    assert "--report-only" in capsys.readouterr().err
    assert compare.main([str(a), str(tmp_path / "missing")]) == 2
    assert "no such run folder" in capsys.readouterr().err
    other = write_folder(tmp_path / "other", terrains=("E3",))
    for p in (other / "source").iterdir():
        p.unlink()
    assert compare.main([str(a), str(other)]) == 2
    assert "no group" in capsys.readouterr().err
    assert not list(tmp_path.glob("**/.*.tmp"))
