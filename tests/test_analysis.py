"""Study cost analysis (trgo_jax.study.analyse.analysis): Table III both ways and fixed targets on synthetic
cells with known answers, and the committed demo and quick run folders checked against the
report's own Table III."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from trgo_jax.study.core.cell import Cell, load_cells
from trgo_jax.study.analyse.speedup import table3
from trgo_jax.study.analyse import analysis, budget, comparison, stats

RESULTS = Path(__file__).resolve().parents[1] / "experiments" / "results"
BG = 3  # benchmark generation of the synthetic tables


def cell(strategy, seed, f, n=10, init=None, terrain="E1", algorithm="nsga2", F=None, hv=None, walking=None):
    """A synthetic cell: population means f (G,) for both objectives, n evaluations per
    generation after an initial population of `init` (default n), 0.1 s per evaluation;
    walking: (walking-only means (G,), walking fractions (G,)) recorded in the history, or None
    for a cell that predates them."""
    f = np.asarray(f, np.float64)
    init = n if init is None else init
    evals = init + n * np.arange(f.size)
    history = dict(gen=np.arange(f.size), evals=evals, wall_s=0.1 * evals, f1_mean=f, f2_mean=f,
                   hv=-f if hv is None else np.asarray(hv, np.float64))
    if walking is not None:
        history.update(f1_mean_walking=np.asarray(walking[0], np.float64),
                       f2_mean_walking=np.asarray(walking[0], np.float64),
                       walking_fraction=np.asarray(walking[1], np.float64))
    F = np.array([[1.0, 0.2], [2.0, 0.1]]) if F is None else np.asarray(F, np.float64)
    return Cell(terrain=terrain, algorithm=algorithm, strategy=strategy, seed=seed, init_evals=init,
                init_wall_s=0.1 * init, history=history, F=F)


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


@pytest.mark.parametrize("view", ["charged", "uncharged"])
def test_a_strategy_k_times_slower_on_every_seed(view):
    k, S = 3, 6
    charged = view == "charged"
    rows = analysis.paired_table3(k_slower_cells(k, S), BG, view=view)
    kinds = {(r["strategy"], r["placebo"]) for r in rows}
    assert kinds == {("slow", False), ("random", False), ("trgo", True)}  # the placebo is the reference's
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
        assert t["magnitude"] == "large" and t["budget_decided"] is None
        # a ratio of exactly 3 on every seed: far outside ±25 %, and the interval says so
        eq = t["equivalence"]
        assert (eq.estimate, eq.lo, eq.hi) == pytest.approx((math.log(k),) * 3) and not eq.equivalent
        # Random also needs more than Tr-GO on every seed: four tests at 1/32, Holm 4/32
        assert by(rows, strategy="random", objective=obj, placebo=False)["test"]["p"] == pytest.approx(1 / 32)
        for r in [r for r in rows if r["objective"] == obj and not r["placebo"]]:
            assert r["test"]["p_holm"] == pytest.approx(4 / 32)


def test_placebo_is_the_reference_seed_i_against_seed_i_plus_1():
    rows = analysis.paired_table3(k_slower_cells(), BG)
    n = 10 + np.arange(6)  # Tr-GO's evaluations a generation, by seed
    for obj in ("stability", "velocity"):
        r = by(rows, strategy="trgo", objective=obj, placebo=True)
        assert r["seeds"] == [0, 1, 2, 3, 4, 5] and r["ref_seeds"] == [1, 2, 3, 4, 5, 0]
        np.testing.assert_array_equal(r["gens"], BG)  # the same curve: each meets the other's benchmark at BG
        np.testing.assert_array_equal(r["ratio_gens"], 1.0)
        np.testing.assert_allclose(r["evals"], n * (1 + BG))
        np.testing.assert_allclose(r["ref_evals"], np.roll(n, -1) * (1 + BG))
        np.testing.assert_allclose(r["ratio_evals"], n / np.roll(n, -1))
        t = r["test"]
        # computed exactly as a strategy row on the reference's seed i against its seed i + 1
        ref = comparison.compare(n * (1 + BG), np.roll(n, -1) * (1 + BG), kind="cost", floors=(10, 10))
        for key in ("p", "n", "a12", "delta", "rank_biserial"):
            assert t[key] == pytest.approx(ref[key])
        np.testing.assert_array_equal(t["a"], r["evals"])
        np.testing.assert_array_equal(t["b"], r["ref_evals"])
        assert t["equivalence"] == ref["equivalence"]
        assert t["equivalence"].equivalent  # ratios 0.91 to 1.5 around 1: seed noise within ±25 %
        assert math.isnan(t["p_holm"])  # outside the Holm family


def test_placebo_of_noisy_seeds_reads_the_self_referential_benchmark():
    # each Random seed plateaus at its own level: the reference seed i + 1 reaches its benchmark at
    # generation BG, the other seed either at once (a lower plateau) or never
    levels = [0.5, 0.4, 0.3]
    cells = [cell("random", s, np.r_[np.full(BG, 1.0), np.full(5, lv)]) for s, lv in enumerate(levels)]
    cells += [cell("trgo", s, np.full(BG + 5, 0.1)) for s in range(3)]
    r = by(analysis.paired_table3(cells, BG, placebo="random"), strategy="random", placebo=True,
           objective="velocity")
    # seed 0 against seed 1's 0.4: never; seed 1 against 2's 0.3: never; seed 2 against 0's 0.5: BG
    np.testing.assert_array_equal(r["gens"], [math.inf, math.inf, BG])
    np.testing.assert_array_equal(r["ratio_gens"], [math.inf, math.inf, 1.0])


def test_charged_and_not_charged_views():
    # Tr-GO is fast but its initial population costs 1000 evaluations; Random halves its pace
    g = np.arange(12)
    cells = [c for s in range(3) for c in (cell("trgo", s, 1 / (1 + g), init=1000),
                                          cell("random", s, 1 / (1 + g / 2)))]
    charged = by(analysis.paired_table3(cells, BG), strategy="random", placebo=False, objective="stability")
    free = by(analysis.paired_table3(cells, BG, view="uncharged"), strategy="random", placebo=False,
              objective="stability")
    np.testing.assert_allclose(charged["ratio_evals"], (10 + 60) / (1000 + 30))
    np.testing.assert_allclose(charged["ratio_wall_s"], (10 + 60) / (1000 + 30))
    np.testing.assert_allclose(free["ratio_evals"], 2.0)
    np.testing.assert_allclose(free["ratio_wall_s"], 2.0)
    np.testing.assert_array_equal(charged["ratio_gens"], free["ratio_gens"])
    assert charged["test"]["a12"] == 0.0 and free["test"]["a12"] == 1.0
    assert (charged["view"], free["view"]) == ("charged", "uncharged")
    # charged, Tr-GO can cost no less than 1000 and Random never needs more than 70: decided
    assert charged["test"]["budget_decided"] == "trgo >= 1,000 > random max 70"
    assert math.isnan(charged["test"]["p"]) and free["test"]["budget_decided"] is None


def test_reference_at_its_benchmark_from_generation_zero():
    # not charged, a Tr-GO that starts at its benchmark costs 0: a strategy also there at once
    # has ratio 1, one that needs a generation has ratio inf
    cells = []
    for s in range(2):
        cells += [cell("trgo", s, np.full(6, 0.5)), cell("same", s, np.full(6, 0.4)),
                  cell("later", s, [0.9, 0.4, 0.4, 0.4, 0.4, 0.4])]
    rows = analysis.paired_table3(cells, BG, view="uncharged")
    np.testing.assert_array_equal(by(rows, strategy="same", objective="velocity")["ratio_evals"], 1.0)
    np.testing.assert_array_equal(by(rows, strategy="later", objective="velocity")["ratio_evals"], math.inf)
    # log-ratios 0 (both cost 0) and +inf (only the reference does): both legitimate values
    t = by(rows, strategy="later", objective="velocity")["test"]
    assert t["equivalence"].estimate == math.inf and not t["equivalence"].equivalent
    assert {r["strategy"] for r in rows if r["placebo"]} == {"trgo"}


def test_holm_family_is_one_terrain_by_default():
    cells = k_slower_cells(seeds=6) + [dataclasses.replace(c, terrain="E2") for c in k_slower_cells(seeds=6)]
    rows = analysis.paired_table3(cells, BG)
    np.testing.assert_allclose([r["test"]["p_holm"] for r in rows if not r["placebo"]], 4 / 32)
    rows = analysis.paired_table3(cells, BG, family=())  # one family for the whole table
    np.testing.assert_allclose([r["test"]["p_holm"] for r in rows if not r["placebo"]], 8 / 32)


def test_reversed_benchmark_is_the_strategys_own_level():
    """Tr-GO falls as 1/(1+g), "slow" as 1/(1+g/3) at the same cost a generation. Paper's
    direction: slow needs 3 BG generations for Tr-GO's level at BG; reversed: slow's own level at
    BG is 1/(1+BG/3), which Tr-GO meets at generation BG/3 = 1. The ratio is the other side's
    cost over the benchmark owner's in both."""
    g = np.arange(3 * 3 * BG)
    cells = [c for s in range(5) for c in (cell("trgo", s, 1 / (1 + g)), cell("slow", s, 1 / (1 + g / 3)))]
    rows = analysis.paired_table3(cells, BG, directions=("paper", "reversed"))
    paper = by(rows, strategy="slow", objective="velocity", direction="paper", placebo=False)
    rev = by(rows, strategy="slow", objective="velocity", direction="reversed", placebo=False)
    np.testing.assert_allclose(paper["benchmark"], 1 / (1 + BG))
    np.testing.assert_allclose(rev["benchmark"], 1 / (1 + BG / 3))
    np.testing.assert_array_equal(paper["gens"], 3 * BG)
    np.testing.assert_array_equal(paper["ref_gens"], BG)
    np.testing.assert_array_equal(rev["gens"], BG)  # the owner meets its own level at BG
    np.testing.assert_array_equal(rev["ref_gens"], 1)
    np.testing.assert_allclose(paper["ratio_evals"], (10 + 10 * 3 * BG) / (10 + 10 * BG))  # slow / Tr-GO
    np.testing.assert_allclose(rev["ratio_evals"], (10 + 10) / (10 + 10 * BG))  # Tr-GO / slow
    # the test always compares the strategy's cost with the reference's: slower in both directions
    assert paper["test"]["a12"] == 1.0 and rev["test"]["a12"] == 1.0
    # Holm runs over the whole table, both directions: four tests at 2^-4
    for r in rows:
        if not r["placebo"]:
            assert r["test"]["p_holm"] == pytest.approx(4 / 16)
    plc = [r for r in rows if r["placebo"] and r["objective"] == "velocity"]
    assert {r["direction"] for r in plc} == {"paper", "reversed"} and all(r["strategy"] == "trgo" for r in plc)
    with pytest.raises(ValueError, match="directions"):
        analysis.paired_table3(cells, BG, directions=("forward",))


