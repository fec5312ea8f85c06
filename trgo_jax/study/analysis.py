"""A study's analysis over its cells (docs/experiments.md): paired Table III, fixed-target runtimes,
anytime curves and final-front quality, each with an A/A placebo and Holm-adjusted p-values.

A cell is one run (terrain, algorithm, strategy, seed) as a dict: ``init_evals`` and
``init_wall_s`` (the initial population's simulations and seconds), ``history`` (per-generation
arrays, generation 0 = the initial population: ``gen``, ``evals`` and ``wall_s`` cumulative and
charged with the initial population, the population means ``f1_mean`` and ``f2_mean``, ``hv``)
and ``F`` (the final population, (N, 2): f1 = 1/Wv, f2 = St). Host code over numpy, no jit.

Conventions shared by every table:

- Strategies of one seed share its source run, so a strategy and the reference (Tr-GO) are
  compared seed by seed: ``wilcoxon_paired`` on the per-seed values, with ``a12`` and
  ``cliffs_delta`` (strategy against reference: A12 > 0.5, delta > 0 mean the strategy's values
  tend to be larger) and ``magnitude``.
- Holm's correction runs over the non-placebo comparisons of one family, by default one terrain
  (the report's table per terrain); each view of Table III is its own family.
- The placebo row (``placebo=True``) compares the placebo strategy (Random) of seed i, in the
  strategy's role, with the same strategy of seed i + 1, in the reference's role
  (``placebo_pairs``, cyclic), computed exactly like a strategy-vs-reference comparison. Its
  ratios and effect sizes show what seed-to-seed variation produces under the design; it stays
  out of the Holm family, and its p-value is conservative (see ``placebo_pairs``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from trgo_jax.moea.indicators import igd_plus
from trgo_jax.objectives import DEFAULT_PENALTY
from trgo_jax.study.results import groups
from trgo_jax.study.fronts import normalise, normalised_hypervolume, pooled_front, pooled_reference, walking_mask
from trgo_jax.study.stats import (a12, bootstrap_band, cliffs_delta, ecdf, interpolate_to_grid,
                                  magnitude, holm, placebo_pairs, runtime_to_target, wilcoxon_paired)

__all__ = ["OBJECTIVES", "compare", "paired_table3", "median_final",
           "fixed_target_runtimes", "anytime_curves", "front_quality", "QUALITY_METRICS"]

# (name, history key of the population mean), both minimised
OBJECTIVES = (("stability", "f2_mean"), ("velocity", "f1_mean"))
# final-population metrics of `front_quality`; nhv is maximised, the others minimised
QUALITY_METRICS = ("nhv", "igd_plus", "f1_walking", "f2_walking", "penalised")


def compare(a, b) -> dict:
    """Paired comparison of a strategy's per-seed values a (S,) with the reference's b (S,):
    Wilcoxon p (two-sided, exact for n <= 25), n nonzero pairs, rank-biserial correlation, A12,
    Cliff's delta and its magnitude; ``p_holm`` is filled in by the table."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    w = wilcoxon_paired(a, b)
    d = cliffs_delta(a, b)
    return dict(a=a, b=b, p=w.pvalue, n=w.n, rank_biserial=w.rank_biserial, a12=a12(a, b),
                delta=d, magnitude=magnitude(d), p_holm=math.nan)


def _holm_within(rows: list[dict], family: Sequence[str], tests_of: Callable[[dict], list]) -> None:
    """Set ``p_holm`` of the comparisons ``tests_of(row)`` over the non-placebo rows of each family."""
    fams: dict = {}
    for r in rows:
        if not r["placebo"]:
            fams.setdefault(tuple(r[k] for k in family), []).extend(tests_of(r))
    for tests in fams.values():
        for t, q in zip(tests, holm([t["p"] for t in tests])):
            t["p_holm"] = float(q)


def _vs(values: dict[str, dict[int, float]], strategy: str, reference: str) -> dict | None:
    """``compare`` of strategy -> seed -> value against the reference over their common seeds."""
    common = sorted(set(values.get(strategy, {})) & set(values.get(reference, {})))
    if strategy == reference or not common:
        return None
    return compare([values[strategy][k] for k in common], [values[reference][k] for k in common])


