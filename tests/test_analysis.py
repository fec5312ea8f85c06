"""Study analysis (trgo_jax.study.analysis): synthetic cells with known answers, and the committed
demo and quick run folders checked against the report's own Table III."""

import math
from pathlib import Path

import numpy as np
import pytest

from trgo_jax.study.results import final_stats, load_cells
from trgo_jax.study.speedup import table3
from trgo_jax.study import analysis, fronts, results, stats

RESULTS = Path(__file__).resolve().parents[1] / "experiments" / "results"
BG = 3  # benchmark generation of the synthetic tables


def cell(strategy, seed, f, n=10, init=None, terrain="E1", algorithm="nsga2", F=None, hv=None):
    """A synthetic cell: population means f (G,) for both objectives, n evaluations per
    generation after an initial population of `init` (default n), 0.1 s per evaluation."""
    f = np.asarray(f, np.float64)
    init = n if init is None else init
    evals = init + n * np.arange(f.size)
    history = dict(gen=np.arange(f.size), evals=evals, wall_s=0.1 * evals, f1_mean=f, f2_mean=f,
                   hv=-f if hv is None else np.asarray(hv, np.float64))
    F = np.array([[1.0, 0.2], [2.0, 0.1]]) if F is None else np.asarray(F, np.float64)
    return dict(terrain=terrain, algorithm=algorithm, strategy=strategy, seed=seed, init_evals=init,
                init_wall_s=0.1 * init, history=history, F=F, pop={})


def by(rows, **keys):
    out = [r for r in rows if all(r[k] == v for k, v in keys.items())]
    assert len(out) == 1, (keys, len(out))
    return out[0]


# --------------------------------------------------------------------------- Table III

def k_slower_cells(k=3, seeds=6):
    """Tr-GO's mean 1/(1+g) with n = 10 + seed evaluations a generation; "slow" follows
    1/(1+g/k) at k times Tr-GO's cost (initial population included); Random is one history for
    every seed, 1/(1+g/2) at 10 evaluations a generation."""
    g = np.arange(3 * k * BG)
    cells = []
    for s in range(seeds):
        n = 10 + s
        cells += [cell("trgo", s, 1 / (1 + g), n=n), cell("slow", s, 1 / (1 + g / k), n=n, init=k * n),
                  cell("random", s, 1 / (1 + g / 2))]
    return cells


@pytest.mark.parametrize("charged", [True, False])
def test_a_strategy_k_times_slower_on_every_seed(charged):
    k, S = 3, 6
    rows = analysis.paired_table3(k_slower_cells(k, S), BG, charged=charged)
    kinds = {(r["strategy"], r["placebo"]) for r in rows}
    assert kinds == {("slow", False), ("random", False), ("random", True)}
    for obj in ("stability", "velocity"):
        r = by(rows, strategy="slow", objective=obj, placebo=False)
        assert r["seeds"] == r["ref_seeds"] == list(range(S))
        np.testing.assert_allclose(r["benchmark"], 1 / (1 + BG))
        np.testing.assert_array_equal(r["gens"], k * BG)
        np.testing.assert_array_equal(r["ref_gens"], BG)
        n = 10 + np.arange(S)
        np.testing.assert_allclose(r["ref_evals"], n * (1 + BG) if charged else n * BG)
        for m in ("ratio_gens", "ratio_evals", "ratio_wall_s"):
            np.testing.assert_allclose(r[m], k, rtol=1e-12)
        t = r["test"]
        assert t["p"] == pytest.approx(2.0 ** (1 - S))  # the exact minimum for S seeds
        assert (t["n"], t["a12"], t["delta"], t["rank_biserial"]) == (S, 1.0, 1.0, 1.0)
        assert t["magnitude"] == "large"
        # Random also needs more than Tr-GO on every seed: four tests at 1/32, Holm 4/32
        assert by(rows, strategy="random", objective=obj, placebo=False)["test"]["p"] == pytest.approx(1 / 32)
        for r in [r for r in rows if r["objective"] == obj and not r["placebo"]]:
            assert r["test"]["p_holm"] == pytest.approx(4 / 32)