def budget_cells(seeds=10):
    """The reference ("random") meets the level at generation 3, by 300 - 10 s evaluations (at most
    300); "costly" pays 525 for its initial population and meets the level at once; "cheap" costs
    10 + 5 s more than the reference, "fast" 10 + 2 s less, seed by seed."""
    late = np.r_[np.full(3, 1.0), np.full(10, 0.1)]
    cells = []
    for s in range(seeds):
        cells += [cell("random", s, late, n=50, init=150 - 10 * s), cell("costly", s, np.full(5, 0.1), n=50, init=525),
                  cell("cheap", s, late, n=50, init=160 - 5 * s), cell("fast", s, late, n=50, init=140 - 12 * s)]
    return cells


def test_budget_decided_rows_have_no_p_value_and_stay_out_of_holm():
    # hv = -f never reaches 0.5: every hv row is censored, tested, and never decided by the budget
    rows = analysis.fixed_target_runtimes(budget_cells(), reference="random", target_fn=lambda by, key: 0.5)
    costly = by(rows, strategy="costly", objective="velocity", placebo=False)
    np.testing.assert_array_equal(costly["runtimes"], 525)
    assert max(by(rows, strategy="random", objective="velocity", placebo=False)["runtimes"]) == 300
    t = costly["test"]
    assert t["budget_decided"] == "costly >= 525 > random max 300"
    assert math.isnan(t["p"]) and math.isnan(t["p_holm"]) and t["a12"] == 1.0  # the certain outcome
    assert comparison.verdict(t) == "decided by budget"
    # the others form the family alone: their Holm p is Holm over them
    kept = [r for r in rows if not r["placebo"] and r["test"] is not None and not r["test"]["budget_decided"]]
    assert {(r["strategy"], r["objective"]) for r in kept if r["objective"] != "hypervolume"} == {
        (s, o) for s in ("cheap", "fast") for o in ("stability", "velocity")}
    assert {r["strategy"] for r in kept if r["objective"] == "hypervolume"} == {"cheap", "fast", "costly"}
    rest = [r["test"] for r in kept]
    np.testing.assert_allclose([t["p_holm"] for t in rest], stats.holm([t["p"] for t in rest]))
    four = [r["test"] for r in kept if r["objective"] != "hypervolume"]
    assert all(t["p"] == pytest.approx(2 / 1024) for t in four)
    np.testing.assert_allclose([t["p_holm"] for t in four], 7 * 2 / 1024)  # 7 tests in the family, not 9
    # charged not at all, the initial populations cost 0 and nothing is decided by the budget
    free = analysis.fixed_target_runtimes(budget_cells(), reference="random", view="uncharged",
                                          target_fn=lambda by, key: 0.5)
    assert by(free, strategy="costly", objective="velocity", placebo=False)["test"]["budget_decided"] is None