def _pairs(by_strategy: dict, strategy: str, reference: str, is_placebo: bool):
    """(strategy cells, reference cells) paired by seed; for the placebo, the strategy's seed i
    against its seed i + 1. None when there is nothing to pair."""
    if is_placebo:
        seeds = by_strategy.get(strategy, {})
        return placebo_pairs([seeds[k] for k in sorted(seeds)]) if len(seeds) >= 2 else None
    a, b = by_strategy.get(strategy, {}), by_strategy.get(reference, {})
    common = sorted(set(a) & set(b))
    return ([a[k] for k in common], [b[k] for k in common]) if common else None


def _ratio(cost, ref) -> np.ndarray:
    """cost / ref per seed; 1 where both are 0, inf where only ref is, NaN where both are inf."""
    cost, ref = np.asarray(cost, np.float64), np.asarray(ref, np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = cost / ref
    return np.where(ref == 0, np.where(cost == 0, 1.0, math.inf), r)


# --------------------------------------------------------------------------- Table III

def _reach(cell: dict, key: str, benchmark: float, charged: bool) -> tuple[float, float, float]:
    """(generation, evaluations, wall s) of the first generation whose mean is <= benchmark."""
    h = cell["history"]
    hit = np.flatnonzero(np.asarray(h[key]) <= benchmark)
    if hit.size == 0:
        return math.inf, math.inf, math.inf
    g = int(hit[0])
    ev, wall = float(h["evals"][g]), float(h["wall_s"][g])
    if not charged:
        ev, wall = ev - float(cell["init_evals"]), wall - float(cell["init_wall_s"])
    return float(h["gen"][g]), ev, wall


def paired_table3(cells: Sequence[dict], benchmark_generation: int, charged: bool = True,
                  reference: str = "trgo", placebo: str = "random",
                  family: Sequence[str] = ("terrain",)) -> list[dict]:
    """Table III (paper Section IV) with paired tests: one row per (terrain, algorithm,
    objective, strategy other than the reference), plus the placebo row.

    Per seed, the benchmark is the reference's population mean of the objective at
    ``benchmark_generation`` (its last generation if the run is shorter); for each side the
    first generation whose mean is <= it gives ``gens``, ``evals`` and ``wall_s`` (inf if never),
    the reference's ``ref_gens``, ``ref_evals`` and ``ref_wall_s``: (S,) arrays over ``seeds``
    (the reference's ``ref_seeds``). charged=True counts every simulation of the initial
    population (target samples, inner solver); charged=False subtracts ``init_evals`` and
    ``init_wall_s``, the paper's view ("evolution for ten generations"). Generations are the
    same in both views. ``ratio_gens``, ``ratio_evals`` and ``ratio_wall_s`` are the strategy's
    cost over the reference's per seed (> 1: the reference is faster; 1 if both are 0, inf if
    only the reference's is). ``test`` compares ``evals`` with ``ref_evals`` (``compare``).

    The reference reaches its own benchmark by ``benchmark_generation`` at the latest, by
    construction, and any other strategy may not: the benchmark is self-referential, and the
    placebo row shows how far that alone moves the ratios.
    """
    rows = []
    for (terrain, alg), by in groups(cells).items():
        for obj, key in OBJECTIVES:
            for strategy, is_placebo in [(s, False) for s in by if s != reference] + [(placebo, True)]:
                pairs = _pairs(by, strategy, reference, is_placebo)
                if pairs is None:
                    continue
                h = [c["history"] for c in pairs[1]]
                bench = np.array([hi[key][min(benchmark_generation, len(hi[key]) - 1)] for hi in h],
                                 np.float64)
                got = np.array([[_reach(c, key, b, charged) for c, b in zip(side, bench)]
                                for side in pairs], np.float64)  # (2, S, 3): gens, evals, wall_s
                r = dict(terrain=terrain, algorithm=alg, objective=obj, strategy=strategy,
                         placebo=is_placebo, charged=charged, seeds=[c["seed"] for c in pairs[0]],
                         ref_seeds=[c["seed"] for c in pairs[1]], benchmark=bench)
                for i, m in enumerate(("gens", "evals", "wall_s")):
                    r[m], r["ref_" + m], r["ratio_" + m] = got[0, :, i], got[1, :, i], _ratio(*got[:, :, i])
                r["test"] = compare(r["evals"], r["ref_evals"])
                rows.append(r)
    _holm_within(rows, family, lambda r: [r["test"]])
    return rows


# --------------------------------------------------------------------------- fixed target

def median_final(by_strategy: dict[str, dict[int, dict]], key: str, strategy: str = "random") -> float:
    """Default common target: the median over `strategy`'s seeds of its last-generation
    population mean ``history[key][-1]``. It does not depend on the reference, so it is not
    self-referential; `strategy` reaches it by its last generation in at least half its seeds.
    A grid without `strategy` takes the median over every strategy's seeds instead."""
    seeds = by_strategy.get(strategy)
    cells = list(seeds.values()) if seeds else [c for s in by_strategy.values() for c in s.values()]
    return float(np.median([c["history"][key][-1] for c in cells]))


def _grid(by: dict, grid, n_grid: int) -> np.ndarray:
    if grid is not None:
        return np.asarray(grid, np.float64)
    top = max(float(c["history"]["evals"][-1]) for seeds in by.values() for c in seeds.values())
    return np.linspace(0.0, top, n_grid)


def fixed_target_runtimes(cells: Sequence[dict], target_fn: Callable[[dict, str], float] = median_final,
                          grid=None, n_grid: int = 101, reference: str = "trgo", placebo: str = "random",
                          family: Sequence[str] = ("terrain",)) -> list[dict]:
    """Runtimes to a target common to all strategies (COCO's fixed-target view), per (terrain,
    algorithm, objective): one row per strategy and a placebo row.

    target_fn(by_strategy, history_key) -> target (default `median_final`: Random's median
    final mean). A seed's runtime is the charged evaluations (initial population included) at
    the first generation whose population mean is <= the target, inf if never within its run.
    Rows hold ``target``, ``seeds``, ``runtimes`` (S,), ``grid`` (B,) budgets (default: B = n_grid
    points from 0 to the largest final evaluations of the terrain and algorithm), ``ecdf`` (B,)
    the share of seeds that reached the target within each budget, and ``test``: ``compare`` of
    the runtimes with the reference's (None for the reference's own row). The placebo row has
    only ``test``, the placebo's seed i against seed i + 1.
    """
    rows = []
    for (terrain, alg), by in groups(cells).items():
        g = _grid(by, grid, n_grid)
        for obj, key in OBJECTIVES:
            target = float(target_fn(by, key))
            rt = {s: dict(zip(seeds, runtime_to_target(
                [c["history"][key] for c in seeds.values()], target,
                cost=[c["history"]["evals"] for c in seeds.values()]))) for s, seeds in by.items()}
            base = dict(terrain=terrain, algorithm=alg, objective=obj, target=target, grid=g)
            for s, seeds in by.items():
                r = np.array(list(rt[s].values()))
                rows.append(dict(base, strategy=s, placebo=False, seeds=list(seeds), runtimes=r,
                                 ecdf=ecdf(r, g), test=_vs(rt, s, reference)))
            if len(by.get(placebo, {})) >= 2:
                rows.append(dict(base, strategy=placebo, placebo=True, seeds=list(by[placebo]),
                                 runtimes=None, ecdf=None, test=compare(*placebo_pairs(rt[placebo]))))
    _holm_within(rows, family, lambda r: [r["test"]] if r["test"] is not None else [])
    return rows


# --------------------------------------------------------------------------- anytime curves

def anytime_curves(cells: Sequence[dict], key: str = "hv", grid=None, n_grid: int = 101,
                   n_boot: int = 2000, seed: int = 0) -> list[dict]:
    """Median over seeds of a per-generation metric against charged simulations, with a
    percentile-bootstrap band of the median (95 %), one row per (terrain, algorithm, strategy).

    Each seed's ``history[key]`` is put on the budget grid (``interpolate_to_grid``: the value
    after the last generation completed within the budget), NaN before its initial population
    is complete and beyond its last generation, so a shorter run is not extended. Rows hold
    ``key``, ``grid`` (B,) (default as in `fixed_target_runtimes`), ``seeds``, ``curves`` (S, B),
    ``median``, ``lo``, ``hi`` (B,) (NaN where no seed has a value).
    """
    rows = []
    for (terrain, alg), by in groups(cells).items():
        g = _grid(by, grid, n_grid)
        for s, seeds in by.items():
            ev = [np.asarray(c["history"]["evals"], np.float64) for c in seeds.values()]
            C = interpolate_to_grid(ev, [c["history"][key] for c in seeds.values()], g)
            C[g[None, :] > np.array([e[-1] for e in ev])[:, None]] = np.nan
            band = bootstrap_band(C, n_boot=n_boot, seed=seed)
            rows.append(dict(terrain=terrain, algorithm=alg, strategy=s, key=key, grid=g,
                             seeds=list(seeds), curves=C, median=band.median, lo=band.lo, hi=band.hi))
    return rows


# --------------------------------------------------------------------------- front quality

def _quality(F: np.ndarray, ideal, nadir, front_n: np.ndarray | None, penalty: float) -> dict[str, float]:
    """`QUALITY_METRICS` of one final population F (N, 2); front_n: the pooled front, normalised."""
    F = np.asarray(F, np.float64)
    ok = walking_mask(F, penalty)
    walk = F[ok]
    if front_n is None:
        nhv = igd = math.nan
    else:  # rows that do not walk are masked out of IGD+; the nadir keeps them finite
        nhv = normalised_hypervolume(F, ideal, nadir)
        igd = float(igd_plus(normalise(np.where(ok[:, None], F, nadir), ideal, nadir), front_n, ok))
    return dict(nhv=nhv, igd_plus=igd,
                f1_walking=float(walk[:, 0].mean()) if ok.any() else math.nan,
                f2_walking=float(walk[:, 1].mean()) if ok.any() else math.nan,
                penalised=float(1.0 - ok.mean()))


def front_quality(cells: Sequence[dict], penalty: float = DEFAULT_PENALTY, reference: str = "trgo",
                  placebo: str = "random", tested: Sequence[str] = ("nhv", "igd_plus"),
                  family: Sequence[str] = ("terrain",)) -> list[dict]:
    """Quality of the final populations, one row per (terrain, algorithm, strategy) and a
    placebo row per (terrain, algorithm).

    The reference set is pooled per (terrain, algorithm) over every strategy and seed: the
    ideal and nadir of the pooled walking non-dominated set normalise the objectives
    (``pooled_reference``), ``nhv`` is the hypervolume to (1.1, 1.1) in that space (at most
    1.21), ``igd_plus`` is IGD+ of the walking rows to the pooled front in the same space (0:
    the population weakly dominates all of it; inf: nothing walks; both NaN where nothing
    walks in the whole terrain and algorithm). ``f1_walking`` and ``f2_walking`` are the
    objective means over the walking rows (no objective at the penalty: neither fallen nor
    reversed), with ``penalised`` the share of the other rows beside them. Rows hold ``seeds`` and
    ``values``: metric -> (S,); ``tests``: metric -> ``compare`` against the reference, for each
    metric in `tested` (empty for the reference's own row; the placebo row has tests only).
    """
    unknown = set(tested) - set(QUALITY_METRICS)
    if unknown:
        raise ValueError(f"tested must name metrics among {sorted(QUALITY_METRICS)}, got {sorted(unknown)}")
    rows = []
    for (terrain, alg), by in groups(cells).items():
        fronts = [c["F"] for seeds in by.values() for c in seeds.values()]
        if any(walking_mask(F, penalty).any() for F in fronts):
            ideal, nadir = pooled_reference(fronts, penalty)
            front_n = normalise(pooled_front(fronts, penalty), ideal, nadir)
        else:  # nothing walks anywhere: no front to measure against
            ideal = nadir = front_n = None
        q = {s: {k: _quality(c["F"], ideal, nadir, front_n, penalty) for k, c in seeds.items()}
             for s, seeds in by.items()}
        per_metric = {m: {s: {k: v[m] for k, v in per.items()} for s, per in q.items()} for m in tested}
        base = dict(terrain=terrain, algorithm=alg, ideal=ideal, nadir=nadir)
        for s, seeds in by.items():
            tests = {m: _vs(per_metric[m], s, reference) for m in tested}
            rows.append(dict(base, strategy=s, placebo=False, seeds=list(seeds),
                             values={m: np.array([v[m] for v in q[s].values()]) for m in QUALITY_METRICS},
                             tests={m: t for m, t in tests.items() if t is not None}))
        if len(by.get(placebo, {})) >= 2:
            rows.append(dict(base, strategy=placebo, placebo=True, seeds=list(by[placebo]), values=None,
                             tests={m: compare(*placebo_pairs(per_metric[m][placebo])) for m in tested}))
    _holm_within(rows, family, lambda r: list(r["tests"].values()))
    return rows