def test_placebo_of_identical_seeds_shows_no_effect():
    rows = analysis.paired_table3(k_slower_cells(), BG)
    for obj in ("stability", "velocity"):
        r = by(rows, strategy="random", objective=obj, placebo=True)
        assert r["seeds"] == [0, 1, 2, 3, 4, 5] and r["ref_seeds"] == [1, 2, 3, 4, 5, 0]
        np.testing.assert_array_equal(r["gens"], BG)  # the reference's level at its own generation BG
        for m in ("ratio_gens", "ratio_evals", "ratio_wall_s"):
            np.testing.assert_array_equal(r[m], 1.0)
        t = r["test"]
        assert (t["p"], t["n"], t["a12"], t["delta"], t["magnitude"]) == (1.0, 0, 0.5, 0.0, "negligible")
        assert math.isnan(t["p_holm"])  # outside the Holm family


def test_placebo_of_noisy_seeds_reads_the_self_referential_benchmark():
    # each Random seed plateaus at its own level: the reference seed i + 1 reaches its benchmark at
    # generation BG, the other seed either at once (a lower plateau) or never
    levels = [0.5, 0.4, 0.3]
    cells = [cell("random", s, np.r_[np.full(BG, 1.0), np.full(5, lv)]) for s, lv in enumerate(levels)]
    cells += [cell("trgo", s, np.full(BG + 5, 0.1)) for s in range(3)]
    r = by(analysis.paired_table3(cells, BG), strategy="random", placebo=True, objective="velocity")
    # seed 0 against seed 1's 0.4: never; seed 1 against 2's 0.3: never; seed 2 against 0's 0.5: BG
    np.testing.assert_array_equal(r["gens"], [math.inf, math.inf, BG])
    np.testing.assert_array_equal(r["ratio_gens"], [math.inf, math.inf, 1.0])


def test_charged_and_not_charged_views():
    # Tr-GO is fast but its initial population costs 1000 evaluations; Random halves its pace
    g = np.arange(12)
    cells = [c for s in range(3) for c in (cell("trgo", s, 1 / (1 + g), init=1000),
                                          cell("random", s, 1 / (1 + g / 2)))]
    charged = by(analysis.paired_table3(cells, BG), strategy="random", placebo=False, objective="stability")
    free = by(analysis.paired_table3(cells, BG, charged=False), strategy="random", placebo=False,
              objective="stability")
    np.testing.assert_allclose(charged["ratio_evals"], (10 + 60) / (1000 + 30))
    np.testing.assert_allclose(charged["ratio_wall_s"], (10 + 60) / (1000 + 30))
    np.testing.assert_allclose(free["ratio_evals"], 2.0)
    np.testing.assert_allclose(free["ratio_wall_s"], 2.0)
    np.testing.assert_array_equal(charged["ratio_gens"], free["ratio_gens"])
    assert charged["test"]["a12"] == 0.0 and free["test"]["a12"] == 1.0
    assert (charged["charged"], free["charged"]) == (True, False)


def test_reference_at_its_benchmark_from_generation_zero():
    # not charged, a Tr-GO that starts at its benchmark costs 0: a strategy also there at once
    # has ratio 1, one that needs a generation has ratio inf
    cells = []
    for s in range(2):
        cells += [cell("trgo", s, np.full(6, 0.5)), cell("same", s, np.full(6, 0.4)),
                  cell("later", s, [0.9, 0.4, 0.4, 0.4, 0.4, 0.4])]
    rows = analysis.paired_table3(cells, BG, charged=False)
    np.testing.assert_array_equal(by(rows, strategy="same", objective="velocity")["ratio_evals"], 1.0)
    np.testing.assert_array_equal(by(rows, strategy="later", objective="velocity")["ratio_evals"], math.inf)
    assert not any(r["placebo"] for r in rows)  # no Random cells: no placebo row


def test_holm_family_is_one_terrain_by_default():
    cells = k_slower_cells(seeds=6) + [dict(c, terrain="E2") for c in k_slower_cells(seeds=6)]
    rows = analysis.paired_table3(cells, BG)
    np.testing.assert_allclose([r["test"]["p_holm"] for r in rows if not r["placebo"]], 4 / 32)
    rows = analysis.paired_table3(cells, BG, family=())  # one family for the whole table
    np.testing.assert_allclose([r["test"]["p_holm"] for r in rows if not r["placebo"]], 8 / 32)


