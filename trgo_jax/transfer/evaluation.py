"""Counting, validating wrapper around an evaluator ``X: (N, D) -> (F: (N, k), metrics)``.

Every simulation a transfer strategy spends goes through one ``CountedEvaluator``, so the
evaluation counts it reports are the number of rows actually passed to the evaluator (or, for the
jitted ``es`` path, the static number of rows its compiled loop evaluates; see ``add``).
"""

from __future__ import annotations

import numpy as np

OUTLIER_KEYS = ("fell", "reversed")


class CountedEvaluator:
    """Wraps ``evaluate`` (host callable; optional ``.jittable`` / ``.fn``) and counts rows.

    ``n_obj``: expected number of objectives (checked on every call when given).
    """

    def __init__(self, evaluate, n_obj: int | None = None):
        if not callable(evaluate):
            raise TypeError(f"evaluate must be callable X -> (F, metrics), got {type(evaluate).__name__}")
        self.evaluate = evaluate
        self.n_obj = n_obj
        self.count = 0

    @property
    def jittable(self) -> bool:
        return bool(getattr(self.evaluate, "jittable", False)) and callable(getattr(self.evaluate, "fn", None))

    @property
    def fn(self):
        """The evaluator's pure JAX function ``X -> (F (N, k), metrics dict)`` (a pair, or an
        :class:`trgo_jax.objectives.Evaluation`, which unpacks as one)."""
        return self.evaluate.fn

    def add(self, n: int) -> None:
        """Charge ``n`` evaluations done through ``fn`` inside compiled code."""
        self.count += int(n)

    def __call__(self, X) -> tuple[np.ndarray, dict]:
        X = np.asarray(X)
        if X.ndim != 2:
            raise ValueError(f"decision vectors must be (N, D), got shape {X.shape}")
        if X.shape[0] == 0:
            raise ValueError("evaluate called with no decision vectors")
        if not np.all(np.isfinite(X)):
            raise ValueError("non-finite decision vectors reached the evaluator (an inner solver diverged)")
        F, metrics = self.evaluate(X)
        self.count += X.shape[0]
        return self.check(F, metrics, X.shape[0])

    def check(self, F, metrics, n: int) -> tuple[np.ndarray, dict]:
        """Validate one evaluator answer for ``n`` rows; returns numpy ``F`` and metrics."""
        F = np.asarray(F, dtype=np.float64)
        if F.ndim != 2 or F.shape[0] != n:
            raise ValueError(f"evaluator returned objectives of shape {F.shape} for {n} decision vectors")
        if self.n_obj is not None and F.shape[1] != self.n_obj:
            raise ValueError(
                f"objective dimension mismatch: the evaluator returns {F.shape[1]} objectives, "
                f"the source population has {self.n_obj}"
            )
        if not np.all(np.isfinite(F)):
            bad = int(np.sum(~np.all(np.isfinite(F), axis=1)))
            raise ValueError(f"evaluator returned non-finite objectives for {bad} of {n} rows")
        if not isinstance(metrics, dict):
            raise TypeError(f"evaluator metrics must be a dict of (N,) arrays, got {type(metrics).__name__}")
        metrics = {k: np.asarray(v) for k, v in metrics.items()}
        for k in OUTLIER_KEYS:
            if k not in metrics:
                raise KeyError(f"evaluator metrics lack {k!r}, needed to drop outliers (fallen or reversed gaits)")
        for k, v in metrics.items():
            if v.shape[:1] != (n,):
                raise ValueError(f"metric {k!r} has shape {v.shape}, expected ({n},)")
        return F, metrics


def outliers(metrics: dict) -> np.ndarray:
    """(N,) bool: fallen or reversed gaits (paper Algorithm 3, line 1)."""
    return np.asarray(metrics["fell"], bool) | np.asarray(metrics["reversed"], bool)


def take(metrics: dict, idx) -> dict:
    return {k: np.asarray(v)[idx] for k, v in metrics.items()}


def concat(parts: list[dict]) -> dict:
    keys = [k for k in parts[0] if all(k in p for p in parts)]
    return {k: np.concatenate([np.asarray(p[k]) for p in parts]) for k in keys}
