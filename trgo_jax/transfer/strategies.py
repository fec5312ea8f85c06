"""The three initial-population strategies compared throughout (paper Section III.D; docs/transfer.md): random, platdata, trgo.

Each returns exactly ``n`` evaluated individuals in the unit box, with every target simulation it
spent counted and the wall time of the whole strategy measured.

- ``random``: ``n`` random target samples (``sample_fn``), evaluated: ``n`` simulations.
- ``platdata`` (the paper's PlatData): ``POP_S`` (the best ``n_source`` source gaits by
  non-dominated sorting of the source objectives) used directly, re-evaluated on the target
  (``m`` simulations). The paper's population is 200 while ``POP_S`` has 100, so the remaining
  ``n - m`` are random target samples (``n - m`` simulations). Total ``n``.
- ``trgo`` (Tr-GIGP, paper Algorithm 3): ``n_target_samples`` random target samples (default
  ``n - m``) evaluated, outliers dropped, TCA fitted, one transferred gait per ``POP_S`` member
  found by the inner solver (its simulations count). The population is the ``m`` transferred gaits
  plus the best distinct evaluated target samples by (non-dominated rank, crowding distance),
  outliers included (with their penalty objectives) only if needed; if that still leaves fewer
  than ``n`` distinct gaits (``nearest`` picks its gaits among the samples, and keeps one copy of
  a sample chosen for several source points), fresh random samples fill the rest (counted). With the defaults ``trgo`` differs from ``platdata`` only in what it
  puts in place of ``POP_S``.

When ``m > n`` only the best ``n`` source gaits are used.
"""

from __future__ import annotations

import dataclasses
import time

import jax
import jax.numpy as jnp
import numpy as np

from .evaluation import CountedEvaluator, concat, take
from .gigp import tr_gigp

STRATEGIES = ("random", "platdata", "trgo")


@dataclasses.dataclass(frozen=True)
class InitialPopulation:
    """X: (n, D) in [0, 1], F: (n, k) target objectives, metrics: dict of (n,) arrays,
    n_evals: target simulations spent by the strategy, wall_s: its wall time in seconds,
    breakdown: simulations per stage (``target_samples``, ``source_reeval``, ``inner``, ``fill``),
    info: strategy extras (``trgo``: the ``GIGPResult`` under ``"gigp"``)."""

    X: np.ndarray
    F: np.ndarray
    metrics: dict
    n_evals: int
    wall_s: float
    breakdown: dict
    info: dict = dataclasses.field(default_factory=dict)


def best_by_nds(F, k: int, valid=None) -> np.ndarray:
    """Indices of the best ``k`` rows of ``F`` by (non-dominated rank, -crowding distance).

    ``valid``: optional (N,) bool; only those rows are candidates. Invalid rows are ranked as +inf
    objectives (last, alone in their front), which leaves the valid rows' ranks and crowding
    unchanged and keeps one compiled sort per shape of ``F`` whatever ``k`` and ``valid`` are.
    """
    F = np.asarray(F, np.float64)
    if valid is not None:
        valid = np.asarray(valid, bool)
        F = np.where(valid[:, None], F, np.inf)
    k = min(int(k), len(F) if valid is None else int(valid.sum()))
    if k <= 0:
        return np.zeros(0, int)
    return np.asarray(_order(F))[:k]


@jax.jit
def _order(F):
    from trgo_jax.moea.operators import survival_rank_crowding

    # survival returns the survivors as a set (earlier fronts in no particular order): order all
    # of them by (rank, -crowding) here
    idx, rank, crowd = survival_rank_crowding(F, F.shape[0])
    return idx[jnp.lexsort((-crowd, rank))]


def _default_sample_fn(evaluate):
    """The random gaits of the evaluator's robot (``trgo_jax.sim`` evaluators carry one), else
    the default robot's."""
    from trgo_jax.robots import get_robot

    robot = getattr(evaluate, "robot", None)
    return get_robot().sample if robot is None else robot.sample


def _sample(sample_fn, key, n: int, n_dim: int | None) -> np.ndarray:
    X = np.asarray(sample_fn(key, n), np.float64)
    if X.ndim != 2 or X.shape[0] != n:
        raise ValueError(f"sample_fn(key, {n}) returned shape {X.shape}, expected ({n}, D)")
    if n_dim is not None and X.shape[1] != n_dim:
        raise ValueError(f"sample_fn returns {X.shape[1]} variables, the source gaits have {n_dim}")
    if not np.all(np.isfinite(X)) or X.min() < 0 or X.max() > 1:
        raise ValueError("sample_fn must return finite points inside the unit box [0, 1]")
    return X