def test_a_censored_side_is_never_decided_by_the_budget():
    cells = budget_cells()
    for c in cells:
        if c.strategy == "random" and c.seed == 0:
            c.history["f1_mean"] = np.ones_like(c.history["f1_mean"])  # never reached
    rows = analysis.fixed_target_runtimes(cells, reference="random", target_fn=lambda by, key: 0.5)
    ref = by(rows, strategy="random", objective="velocity", placebo=False)
    assert ref["censored"] == 1 and ref["runtimes"][0] == math.inf
    t = by(rows, strategy="costly", objective="velocity", placebo=False)["test"]
    # tested: Random's censored seed is the one Costly wins, by the largest difference
    assert t["budget_decided"] is None and t["p"] == stats.wilcoxon_paired(t["a"], ref["runtimes"]).pvalue
    assert 0.05 < t["p"] < 1 and t["rank_biserial"] == pytest.approx((45 - 10) / 55)


def test_fixed_target_on_hypervolume_is_reached_at_or_above():
    cells = [cell("random", s, [1.0, 1.0, 1.0], hv=[1.0, 2.0, v]) for s, v in enumerate([3.0, 4.0, 5.0])]
    cells += [cell("trgo", s, [1.0, 1.0, 1.0], hv=[4.0, 4.0, 4.0], init=40) for s in range(3)]
    rows = analysis.fixed_target_runtimes(cells)
    r, t = (by(rows, strategy=s, objective="hypervolume", placebo=False) for s in ("random", "trgo"))
    assert r["target"] == 4.0 and r["sense"] == "max"  # Random's median final hv
    np.testing.assert_array_equal(r["runtimes"], [math.inf, 30, 30])
    np.testing.assert_array_equal(t["runtimes"], [40, 40, 40])
    assert (r["censored"], t["censored"]) == (1, 0)
    assert np.all(np.isnan(r["walking_at_target"]))  # no walking mean of a hypervolume


