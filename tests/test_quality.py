"""Study quality analysis (trgo_jax.study.analyse.quality): hypervolume at equal budgets, anytime curves
and final-front quality on synthetic cells with known answers, and on a committed run folder."""

import math

import numpy as np
import pytest

from test_analysis import RESULTS, by, cell
from trgo_jax.study.analyse import comparison, fronts, quality, results
from trgo_jax.study.analyse.results import final_stats
from trgo_jax.study.core.cell import load_cells


# --------------------------------------------------------------------------- equal budgets

def budget_hv_cells():
    """Random: 10 evaluations a generation from 10, hv 0, 1, ..., 5 (final budget 60); Tr-GO:
    initial population of 40, 10 a generation, hv 2 + g (final budget 110). At the equal budget
    of 60 evaluations Random has hv 5 and Tr-GO 4 (its generation 2, at 60); at the end 5 and 9."""
    cells = [cell("random", s, np.ones(6), hv=np.arange(6.0) + 0.01 * s) for s in range(7)]
    cells += [cell("trgo", s, np.ones(8), hv=2 + np.arange(8.0), init=40) for s in range(7)]
    return cells


def test_hv_at_equal_budget_known_values():
    rows = quality.hv_at_budget(budget_hv_cells(), n_boot=200)
    lo, hi = 0.0, 9.0  # the pooled range: Random's initial population, Tr-GO's last generation
    r_b, t_b = (by(rows, strategy=s, at="budget", placebo=False) for s in ("random", "trgo"))
    r_e, t_e = (by(rows, strategy=s, at="end", placebo=False) for s in ("random", "trgo"))
    assert r_b["budget"] == 60 and (r_b["lo"], r_b["hi"]) == (lo, hi)
    np.testing.assert_allclose(r_b["values"], (5 + 0.01 * np.arange(7)) / 9)
    np.testing.assert_allclose(t_b["values"], 4 / 9)
    np.testing.assert_array_equal(r_b["evals"], 60)
    np.testing.assert_array_equal(t_b["evals"], 60)
    np.testing.assert_allclose(t_e["values"], 1.0)
    np.testing.assert_array_equal(t_e["evals"], 110)
    # at equal budget Random is ahead on every seed, at the end behind: the equal-budget view
    # reverses the final one, and neither is within ±0.02
    tb, te = r_b["test"], r_e["test"]
    assert (tb["a12"], te["a12"]) == (1.0, 0.0) and tb["p"] == te["p"] == pytest.approx(2 / 128)
    assert comparison.verdict(tb) == "better" and comparison.verdict(te) == "worse"
    assert not tb["equivalence"].equivalent and tb["equivalence"].estimate == pytest.approx(1.03 / 9)
    assert t_b["test"] is None
    plc = by(rows, strategy="trgo", at="budget", placebo=True)  # identical seeds: no difference
    assert plc["seeds"] == list(range(7)) and plc["test"]["p"] == 1.0 and plc["test"]["equivalence"].equivalent
    assert math.isnan(plc["test"]["p_holm"])
    # Holm over the table: the two non-placebo tests
    assert tb["p_holm"] == te["p_holm"] == pytest.approx(2 * 2 / 128)


def test_hv_at_a_given_budget_and_before_an_initial_population():
    rows = quality.hv_at_budget(budget_hv_cells(), budget=30, n_boot=100)
    t = by(rows, strategy="trgo", at="budget", placebo=False)
    assert np.all(np.isnan(t["values"])) and np.all(np.isnan(t["evals"]))  # 40 > 30: nothing yet
    r = by(rows, strategy="random", at="budget", placebo=False)
    np.testing.assert_allclose(r["values"], (2 + 0.01 * np.arange(7)) / 9)
    assert r["test"]["n"] == 0 and r["test"]["equivalence"].n == 0  # no pair with both values


# --------------------------------------------------------------------------- anytime curves

def test_anytime_curves_median_band_and_the_end_of_a_run():
    cells = [cell("random", s, [1.0, 1.0, 1.0], hv=[c, c + 1, c + 2]) for s, c in enumerate([1.0, 2.0, 3.0])]
    cells += [cell("trgo", s, np.ones(5), hv=np.full(5, 7.0), init=20) for s in range(2)]
    grid = np.array([0, 5, 10, 15, 25, 30, 35, 60])
    rows = quality.anytime_curves(cells, grid=grid, n_boot=500)
    r, t = by(rows, strategy="random"), by(rows, strategy="trgo")
    # Random: evaluations 10, 20, 30; the median seed has hv 2, 3, 4; nothing past 30
    np.testing.assert_array_equal(r["median"], [np.nan, np.nan, 2, 2, 3, 4, np.nan, np.nan])
    assert r["curves"].shape == (3, 8) and r["key"] == "hv"
    ok = np.isfinite(r["median"])
    assert np.all(r["lo"][ok] <= r["median"][ok]) and np.all(r["median"][ok] <= r["hi"][ok])
    assert np.all(r["lo"][ok] >= r["curves"][:, ok].min(axis=0))
    assert np.all(r["hi"][ok] <= r["curves"][:, ok].max(axis=0))
    assert r["hi"][2] > r["lo"][2]  # three different seeds: a band of nonzero width
    # Tr-GO: evaluations 20 to 60, identical seeds: the band collapses onto the median
    np.testing.assert_array_equal(t["median"], [np.nan] * 4 + [7.0] * 4)
    np.testing.assert_array_equal(t["lo"], t["median"])
    np.testing.assert_array_equal(t["hi"], t["median"])