@pytest.mark.parametrize("folder", ["quick", "demo"])
def test_table3_on_committed_runs_matches_the_report(folder):
    cells = load_cells(RESULTS / folder)
    bg = 2
    rows = analysis.paired_table3(cells, bg)
    free = analysis.paired_table3(cells, bg, charged=False)
    init = {(c["terrain"], c["algorithm"], c["strategy"], c["seed"]): c["init_evals"] for c in cells}
    reported = {(r["terrain"], r["algorithm"], r["strategy"], r["objective"]): r for r in table3(cells, bg)}
    placebos = [r for r in rows if r["placebo"]]
    n_seeds = len({c["seed"] for c in cells})
    assert len(placebos) == (0 if n_seeds < 2 else 2 * len({(c["terrain"], c["algorithm"]) for c in cells}))
    for r, u in zip(rows, free):
        assert (r["strategy"], r["objective"], r["seeds"]) == (u["strategy"], u["objective"], u["seeds"])
        np.testing.assert_array_equal(r["gens"], u["gens"])  # generations do not depend on the view
        for side, seeds in (("", r["seeds"]), ("ref_", r["ref_seeds"])):
            strategy = r["strategy"] if side == "" or r["placebo"] else "trgo"
            off = np.array([init[(r["terrain"], r["algorithm"], strategy, s)] for s in seeds])
            with np.errstate(invalid="ignore"):  # inf - inf: never reached in either view
                diff = r[side + "evals"] - u[side + "evals"]
            np.testing.assert_allclose(diff, np.where(np.isfinite(r[side + "evals"]), off, np.nan))
        if not r["placebo"]:
            rep = reported[(r["terrain"], r["algorithm"], r["strategy"], r["objective"])]
            assert rep["seeds"] == r["seeds"]
            np.testing.assert_array_equal(r["evals"], rep["evals"])
            np.testing.assert_array_equal(r["ratio_evals"], rep["speedup_evals"])
            np.testing.assert_array_equal(r["ratio_gens"], rep["speedup_gens"])
        assert r["test"]["p_holm"] >= r["test"]["p"] or r["placebo"]
    for terrain in {r["terrain"] for r in rows}:
        fam = [r["test"] for r in rows if r["terrain"] == terrain and not r["placebo"]]
        np.testing.assert_allclose([t["p_holm"] for t in fam], stats.holm([t["p"] for t in fam]))


# --------------------------------------------------------------------------- fixed target

def fixed_target_cells():
    """Random seeds end at 1, 2, 6 (target: their median, 2, not their mean); Tr-GO is at 1.5 from its initial
    population of 50 evaluations on."""
    cells = [cell("random", s, [10.0, 5.0, v]) for s, v in enumerate([1.0, 2.0, 6.0])]
    return cells + [cell("trgo", s, [1.5, 1.0, 1.0], init=50) for s in range(3)]


def test_fixed_target_runtimes_and_ecdfs():
    grid = [0, 25, 30, 50, 60]
    rows = analysis.fixed_target_runtimes(fixed_target_cells(), grid=grid)
    r, t = by(rows, strategy="random", objective="stability", placebo=False), by(rows, strategy="trgo",
                                                                                 objective="stability")
    assert r["target"] == t["target"] == 2.0
    np.testing.assert_array_equal(r["runtimes"], [30, 30, math.inf])
    np.testing.assert_array_equal(t["runtimes"], [50, 50, 50])
    np.testing.assert_allclose(r["ecdf"], [0, 0, 2 / 3, 2 / 3, 2 / 3])
    np.testing.assert_allclose(t["ecdf"], [0, 0, 0, 1, 1])
    # differences -20, -20, inf: signed ranks 1.5, 1.5, 3 balance; Random is faster on 2 of 3
    assert t["test"] is None
    assert (r["test"]["p"], r["test"]["a12"]) == (1.0, pytest.approx(1 / 3))
    assert r["test"]["p_holm"] == 1.0
    p = by(rows, strategy="random", objective="stability", placebo=True)
    assert p["ecdf"] is None and p["test"]["a12"] == 0.5 and math.isnan(p["test"]["p_holm"])


def test_fixed_target_custom_target_and_default_grid():
    rows = analysis.fixed_target_runtimes(fixed_target_cells(), target_fn=lambda by, key: 1.0)
    r = by(rows, strategy="random", objective="velocity", placebo=False)
    np.testing.assert_array_equal(r["runtimes"], [30, math.inf, math.inf])
    assert r["grid"].shape == (101,) and r["grid"][0] == 0
    assert r["grid"][-1] == 70  # Tr-GO's last generation: 50 + 2 * 10
    # without Random the target is every strategy's median: here Tr-GO's own, which it reaches
    only = analysis.fixed_target_runtimes([c for c in fixed_target_cells() if c["strategy"] == "trgo"])
    assert {r["strategy"] for r in only} == {"trgo"} and all(np.isfinite(r["target"]) for r in only)