def test_walking_means_where_the_history_records_them():
    walking = ([1.5, 1.6, 1.7, 1.8], [0.5, 0.75, 0.9, 1.0])
    new = [cell(s, k, [4.0, 3.0, 2.0, 1.0], walking=walking) for s in ("trgo", "random") for k in range(3)]
    old = [cell(s, k, [4.0, 3.0, 2.0, 1.0]) for s in ("trgo", "random") for k in range(3)]
    r = by(analysis.paired_table3(new, 2), strategy="random", objective="velocity", placebo=False)
    np.testing.assert_allclose(r["benchmark"], 2.0)
    np.testing.assert_allclose(r["benchmark_walking"], 1.7)  # Tr-GO's generation 2
    np.testing.assert_allclose(r["benchmark_penalised"], 0.1)
    f = by(analysis.fixed_target_runtimes(new, target_fn=lambda by, key: 3.0), strategy="random",
           objective="stability", placebo=False)
    np.testing.assert_allclose(f["walking_at_target"], 1.6)
    np.testing.assert_allclose(f["penalised_at_target"], 0.25)
    # cells that predate the walking keys report the penalised means alone
    r = by(analysis.paired_table3(old, 2), strategy="random", objective="velocity", placebo=False)
    assert np.all(np.isnan(r["benchmark_walking"])) and np.all(np.isnan(r["benchmark_penalised"]))
    np.testing.assert_allclose(r["benchmark"], 2.0)


def test_source_share_view_charges_the_transfer_strategies_alone():
    """Source runs of 1300 evaluations shared by the two strategies that use POP_S: 650 each."""
    g = np.arange(12)
    cells = [c for s in range(3) for c in (cell("trgo", s, 1 / (1 + g), init=100),
                                          cell("platdata", s, 1 / (1 + g), init=100),
                                          cell("random", s, 1 / (1 + g / 2)))]
    sources = [Cell(phase="source", terrain="E0", algorithm="nsga2", strategy="random", seed=s,
                    history=dict(evals=np.array([50.0, 1300.0]), wall_s=np.array([1.0, 26.0]))) for s in range(3)]
    shares = budget.source_shares(cells, sources)
    assert shares["E1__nsga2__trgo__s0"] == (650.0, 13.0) and "E1__nsga2__random__s0" not in shares
    rows = analysis.paired_table3(cells, BG, view="source_share", shares=shares)
    r = by(rows, strategy="random", objective="stability", placebo=False)
    np.testing.assert_allclose(r["ref_evals"], 100 + 10 * BG + 650)
    np.testing.assert_allclose(r["evals"], 10 + 10 * 2 * BG)  # Random: nothing added
    np.testing.assert_allclose(r["ratio_wall_s"], 0.1 * (10 + 60) / (0.1 * 130 + 13.0))
    with pytest.raises(ValueError, match="shares"):
        analysis.paired_table3(cells, BG, view="source_share")
    with pytest.raises(ValueError, match="view must be one of"):
        analysis.paired_table3(cells, BG, view="free")