def test_anytime_curves_on_a_committed_run():
    cells = load_cells(RESULTS / "quick")
    rows = quality.anytime_curves(cells, key="f1_mean", n_boot=200)
    assert len(rows) == len({(c.terrain, c.algorithm, c.strategy) for c in cells})
    for r in rows:
        group = list(results.groups(cells)[(r["terrain"], r["algorithm"])][r["strategy"]].values())
        last = max(c.history["evals"][-1] for c in group)
        first = min(c.history["evals"][0] for c in group)
        g = r["grid"]
        assert np.all(np.isnan(r["median"][(g < first) | (g > last)]))
        # at the last grid point within every seed's run, the median of their last values
        end = g[g <= min(c.history["evals"][-1] for c in group)][-1]
        i = int(np.flatnonzero(g == end)[0])
        vals = [c.history["f1_mean"][np.searchsorted(c.history["evals"], end, side="right") - 1]
                for c in group]
        assert r["median"][i] == pytest.approx(np.median(vals))


# --------------------------------------------------------------------------- front quality

X5 = np.linspace(0.0, 1.0, 5)
GOOD = np.stack([1 + 2 * X5, 0.2 + 0.4 * (1 - X5)], axis=1)  # a front spanning f1 in [1, 3], f2 in [0.2, 0.6]
PEN = 100.0


def quality_cells(seeds=6):
    cells = []
    for s in range(seeds):
        cells += [cell("trgo", s, [1.0], F=GOOD),
                  cell("random", s, [1.0], F=GOOD + [0.5, 0.1]),  # a quarter of the span worse in each
                  cell("platdata", s, [1.0], F=np.vstack([GOOD, np.full((5, 2), PEN)]))]
    return cells


def test_front_quality_known_values():
    rows = quality.front_quality(quality_cells(), penalty=PEN)
    t, r, p = (by(rows, strategy=s, placebo=False) for s in ("trgo", "random", "platdata"))
    np.testing.assert_allclose(t["ideal"], [1.0, 0.2])
    np.testing.assert_allclose(t["nadir"], [3.0, 0.6])
    # normalised: (0,1), (.25,.75), ..., (1,0) against (1.1, 1.1)
    hv = 0.25 * (0.1 + 0.35 + 0.6 + 0.85) + 0.1 * 1.1
    np.testing.assert_allclose(t["values"]["nhv"], hv, rtol=1e-6)
    np.testing.assert_allclose(t["values"]["igd_plus"], 0.0, atol=1e-7)
    np.testing.assert_allclose(r["values"]["igd_plus"], 0.25 * np.sqrt(2), rtol=1e-6)
    assert np.all(r["values"]["nhv"] < hv - 0.1)
    # the penalised half adds nothing to HV or IGD+ and stays out of the walking means
    np.testing.assert_allclose(p["values"]["nhv"], hv, rtol=1e-6)
    np.testing.assert_allclose(p["values"]["penalised"], 0.5)
    np.testing.assert_allclose(p["values"]["f1_walking"], 2.0)
    np.testing.assert_allclose(p["values"]["f2_walking"], 0.4)
    assert t["tests"] == {} and set(r["tests"]) == {"nhv", "igd_plus"}
    assert r["tests"]["nhv"]["p"] == pytest.approx(1 / 32) and r["tests"]["nhv"]["a12"] == 0.0
    assert r["tests"]["igd_plus"]["a12"] == 1.0 and r["tests"]["igd_plus"]["magnitude"] == "large"
    assert p["tests"]["nhv"]["p"] == 1.0 and p["tests"]["nhv"]["magnitude"] == "negligible"
    # Holm over the four non-placebo tests of E1: 1/32, 1/32, 1, 1
    assert [r["tests"][m]["p_holm"] for m in ("nhv", "igd_plus")] == [pytest.approx(4 / 32)] * 2
    assert [p["tests"][m]["p_holm"] for m in ("nhv", "igd_plus")] == [1.0, 1.0]
    plc = by(rows, strategy="trgo", placebo=True)  # the reference's seed i against its seed i + 1
    assert plc["values"] is None
    assert all(t["p"] == 1.0 and t["delta"] == 0.0 and math.isnan(t["p_holm"]) for t in plc["tests"].values())


def test_front_quality_where_nothing_walks_and_bad_metric_names():
    cells = [cell(s, k, [1.0], F=np.full((4, 2), PEN)) for s in ("trgo", "random") for k in range(2)]
    for r in quality.front_quality(cells, penalty=PEN):
        if not r["placebo"]:
            assert r["values"]["penalised"].tolist() == [1.0, 1.0]
            assert np.all(np.isnan(r["values"]["nhv"])) and np.all(np.isnan(r["values"]["f1_walking"]))
    with pytest.raises(ValueError, match="tested must name"):
        quality.front_quality(cells, tested=("hv",))


def test_front_quality_on_a_committed_run():
    cells = load_cells(RESULTS / "quick")
    rows = quality.front_quality(cells, penalty=100.0)
    for (terrain, alg), by_s in results.groups(cells).items():
        pops = [c.F for seeds in by_s.values() for c in seeds.values()]
        ideal, nadir = fronts.pooled_reference(pops, 100.0)
        best = fronts.normalised_hypervolume(fronts.pooled_front(pops, 100.0), ideal, nadir)
        for r in [r for r in rows if (r["terrain"], r["algorithm"]) == (terrain, alg) and not r["placebo"]]:
            v = r["values"]
            assert np.all((v["nhv"] >= 0) & (v["nhv"] <= best + 1e-6)) and np.all(v["igd_plus"] >= 0)
            for seed, pen, f1 in zip(r["seeds"], v["penalised"], v["f1_walking"]):
                st = final_stats(by_s[r["strategy"]][seed], 100.0)  # from the fell and reversed flags
                assert pen == pytest.approx(1 - st["walking_fraction"])
                assert f1 == pytest.approx(st["f1_mean_walking"], nan_ok=True)
