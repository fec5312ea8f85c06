"""What the strategies' runs reach, over a study's cells (docs/experiments.md): hypervolume at equal
charged evaluations and at the end, the final populations' quality in a normalised space, and
anytime curves; each comparison paired by seed against the reference, with the reference's A/A
placebo and Holm's correction over the table (`trgo_jax.study.analyse.comparison`). Cells are as in
`trgo_jax.study.analyse.analysis`. Host code over numpy, no jit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from trgo_jax.pareto import igd_plus
from trgo_jax.study.analyse.analysis import grid_of
from trgo_jax.study.analyse.comparison import compare, holm_within, pairs
from trgo_jax.study.analyse.fronts import normalise, normalised_hypervolume, pooled_front, pooled_reference, walking_mask
from trgo_jax.study.analyse.results import groups, penalty_of, value_at_evals
from trgo_jax.study.analyse.stats import bootstrap_band, interpolate_to_grid
from trgo_jax.study.core.cell import Cell

__all__ = ["hv_at_budget", "anytime_curves", "front_quality", "QUALITY_METRICS", "AT"]

# final-population metrics of `front_quality`; nhv is maximised, the others minimised
QUALITY_METRICS = ("nhv", "igd_plus", "f1_walking", "f2_walking", "penalised")
AT = ("budget", "end")  # where `hv_at_budget` reads the hypervolume


def _rows(by: dict, reference: str, placebo: str | None) -> list[tuple[str, bool, list[int]]]:
    """(strategy, is_placebo, seeds) of a table's rows: every strategy, then the placebo (default:
    the reference) where it has 2 seeds."""
    s = placebo or reference
    out = [(k, False, list(seeds)) for k, seeds in by.items()]
    return out + ([(s, True, sorted(by[s]))] if len(by.get(s, {})) >= 2 else [])


def _test(values: dict[str, dict[int, float]], by: dict, strategy: str, *, is_placebo: bool, reference: str, kind,
          n_boot: int, seed: int) -> dict | None:
    """`comparison.compare` of strategy -> seed -> value against the reference by seed (the placebo:
    its seed i against its seed i + 1); None for the reference's own row or nothing to pair."""
    pr = pairs(by, strategy, reference, is_placebo=is_placebo)
    if pr is None:
        return None
    other = strategy if is_placebo else reference
    return compare([values[strategy][c.seed] for c in pr[0]], [values[other][c.seed] for c in pr[1]],
                   kind=kind, n_boot=n_boot, seed=seed)


# --------------------------------------------------------------------------- equal budgets

def hv_at_budget(cells: Sequence[Cell], *, reference: str = "trgo", placebo: str | None = None, key: str = "hv",
                 budget: float | None = None, family: Sequence[str] = ("terrain",), n_boot: int = 2000,
                 seed: int = 0) -> list[dict]:
    """Hypervolume at equal charged evaluations and at the end, one row per (terrain, algorithm,
    ``at`` in ``AT``, strategy) and the placebo row of each.

    The value is ``history[key]``, the hypervolume against the fixed per-terrain reference
    point, rescaled by the pooled range of the terrain and algorithm: (hv - lo) / (hi - lo)
    with ``lo`` and ``hi`` the smallest and largest value of any strategy, seed and generation
    (typically an initial population and the best final one). 0 is the worst population of the
    study, 1 its best, so the margin ±0.02 is 2 % of the progress the study spans (the fixed
    reference point is far from the fronts, so hv / hi would put every run within 1 % of
    every other and make any margin meaningless). at "budget": after the last generation
    completed within ``budget`` charged evaluations (default: the smallest final charged budget
    of the terrain and algorithm's cells, so every run has a value there), ``value_at_evals``;
    at "end": after the run's last generation, at whatever budget it spent (``evals``, (S,),
    per seed, at both points: where the generation read ended). Rows hold ``budget``, ``lo``,
    ``hi``, ``seeds``, ``values`` (S,), ``evals`` (S,) and ``test``: `comparison.compare` of
    ``values`` with the reference's (kind "hv": the TOST of the paired difference within
    ±0.02), None for the reference's own row; the placebo row (the reference's seed i against
    seed i + 1) has ``seeds`` and ``test``.
    """
    rows = []
    for (terrain, alg), by in groups(cells).items():
        every = [c for seeds in by.values() for c in seeds.values()]
        b = min(float(c.history["evals"][-1]) for c in every) if budget is None else float(budget)
        lo = min(float(np.nanmin(c.history[key])) for c in every)
        hi = max(float(np.nanmax(c.history[key])) for c in every)
        span = hi - lo if hi > lo else math.nan
        for at in AT:
            ev: dict = {}
            values: dict = {}
            for s, seeds in by.items():
                for k, c in seeds.items():
                    h = c.history
                    i = int(np.searchsorted(h["evals"], b, side="right")) - 1 if at == "budget" else len(h["evals"]) - 1
                    ev.setdefault(s, {})[k] = float(h["evals"][i]) if i >= 0 else math.nan
                    raw = value_at_evals(h, key, b) if at == "budget" else float(h[key][-1])
                    values.setdefault(s, {})[k] = (raw - lo) / span
            base = dict(terrain=terrain, algorithm=alg, at=at, key=key, budget=b, lo=lo, hi=hi)
            for s, is_placebo, seeds in _rows(by, reference, placebo):
                rows.append(dict(base, strategy=s, placebo=is_placebo, seeds=seeds,
                                 values=None if is_placebo else np.array([values[s][k] for k in seeds]),
                                 evals=None if is_placebo else np.array([ev[s][k] for k in seeds]),
                                 test=_test(values, by, s, is_placebo=is_placebo, reference=reference, kind="hv",
                                            n_boot=n_boot, seed=seed)))
    holm_within(rows, family, lambda r: [r["test"]])
    return rows


