"""trgo compare (trgo_jax.study.analyse.compare): two run folders compared cell by cell over seeds (real files)."""

import csv
import json
import math

import pytest

from trgo_jax.study.analyse import compare
from trgo_jax.study.analyse.report import SUMMARY_FIELDS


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
    assert all(r["p"] == 1.0 and r["p_holm"] == 1.0 and r["median_a"] == r["median_b"] for r in rows)
    assert all(r["a12"] == 0.5 and r["delta"] == 0.0 and r["pairs"] == 5 for r in rows)
    assert info["physics"] == [("mjx", "jax", "8:8")]


def test_a_shifted_metric_is_found_and_only_it(tmp_path, capsys):
    seeds = tuple(range(10))
    a = write_folder(tmp_path / "a", seeds=seeds)
    b = write_folder(tmp_path / "b", hv_shift=0.5, impl="warp", seeds=seeds)
    out = tmp_path / "cmp.md"
    assert compare.main([str(a), str(b), "--out", str(out)]) == 0
    rows = compare.compare(compare.load_folder(a)[0], compare.load_folder(b)[0])
    low = [(r["terrain"], r["metric"]) for r in rows if r["p_holm"] < compare.ALPHA]
    assert low == [("E1", "hv")]
    (hv,) = [r for r in rows if r["terrain"] == "E1" and r["metric"] == "hv"]
    # a shift of 0.5 is smaller than the spread over seeds (1 a seed), so only pairing finds it:
    # 10 pairs, all of one sign: the exact two-sided p is 2^(1-10), Holm over 16 comparisons
    assert hv["p"] == pytest.approx(2.0 ** -9) and hv["p_holm"] == pytest.approx(16 * 2.0 ** -9)
    # yet small: b's value exceeds a's in 55 of the 100 (seed, seed) pairs
    assert hv["a12"] == pytest.approx(0.55) and hv["delta"] == pytest.approx(0.1)
    assert hv["magnitude"] == "negligible" and hv["pairs"] == 10
    text = out.read_text()
    assert "**1 of 16 at p < 0.05**" in text and "**1 after Holm's correction**" in text and "'warp'" in text
    assert "1 after Holm's correction" in capsys.readouterr().err


def test_folders_without_common_seeds_are_not_tested(tmp_path):
    a, b = write_folder(tmp_path / "a", seeds=(0, 1)), write_folder(tmp_path / "b", seeds=(2, 3))
    rows = compare.compare(compare.load_folder(a)[0], compare.load_folder(b)[0])
    assert rows and all(r["pairs"] == 0 and math.isnan(r["p"]) for r in rows)


def test_bad_folders_are_refused_with_the_fix(tmp_path, capsys):
    a = write_folder(tmp_path / "a")
    (tmp_path / "nosummary").mkdir()
    assert compare.main([str(a), str(tmp_path / "nosummary")]) == 2
    assert "trgo report" in capsys.readouterr().err
    assert compare.main([str(a), str(tmp_path / "missing")]) == 2
    assert "no such run folder" in capsys.readouterr().err
    other = write_folder(tmp_path / "other", terrains=("E3",))
    for p in (other / "source").iterdir():
        p.unlink()
    assert compare.main([str(a), str(other)]) == 2
    assert "no group" in capsys.readouterr().err
    assert not list(tmp_path.glob("**/.*.tmp"))