def initial_population(
    strategy: str,
    key: jax.Array,
    evaluate,
    n: int,
    *,
    X_source=None,
    F_source=None,
    n_source: int = 100,
    sample_fn=None,
    n_target_samples: int | None = None,
    solver: str = "es",
    solver_options: dict | None = None,
    dim: int = 20,
    mu: float = 0.5,
    gamma: float = 0.3,
    scale: str = "standardize",
) -> InitialPopulation:
    """Initial population of ``n`` individuals on the target evaluated by ``evaluate``.

    Args:
      strategy: ``"random"``, ``"platdata"`` or ``"trgo"`` (see module docstring).
      key: PRNG key for sampling and the inner solver.
      evaluate: target evaluator ``X: (N, D) -> (F: (N, k), metrics)`` with ``fell``/``reversed``.
      n: population size (paper: 200).
      X_source, F_source: the final source population ``(M, D)`` and its source objectives
        ``(M, k)``; ``POP_S`` is its best ``n_source`` (paper: 100) by non-dominated sorting.
        Needed by ``platdata`` and ``trgo``.
      sample_fn: ``(key, count) -> (count, D)`` in the unit box; default the ``sample`` of
        ``evaluate.robot`` (a :class:`trgo_jax.robots.Robot`), or the hexapod's.
      n_target_samples: ``trgo`` only; default ``n - m``.
      solver, solver_options, dim, mu, gamma, scale: ``trgo`` only, passed to ``tr_gigp``.
    """
    if strategy not in STRATEGIES:
        raise ValueError(f"unknown strategy {strategy!r}; allowed: {STRATEGIES}")
    if not (isinstance(n, (int, np.integer)) and n >= 1):
        raise ValueError(f"n must be a positive integer, got {n!r}")
    sample_fn = _default_sample_fn(evaluate) if sample_fn is None else sample_fn
    t0 = time.perf_counter()
    k_sample, k_fill, k_inner = jax.random.split(key, 3)

    if strategy == "random":
        ev = CountedEvaluator(evaluate)
        X = _sample(sample_fn, k_sample, n, None)
        F, metrics = ev(X)
        return InitialPopulation(X, F, metrics, ev.count, time.perf_counter() - t0,
                                 {"target_samples": ev.count})

    if X_source is None or F_source is None:
        raise ValueError(f"strategy {strategy!r} needs X_source and F_source (the source population)")
    X_source = np.asarray(X_source, np.float64)
    F_source = np.asarray(F_source, np.float64)
    if X_source.ndim != 2 or F_source.ndim != 2 or X_source.shape[0] != F_source.shape[0] or not len(X_source):
        raise ValueError(
            f"X_source (M, D) and F_source (M, k) must be non-empty with the same M, got {X_source.shape}, {F_source.shape}"
        )
    if not np.all(np.isfinite(F_source)):
        raise ValueError("F_source contains non-finite objectives")
    D = X_source.shape[1]
    pop_s = best_by_nds(F_source, min(n_source, n))
    Xs, Fs = X_source[pop_s], F_source[pop_s]
    m = len(pop_s)
    ev = CountedEvaluator(evaluate, n_obj=F_source.shape[1])

    if strategy == "platdata":
        F, metrics = ev(Xs)
        X = Xs
        breakdown = {"source_reeval": m, "target_samples": 0}
        if n > m:
            Xr = _sample(sample_fn, k_sample, n - m, D)
            Fr, mr = ev(Xr)
            X, F, metrics = np.vstack([X, Xr]), np.vstack([F, Fr]), concat([metrics, mr])
            breakdown["target_samples"] = n - m
        return InitialPopulation(X, F, metrics, ev.count, time.perf_counter() - t0, breakdown)

    n_t = n - m if n_target_samples is None else n_target_samples
    if not (isinstance(n_t, (int, np.integer)) and n_t >= 1):
        raise ValueError(
            f"trgo needs at least one target sample: n_target_samples = {n_t!r} (default n - m = {n} - {m})"
        )
    Xt = _sample(sample_fn, k_sample, n_t, D)
    res = tr_gigp(k_inner, ev, Xs, Fs, Xt, solver=solver, solver_options=solver_options,
                  dim=dim, mu=mu, gamma=gamma, scale=scale)
    X, F, metrics = res.X, res.F, res.metrics
    # fill with the best evaluated target samples that are not already in the population
    free = np.ones(n_t, bool)
    if res.sample_index is not None:
        # nearest repeats a sample when there are fewer non-outliers than source points: keep one
        first = np.sort(np.unique(res.sample_index, return_index=True)[1])
        X, F, metrics = X[first], F[first], take(metrics, first)
        free[res.sample_index] = False
    n_more = min(n - len(X), int(free.sum()))
    if n_more > 0:
        pick = best_by_nds(res.F_target, n_more, valid=free)
        X = np.vstack([X, res.X_target[pick]])
        F = np.vstack([F, res.F_target[pick]])
        metrics = concat([metrics, take(res.metrics_target, pick)])
    n_fill = n - len(X)
    if n_fill > 0:
        Xr = _sample(sample_fn, k_fill, n_fill, D)
        Fr, mr = ev(Xr)
        X, F, metrics = np.vstack([X, Xr]), np.vstack([F, Fr]), concat([metrics, mr])
    breakdown = {"target_samples": n_t, "inner": res.n_inner_evals, "fill": max(n_fill, 0)}
    return InitialPopulation(X, F, metrics, ev.count, time.perf_counter() - t0, breakdown, {"gigp": res})