# --------------------------------------------------------------------------- anytime curves

def anytime_curves(cells: Sequence[Cell], key: str = "hv", *, grid=None, n_grid: int = 101,
                   n_boot: int = 2000, seed: int = 0) -> list[dict]:
    """Median over seeds of a per-generation metric against charged simulations, with a
    percentile-bootstrap band of the median (95 %), one row per (terrain, algorithm, strategy).

    Each seed's ``history[key]`` is put on the budget grid (``interpolate_to_grid``: the value
    after the last generation completed within the budget), NaN before its initial population
    is complete and beyond its last generation, so a shorter run is not extended. Rows hold
    ``key``, ``grid`` (B,) (default `analysis.grid_of`), ``seeds``, ``curves`` (S, B),
    ``median``, ``lo``, ``hi`` (B,) (NaN where no seed has a value).
    """
    rows = []
    for (terrain, alg), by in groups(cells).items():
        g = grid_of(by, grid, n_grid)
        for s, seeds in by.items():
            ev = [np.asarray(c.history["evals"], np.float64) for c in seeds.values()]
            C = interpolate_to_grid(ev, [c.history[key] for c in seeds.values()], g)
            C[g[None, :] > np.array([e[-1] for e in ev])[:, None]] = np.nan
            band = bootstrap_band(C, n_boot=n_boot, seed=seed)
            rows.append(dict(terrain=terrain, algorithm=alg, strategy=s, key=key, grid=g,
                             seeds=list(seeds), curves=C, median=band.median, lo=band.lo, hi=band.hi))
    return rows


# --------------------------------------------------------------------------- front quality

def _quality(F: np.ndarray, ideal, nadir, *, front_n: np.ndarray | None, penalty: float) -> dict[str, float]:
    """`QUALITY_METRICS` of one final population F (N, 2); front_n: the pooled front, normalised."""
    F = np.asarray(F, np.float64)
    ok = walking_mask(F, penalty)
    walk = F[ok]
    if front_n is None:
        nhv = igd = math.nan
    else:  # rows that do not walk are masked out of IGD+; the nadir keeps them finite
        nhv = normalised_hypervolume(F, ideal, nadir)
        igd = igd_plus(normalise(np.where(ok[:, None], F, nadir), ideal, nadir), front_n, ok)
    return dict(nhv=nhv, igd_plus=igd,
                f1_walking=float(walk[:, 0].mean()) if ok.any() else math.nan,
                f2_walking=float(walk[:, 1].mean()) if ok.any() else math.nan,
                penalised=float(1.0 - ok.mean()))


def front_quality(cells: Sequence[Cell], *, penalty: float | None = None, reference: str = "trgo",
                  placebo: str | None = None, tested: Sequence[str] = ("nhv", "igd_plus"),
                  family: Sequence[str] = ("terrain",), n_boot: int = 2000, seed: int = 0) -> list[dict]:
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
    ``values``: metric -> (S,); ``tests``: metric -> `comparison.compare` against the reference
    (kind "hv" for nhv: the TOST within ±0.02), for each metric in `tested` (empty for the
    reference's own row; the placebo row, the reference's seed i against seed i + 1, has tests
    only). The final populations of strategies with unequal budgets are compared as they are:
    `hv_at_budget` compares at equal charged evaluations. ``penalty``: the failure penalty
    (default: the one the cells record, `results.penalty_of`).
    """
    unknown = set(tested) - set(QUALITY_METRICS)
    if unknown:
        raise ValueError(f"tested must name metrics among {sorted(QUALITY_METRICS)}, got {sorted(unknown)}")
    penalty = penalty_of(cells) if penalty is None else penalty
    rows = []
    for (terrain, alg), by in groups(cells).items():
        fronts = [c.F for seeds in by.values() for c in seeds.values()]
        if any(walking_mask(F, penalty).any() for F in fronts):
            ideal, nadir = pooled_reference(fronts, penalty)
            front_n = normalise(pooled_front(fronts, penalty), ideal, nadir)
        else:  # nothing walks anywhere: no front to measure against
            ideal = nadir = front_n = None
        q = {s: {k: _quality(c.F, ideal, nadir, front_n=front_n, penalty=penalty) for k, c in seeds.items()}
             for s, seeds in by.items()}
        per_metric = {m: {s: {k: v[m] for k, v in per.items()} for s, per in q.items()} for m in tested}
        base = dict(terrain=terrain, algorithm=alg, ideal=ideal, nadir=nadir)
        for s, is_placebo, seeds in _rows(by, reference, placebo):
            tests = {m: _test(per_metric[m], by, s, is_placebo=is_placebo, reference=reference,
                              kind="hv" if m == "nhv" else None, n_boot=n_boot, seed=seed) for m in tested}
            rows.append(dict(base, strategy=s, placebo=is_placebo, seeds=seeds,
                             values=None if is_placebo else {m: np.array([q[s][k][m] for k in seeds])
                                                             for m in QUALITY_METRICS},
                             tests={m: t for m, t in tests.items() if t is not None}))
    holm_within(rows, family, lambda r: list(r["tests"].values()))
    return rows