@pytest.mark.parametrize("folder", ["quick", "demo"])
def test_table3_on_committed_runs_matches_the_report(folder):
    cells = load_cells(RESULTS / folder)
    bg = 2
    rows = analysis.paired_table3(cells, bg)
    free = analysis.paired_table3(cells, bg, view="uncharged")
    init = {(c.terrain, c.algorithm, c.strategy, c.seed): c.init_evals for c in cells}
    reported = {(r["terrain"], r["algorithm"], r["strategy"], r["objective"]): r for r in table3(cells, bg)}
    placebos = [r for r in rows if r["placebo"]]
    n_seeds = len({c.seed for c in cells})
    assert len(placebos) == (0 if n_seeds < 2 else 2 * len({(c.terrain, c.algorithm) for c in cells}))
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
        assert r["test"]["p_holm"] >= r["test"]["p"] or r["placebo"] or r["test"]["budget_decided"]
    for terrain in {r["terrain"] for r in rows}:
        fam = [r["test"] for r in rows if r["terrain"] == terrain and not r["placebo"]
               and not r["test"]["budget_decided"]]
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
    r, t = (by(rows, strategy=s, objective="stability", placebo=False) for s in ("random", "trgo"))
    assert r["target"] == t["target"] == 2.0
    np.testing.assert_array_equal(r["runtimes"], [30, 30, math.inf])
    np.testing.assert_array_equal(t["runtimes"], [50, 50, 50])
    np.testing.assert_allclose(r["ecdf"], [0, 0, 2 / 3, 2 / 3, 2 / 3])
    np.testing.assert_allclose(t["ecdf"], [0, 0, 0, 1, 1])
    # differences -20, -20, inf: signed ranks 1.5, 1.5, 3 balance; Random is faster on 2 of 3
    assert t["test"] is None
    assert (r["test"]["p"], r["test"]["a12"]) == (1.0, pytest.approx(1 / 3))
    assert r["test"]["p_holm"] == 1.0
    assert (r["censored"], t["censored"]) == (1, 0)
    p = by(rows, strategy="trgo", objective="stability", placebo=True)  # the reference's own seeds
    assert p["ecdf"] is None and p["test"]["a12"] == 0.5 and math.isnan(p["test"]["p_holm"])
    np.testing.assert_array_equal(p["test"]["a"], [50, 50, 50])


def test_fixed_target_custom_target_and_default_grid():
    rows = analysis.fixed_target_runtimes(fixed_target_cells(), target_fn=lambda by, key: 1.0)
    r = by(rows, strategy="random", objective="velocity", placebo=False)
    np.testing.assert_array_equal(r["runtimes"], [30, math.inf, math.inf])
    assert r["grid"].shape == (101,) and r["grid"][0] == 0
    assert r["grid"][-1] == 70  # Tr-GO's last generation: 50 + 2 * 10
    # without Random the target is every strategy's median: here Tr-GO's own, which it reaches
    only = analysis.fixed_target_runtimes([c for c in fixed_target_cells() if c.strategy == "trgo"])
    assert {r["strategy"] for r in only} == {"trgo"} and all(np.isfinite(r["target"]) for r in only)


def test_a_grid_without_random_still_gets_a_common_target():
    """The default target falls back to the median over every strategy when Random is absent, so
    a report of a PlatData/Tr-GO-only grid is written."""
    from trgo_jax.study.analyse import analysis

    h = lambda s, k, v: cell(s, k, [v + 1.0, v])
    by = {"platdata": {0: h("platdata", 0, 1.0)}, "trgo": {0: h("trgo", 0, 3.0)}}
    assert analysis.median_final(by, "f1_mean") == 2.0
    by["random"] = {0: h("random", 0, 5.0), 1: h("random", 1, 7.0)}
    assert analysis.median_final(by, "f1_mean") == 6.0
