"""What the initial-population strategies share: the result record, selection by non-dominated
sorting, target sampling, the source population's ``POP_S``, and the ``Assembly`` that gathers a
population's rows while charging every simulation to the stage that spent it."""

from __future__ import annotations

import dataclasses
import time

import jax
import jax.numpy as jnp
import numpy as np

from .evaluation import CountedEvaluator, concat


@dataclasses.dataclass(frozen=True)
class InitialPopulation:
    """X: (n, D) in [0, 1], F: (n, k) target objectives, metrics: dict of (n,) arrays,
    n_evals: target simulations spent by the strategy, wall_s: its wall time in seconds,
    breakdown: simulations per stage (``target_samples``, ``source_reeval``, ``mutants``,
    ``inner``, ``fill``; ``sum(breakdown.values()) == n_evals``), info: strategy extras
    (``trgo`` and its variants: the ``GIGPResult`` under ``"gigp"``)."""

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
    unchanged; so do the +inf rows that pad ``F`` to a power of two (at least 32), which keeps one
    compiled sort per size class of ``F`` whatever ``k`` and ``valid`` are.
    """
    F = np.asarray(F, np.float64)
    if valid is not None:
        valid = np.asarray(valid, bool)
        F = np.where(valid[:, None], F, np.inf)
    k = min(int(k), len(F) if valid is None else int(valid.sum()))
    if k <= 0:
        return np.zeros(0, int)
    size = max(32, 1 << (len(F) - 1).bit_length())
    padded = np.vstack([F, np.full((size - len(F), F.shape[1]), np.inf)])
    return np.asarray(_order(padded))[:k]


@jax.jit
def _order(F):
    from trgo_jax.moea.operators import survival_rank_crowding

    # survival returns the survivors as a set (earlier fronts in no particular order): order all
    # of them by (rank, -crowding, row index) here
    idx, rank, crowd = survival_rank_crowding(F, F.shape[0])
    return idx[jnp.lexsort((idx, -crowd, rank))]


def default_sample_fn(evaluate):
    """The random gaits of the evaluator's robot (``trgo_jax.sim`` evaluators carry one), else
    the default robot's."""
    from trgo_jax.robots import get_robot

    robot = getattr(evaluate, "robot", None)
    return get_robot().sample if robot is None else robot.sample


def sample(sample_fn, key, n: int, n_dim: int | None) -> np.ndarray:
    """``sample_fn(key, n)`` checked: (n, n_dim) finite points in the unit box."""
    X = np.asarray(sample_fn(key, n), np.float64)
    if X.ndim != 2 or X.shape[0] != n:
        raise ValueError(f"sample_fn(key, {n}) returned shape {X.shape}, expected ({n}, D)")
    if n_dim is not None and X.shape[1] != n_dim:
        raise ValueError(f"sample_fn returns {X.shape[1]} variables, the source gaits have {n_dim}")
    if not np.all(np.isfinite(X)) or X.min() < 0 or X.max() > 1:
        raise ValueError("sample_fn must return finite points inside the unit box [0, 1]")
    return X


def pop_s(strategy: str, X_source, F_source, n_source: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``POP_S``: the best ``min(n_source, n)`` rows of the source population ``X_source: (M, D)``,
    ``F_source: (M, k)`` (source objectives) by non-dominated sorting, as float64 arrays."""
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
    idx = best_by_nds(F_source, min(n_source, n))
    return X_source[idx], F_source[idx]


class Assembly:
    """The rows of an initial population as a strategy gathers them, and the target simulations
    each stage spent: ``simulate`` evaluates through the one ``CountedEvaluator`` and charges the
    rows to a stage, ``charge`` books simulations spent elsewhere (inside ``tr_gigp``), ``add``
    keeps evaluated rows. ``stages`` are reported even when they spent nothing; ``t0``: the
    ``time.perf_counter()`` the strategy started at (its wall time runs from there)."""

    def __init__(self, evaluate, n_obj: int | None, stages: tuple[str, ...], t0: float):
        self.ev = CountedEvaluator(evaluate, n_obj=n_obj)
        self.breakdown = dict.fromkeys(stages, 0)
        self.parts: list[tuple[np.ndarray, np.ndarray, dict]] = []
        self.t0 = t0

    @property
    def n_rows(self) -> int:
        return sum(len(p[0]) for p in self.parts)

    def charge(self, stage: str, n: int) -> None:
        self.breakdown[stage] = self.breakdown.get(stage, 0) + int(n)

    def simulate(self, stage: str, X, keep: bool = True) -> tuple[np.ndarray, dict]:
        """Evaluate ``X: (N, D)`` on the target, charged to ``stage``; ``keep``: add the rows."""
        n0 = self.ev.count
        F, metrics = self.ev(X)
        self.charge(stage, self.ev.count - n0)
        if keep:
            self.add(X, F, metrics)
        return F, metrics

    def add(self, X, F, metrics: dict) -> None:
        if len(X):
            self.parts.append((np.asarray(X, np.float64), np.asarray(F, np.float64), metrics))

    def result(self, info: dict | None = None) -> InitialPopulation:
        X = np.vstack([p[0] for p in self.parts])
        F = np.vstack([p[1] for p in self.parts])
        metrics = concat([p[2] for p in self.parts])
        return InitialPopulation(X, F, metrics, self.ev.count, time.perf_counter() - self.t0,
                                 self.breakdown, info or {})
