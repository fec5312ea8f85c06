"""An analytic transfer problem with a known answer, following the evaluator contract.

``ShiftedZDT1(shift)``: ZDT1 whose Pareto-optimal set moves with the domain,
``g(x) = 1 + 9 mean_i |x_i - shift|`` over ``i >= 2``, ``f1 = x_1``, ``f2 = g (1 - sqrt(f1 / g))``.
Every domain has the same front ``f2 = 1 - sqrt(f1)``, reached at ``x_i = shift``, so the source
front (``shift_s``) is attainable in the target (``shift_t``) but not at the source's gaits.
Fake robot flags exercise the outlier handling: ``fell`` where ``x_2 > 1 - flag_width``,
``reversed`` where ``x_3 < flag_width``; both objectives are then the penalty (100), as for the
hexapod. Counts its evaluated rows in ``n_evals``, also inside compiled code (``fn`` reports each
batch through an ordered ``jax.debug.callback``), so tests can check the counts strategies report.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np


def shifted_zdt1(X, shift: float, flag_width: float = 0.03, penalty: float = 100.0, xp=np):
    """X: (N, D) in [0, 1], D >= 3 -> (F (N, 2), {"fell", "reversed"} (N,) bool)."""
    f1 = X[:, 0]
    g = 1.0 + 9.0 * xp.mean(xp.abs(X[:, 1:] - shift), axis=1)
    f2 = g * (1.0 - xp.sqrt(f1 / g))
    fell = X[:, 1] > 1.0 - flag_width
    rev = X[:, 2] < flag_width
    F = xp.where((fell | rev)[:, None], penalty, xp.stack([f1, f2], axis=1))
    return F, {"fell": fell, "reversed": rev}


class ShiftedZDT1:
    """Evaluator ``X -> (F, metrics)``; ``jittable=True`` also exposes the pure ``fn``."""

    def __init__(self, shift: float, n_var: int = 10, flag_width: float = 0.03, jittable: bool = False):
        if n_var < 3:
            raise ValueError(f"ShiftedZDT1 needs n_var >= 3, got {n_var}")
        self.shift, self.n_var, self.flag_width = shift, n_var, flag_width
        self.jittable = jittable
        self.n_evals = 0

    def fn(self, X):
        jax.debug.callback(self._count, X[:, 0], ordered=True)
        return shifted_zdt1(X, self.shift, self.flag_width, xp=jnp)

    def _count(self, column):
        self.n_evals += int(np.shape(column)[0])

    def __call__(self, X):
        X = np.asarray(X, np.float64)
        if X.ndim != 2 or X.shape[1] != self.n_var:
            raise ValueError(f"expected (N, {self.n_var}) decision vectors, got {X.shape}")
        self.n_evals += X.shape[0]
        return shifted_zdt1(X, self.shift, self.flag_width)

    def optimal_set(self, f1) -> np.ndarray:
        """(len(f1), n_var) Pareto-optimal decision vectors with the given f1 values."""
        X = np.full((len(f1), self.n_var), self.shift, np.float64)
        X[:, 0] = f1
        return X
