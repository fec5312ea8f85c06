"""Costs to reach a level, over a study's cells (docs/experiments.md): runtimes to a target common
to all strategies (the primary comparison) and the paper's Table III in both directions, each
row paired by seed against the reference with its A/A placebo. Final quality, hypervolume at
equal budgets and anytime curves are `trgo_jax.study.analyse.quality`'s.

A cell is one run (terrain, algorithm, strategy, seed), a `trgo_jax.study.core.cell.Cell`: ``init_evals`` and
``init_wall_s`` (the initial population's simulations and seconds), ``history`` (per-generation
arrays, generation 0 = the initial population: ``gen``, ``evals`` and ``wall_s`` cumulative and
charged with the initial population, the population means ``f1_mean`` and ``f2_mean`` (penalty
included), ``hv`` against the fixed per-terrain reference point, and where recorded
``f1_mean_walking``, ``f2_mean_walking`` and ``walking_fraction``) and ``F`` (the final
population, (N, 2): f1 = 1/Wv, f2 = St). Host code over numpy, no jit.

Conventions shared by every table (`trgo_jax.study.analyse.comparison`):

- a strategy and the reference (Tr-GO by default) are compared seed by seed (the strategies of
  one seed share its source run): Wilcoxon signed-rank, A12, Cliff's delta, and for costs the
  TOST within ±25 % with its bootstrap interval, and the budget check;
- costs are in one of three accountings (``view``, `trgo_jax.study.analyse.budget.VIEWS`): charged
  with the initial population, not charged, or charged with the source run's share too;
- Holm's correction runs over the comparisons of one table (one call), per terrain by default;
  the placebo and the rows the budgets decide stay out of it;
- the placebo row compares the reference's seed i (in the strategy's role) with its seed i + 1
  (in the reference's), computed exactly like the other rows; its p-value is conservative
  (`stats.placebo_pairs`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from trgo_jax.study.analyse.budget import cost_offset, floor
from trgo_jax.study.analyse.comparison import compare, holm_within, pairs, ratio, roles
from trgo_jax.study.analyse.results import cost_at, first_reach, groups
from trgo_jax.study.analyse.speedup import OBJECTIVES as SPEEDUP_OBJECTIVES
from trgo_jax.study.analyse.stats import ecdf
from trgo_jax.study.core.cell import Cell

__all__ = ["OBJECTIVES", "TARGETS", "DIRECTIONS", "paired_table3", "median_final", "fixed_target_runtimes",
           "grid_of"]

# (name, history key of the population mean), both minimised: speedup.OBJECTIVES without the symbols
OBJECTIVES = tuple((name, key) for name, key, _ in SPEEDUP_OBJECTIVES)
# fixed targets: (name, history key, "min" or "max"); hv is the fixed per-terrain reference point's
TARGETS = OBJECTIVES[0] + ("min",), OBJECTIVES[1] + ("min",), ("hypervolume", "hv", "max")
DIRECTIONS = ("paper", "reversed")
_WALKING = {"f1_mean": "f1_mean_walking", "f2_mean": "f2_mean_walking"}


def _cost(cell: Cell, g: int | None, view: str, *, shares) -> tuple[float, float, float]:
    """(generation, evaluations, wall s) of generation index g in `view`; inf where g is None."""
    gen, ev, wall = cost_at(cell.history, g)
    if g is None:
        return gen, ev, wall
    extra_ev, extra_wall = cost_offset(cell, view, shares)
    return gen, ev + extra_ev, wall + extra_wall


def _walking(cell: Cell, key: str, g: int | None) -> tuple[float, float]:
    """(walking-only mean of the objective, penalised share) of the population at generation
    index g; NaN where g is None or the history does not record them."""
    h = cell.history
    wk = _WALKING.get(key)
    if g is None or wk not in h or "walking_fraction" not in h:
        return math.nan, math.nan
    return float(h[wk][g]), 1.0 - float(h["walking_fraction"][g])


# --------------------------------------------------------------------------- Table III

def paired_table3(cells: Sequence[Cell], benchmark_generation: int, *, view: str = "charged",
                  reference: str = "trgo", placebo: str | None = None, directions: Sequence[str] = ("paper",),
                  shares: Mapping | None = None, family: Sequence[str] = ("terrain",),
                  n_boot: int = 2000, seed: int = 0) -> list[dict]:
    """Table III (paper Section IV) with paired tests: one row per (terrain, algorithm,
    objective, direction, strategy other than the reference), plus the placebo row.

    direction "paper": per seed, the benchmark is the reference's population mean of the
    objective at ``benchmark_generation`` (its last generation if the run is shorter); ratios
    are the strategy's cost over the reference's. "reversed": the benchmark is the strategy's
    own mean at that generation and ratios are the reference's cost over the strategy's. In
    both, the benchmark's owner reaches it by ``benchmark_generation`` at the latest, by
    construction, so a ratio > 1 favours the owner: the two directions bound what the
    self-reference does.

    For each side the first generation whose mean is <= the benchmark gives ``gens``,
    ``evals`` and ``wall_s`` (inf if never), the reference's ``ref_gens``, ``ref_evals`` and
    ``ref_wall_s``: (S,) over ``seeds`` (the reference's ``ref_seeds``), in accounting ``view``
    (`trgo_jax.study.analyse.budget`; ``shares`` from `budget.source_shares` for "source_share").
    ``ratio_gens``, ``ratio_evals``, ``ratio_wall_s``: per seed, 1 if both are 0, inf if only
    the denominator is. ``benchmark`` (S,) is the owner's penalised mean; ``benchmark_walking``
    and ``benchmark_penalised`` (S,) the same population's walking-only mean and penalised
    share (NaN where the history does not record them). ``test``: `comparison.compare` of
    ``evals`` with ``ref_evals`` (kind "cost"; floors: each side's least cost in ``view``).
    """
    unknown = set(directions) - set(DIRECTIONS)
    if unknown:
        raise ValueError(f"directions must be among {DIRECTIONS}, got {sorted(unknown)}")
    rows = []
    for (terrain, alg), by in groups(cells).items():
        for obj, key in OBJECTIVES:
            for direction in directions:
                for strategy, is_placebo in roles(by, reference, placebo):
                    pr = pairs(by, strategy, reference, is_placebo=is_placebo)
                    if pr is None:
                        continue
                    owner = pr[1] if direction == "paper" else pr[0]
                    g_bench = [min(benchmark_generation, len(c.history[key]) - 1) for c in owner]
                    bench = np.array([c.history[key][g] for c, g in zip(owner, g_bench)], np.float64)
                    walk = np.array([_walking(c, key, g) for c, g in zip(owner, g_bench)], np.float64)
                    got = np.array([[_cost(c, first_reach(c.history, key, b), view, shares=shares)
                                     for c, b in zip(side, bench)]
                                    for side in pr], np.float64)  # (2, S, 3): gens, evals, wall_s
                    num, den = (0, 1) if direction == "paper" else (1, 0)
                    r = dict(terrain=terrain, algorithm=alg, objective=obj, direction=direction, strategy=strategy,
                             placebo=is_placebo, view=view, seeds=[c.seed for c in pr[0]],
                             ref_seeds=[c.seed for c in pr[1]], benchmark=bench,
                             benchmark_walking=walk[:, 0], benchmark_penalised=walk[:, 1])
                    for i, m in enumerate(("gens", "evals", "wall_s")):
                        r[m], r["ref_" + m] = got[0, :, i], got[1, :, i]
                        r["ratio_" + m] = ratio(got[num, :, i], got[den, :, i])
                    names = ((f"{reference} i", f"{reference} i+1") if is_placebo else (strategy, reference))
                    r["test"] = compare(r["evals"], r["ref_evals"], kind="cost", names=names, n_boot=n_boot,
                                        seed=seed, floors=(floor(pr[0], view, shares), floor(pr[1], view, shares)))
                    rows.append(r)
    holm_within(rows, family, lambda r: [r["test"]])
    return rows


# --------------------------------------------------------------------------- fixed target

def median_final(by_strategy: dict[str, dict[int, dict]], key: str, strategy: str = "random") -> float:
    """Default common target: the median over `strategy`'s seeds of its last-generation value
    ``history[key][-1]`` (a population mean, or the hypervolume). It does not depend on the
    reference, so it is not self-referential; `strategy` reaches it by its last generation in
    at least half its seeds. A grid without `strategy` takes the median over every strategy's
    seeds instead."""
    seeds = by_strategy.get(strategy)
    cells = list(seeds.values()) if seeds else [c for s in by_strategy.values() for c in s.values()]
    return float(np.median([c.history[key][-1] for c in cells]))


def grid_of(by: dict, grid=None, n_grid: int = 101) -> np.ndarray:
    """Budgets (B,): `grid`, or n_grid points from 0 to the largest final charged evaluations."""
    if grid is not None:
        return np.asarray(grid, np.float64)
    top = max(float(c.history["evals"][-1]) for seeds in by.values() for c in seeds.values())
    return np.linspace(0.0, top, n_grid)


def fixed_target_runtimes(cells: Sequence[Cell], target_fn: Callable[[dict, str], float] = median_final, *,
                          grid=None, n_grid: int = 101, reference: str = "trgo", placebo: str | None = None,
                          view: str = "charged", shares: Mapping | None = None,
                          family: Sequence[str] = ("terrain",), n_boot: int = 2000, seed: int = 0) -> list[dict]:
    """Runtimes to a target common to all strategies (COCO's fixed-target view), per (terrain,
    algorithm, target of ``TARGETS``: the St and 1/Wv population means, minimised, and the
    hypervolume against the fixed per-terrain reference point, maximised): one row per strategy
    and the placebo row.

    target_fn(by_strategy, history_key) -> target (default `median_final`: Random's median
    final value). A seed's runtime is its cost in ``view`` (default charged: the initial
    population included) at the first generation at or past the target, inf if never within
    its run (censored). Rows hold ``target``, ``sense`` ("min"/"max"), ``seeds``,
    ``runtimes`` (S,), ``censored`` (the number of inf runtimes), ``walking_at_target`` and
    ``penalised_at_target`` (S,): the walking-only mean and penalised share of the population
    that first met a mean target (NaN where censored, for hv, or not recorded), ``grid`` (B,)
    (`grid_of`), ``ecdf`` (B,): the share of seeds at the target within each budget, and
    ``test``: `comparison.compare` (kind "cost") of the runtimes with the reference's (None for
    the reference's own row). A censored run ranks above every finite one, which is what "never
    reached" means; the censored count says how many. The placebo row (the reference's seed i
    against seed i + 1) has ``seeds`` and ``test`` only.
    """
    rows = []
    for (terrain, alg), by in groups(cells).items():
        g = grid_of(by, grid, n_grid)
        for obj, key, sense in TARGETS:
            target = float(target_fn(by, key))
            hit = {s: {k: first_reach(c.history, key, target, sense=sense) for k, c in seeds.items()}
                   for s, seeds in by.items()}
            rt = {s: {k: _cost(c, hit[s][k], view, shares=shares)[1] for k, c in seeds.items()}
                  for s, seeds in by.items()}
            base = dict(terrain=terrain, algorithm=alg, objective=obj, sense=sense, target=target, view=view, grid=g)
            for s, seeds in by.items():
                r = np.array([rt[s][k] for k in seeds])
                walk = np.array([_walking(c, key, hit[s][k]) for k, c in seeds.items()], np.float64)
                test = None
                pr = pairs(by, s, reference, is_placebo=False)
                if pr is not None:
                    test = compare([rt[s][c.seed] for c in pr[0]], [rt[reference][c.seed] for c in pr[1]],
                                   kind="cost", names=(s, reference), n_boot=n_boot, seed=seed,
                                   floors=(floor(pr[0], view, shares), floor(pr[1], view, shares)))
                rows.append(dict(base, strategy=s, placebo=False, seeds=list(seeds), runtimes=r,
                                 censored=int(np.sum(np.isinf(r))), walking_at_target=walk[:, 0],
                                 penalised_at_target=walk[:, 1], ecdf=ecdf(r, g), test=test))
            s = placebo or reference
            pr = pairs(by, s, reference, is_placebo=True)
            if pr is not None:
                fl = floor(pr[0], view, shares)
                test = compare([rt[s][c.seed] for c in pr[0]], [rt[s][c.seed] for c in pr[1]], kind="cost",
                               floors=(fl, fl), names=(f"{s} i", f"{s} i+1"), n_boot=n_boot, seed=seed)
                rows.append(dict(base, strategy=s, placebo=True, seeds=[c.seed for c in pr[0]], runtimes=None,
                                 censored=None, walking_at_target=None, penalised_at_target=None, ecdf=None,
                                 test=test))
    holm_within(rows, family, lambda r: [r["test"]])
    return rows