# --------------------------------------------------------------------------- anytime curves

def test_anytime_curves_median_band_and_the_end_of_a_run():
    cells = [cell("random", s, [1.0, 1.0, 1.0], hv=[c, c + 1, c + 2]) for s, c in enumerate([1.0, 2.0, 3.0])]
    cells += [cell("trgo", s, np.ones(5), hv=np.full(5, 7.0), init=20) for s in range(2)]
    grid = np.array([0, 5, 10, 15, 25, 30, 35, 60])
    rows = analysis.anytime_curves(cells, grid=grid, n_boot=500)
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
    rows = analysis.anytime_curves(cells, key="f1_mean", n_boot=200)
    assert len(rows) == len({(c["terrain"], c["algorithm"], c["strategy"]) for c in cells})
    for r in rows:
        group = list(results.groups(cells)[(r["terrain"], r["algorithm"])][r["strategy"]].values())
        last = max(c["history"]["evals"][-1] for c in group)
        first = min(c["history"]["evals"][0] for c in group)
        g = r["grid"]
        assert np.all(np.isnan(r["median"][(g < first) | (g > last)]))
        # at the last grid point within every seed's run, the median of their last values
        end = g[g <= min(c["history"]["evals"][-1] for c in group)][-1]
        i = int(np.flatnonzero(g == end)[0])
        vals = [c["history"]["f1_mean"][np.searchsorted(c["history"]["evals"], end, side="right") - 1]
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
    rows = analysis.front_quality(quality_cells(), penalty=PEN)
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
    plc = by(rows, strategy="random", placebo=True)
    assert plc["values"] is None
    assert all(t["p"] == 1.0 and t["delta"] == 0.0 and math.isnan(t["p_holm"]) for t in plc["tests"].values())


def test_front_quality_where_nothing_walks_and_bad_metric_names():
    cells = [cell(s, k, [1.0], F=np.full((4, 2), PEN)) for s in ("trgo", "random") for k in range(2)]
    for r in analysis.front_quality(cells, penalty=PEN):
        if not r["placebo"]:
            assert r["values"]["penalised"].tolist() == [1.0, 1.0]
            assert np.all(np.isnan(r["values"]["nhv"])) and np.all(np.isnan(r["values"]["f1_walking"]))
    with pytest.raises(ValueError, match="tested must name"):
        analysis.front_quality(cells, tested=("hv",))


def test_front_quality_on_a_committed_run():
    cells = load_cells(RESULTS / "quick")
    rows = analysis.front_quality(cells, penalty=100.0)
    for (terrain, alg), by_s in results.groups(cells).items():
        pops = [c["F"] for seeds in by_s.values() for c in seeds.values()]
        ideal, nadir = fronts.pooled_reference(pops, 100.0)
        best = fronts.normalised_hypervolume(fronts.pooled_front(pops, 100.0), ideal, nadir)
        for r in [r for r in rows if (r["terrain"], r["algorithm"]) == (terrain, alg) and not r["placebo"]]:
            v = r["values"]
            assert np.all((v["nhv"] >= 0) & (v["nhv"] <= best + 1e-6)) and np.all(v["igd_plus"] >= 0)
            for seed, pen, f1 in zip(r["seeds"], v["penalised"], v["f1_walking"]):
                st = final_stats(by_s[r["strategy"]][seed], 100.0)  # from the fell and reversed flags
                assert pen == pytest.approx(1 - st["walking_fraction"])
                assert f1 == pytest.approx(st["f1_mean_walking"], nan_ok=True)


def test_a_grid_without_random_still_gets_a_common_target():
    """The default target falls back to the median over every strategy when Random is absent, so
    a report of a PlatData/Tr-GO-only grid is written."""
    from trgo_jax.study import analysis

    h = lambda v: {"f1_mean": np.array([v + 1.0, v]), "f2_mean": np.array([v + 1.0, v])}
    by = {"platdata": {0: {"history": h(1.0)}}, "trgo": {0: {"history": h(3.0)}}}
    assert analysis.median_final(by, "f1_mean") == 2.0
    by["random"] = {0: {"history": h(5.0)}, 1: {"history": h(7.0)}}
    assert analysis.median_final(by, "f1_mean") == 6.0
