"""Analytic multi-objective test problems with known Pareto fronts (all minimised, X in [0, 1]^n).

ZDT1, ZDT2, ZDT3, ZDT6 (Zitzler, Deb and Thiele 2000) and DTLZ2 (Deb, Thiele, Laumanns and
Zitzler 2002). Each problem is a frozen record whose `__call__` maps a batch X: (N, n_var) to
F: (N, n_obj) in pure jax.numpy (jittable, vmappable), and whose `pareto_front(n)` samples the
true front the same way pymoo 0.6.2 does, so that IGD values compare with pymoo's.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from itertools import combinations

import jax
import jax.numpy as jnp
import numpy as np

__all__ = ["Problem", "zdt1", "zdt2", "zdt3", "zdt6", "dtlz2", "get", "PROBLEMS"]

# Disconnected pieces of the ZDT3 front in f1 (pymoo's values).
_ZDT3_REGIONS = ((0.0, 0.0830015349), (0.182228780, 0.2577623634), (0.4093136748, 0.4538821041),
                 (0.6183967944, 0.6525117038), (0.8233317983, 0.8518328654))
_ZDT6_F1_MIN = 0.2807753191


@dataclasses.dataclass(frozen=True)
class Problem:
    """A batched test problem. `fn(X: (N, n_var)) -> F: (N, n_obj)`; `front_fn(n) -> (R, n_obj)`."""

    name: str
    n_var: int
    n_obj: int
    fn: Callable[[jax.Array], jax.Array] = dataclasses.field(repr=False)
    front_fn: Callable[[int], np.ndarray] = dataclasses.field(repr=False)
    hv_ref: tuple[float, ...]  # the customary reference point for hypervolume
    hv_front: float  # hypervolume of the true front w.r.t. hv_ref
    front_points: int = 100  # pymoo's default sample size of the front

    def __call__(self, X: jax.Array) -> jax.Array:
        X = jnp.asarray(X)
        if X.ndim != 2 or X.shape[1] != self.n_var:
            raise ValueError(f"{self.name} takes X of shape (N, {self.n_var}), got {X.shape}")
        return self.fn(X)

    def pareto_front(self, n_points: int | None = None) -> jax.Array:
        """Samples of the true Pareto front, (R, n_obj): R = n_points for ZDT (ZDT3 rounds down to
        a multiple of 5), the largest Das-Dennis lattice with at most n_points for DTLZ2. The
        default is pymoo's (100 for ZDT, 136 for 3-objective DTLZ2)."""
        return jnp.asarray(self.front_fn(n_points or self.front_points), jnp.float32)


def _g_zdt(X):
    return 1.0 + 9.0 * jnp.mean(X[:, 1:], axis=1)


def _zdt1(X):
    f1, g = X[:, 0], _g_zdt(X)
    return jnp.stack([f1, g * (1.0 - jnp.sqrt(f1 / g))], axis=1)


def _zdt2(X):
    f1, g = X[:, 0], _g_zdt(X)
    return jnp.stack([f1, g * (1.0 - (f1 / g) ** 2)], axis=1)


def _zdt3(X):
    f1, g = X[:, 0], _g_zdt(X)
    h = 1.0 - jnp.sqrt(f1 / g) - (f1 / g) * jnp.sin(10.0 * jnp.pi * f1)
    return jnp.stack([f1, g * h], axis=1)


def _zdt6(X):
    x1 = X[:, 0]
    f1 = 1.0 - jnp.exp(-4.0 * x1) * jnp.sin(6.0 * jnp.pi * x1) ** 6
    g = 1.0 + 9.0 * jnp.mean(X[:, 1:], axis=1) ** 0.25
    return jnp.stack([f1, g * (1.0 - (f1 / g) ** 2)], axis=1)


def _dtlz2(n_obj):
    def fn(X):
        g = jnp.sum((X[:, n_obj - 1:] - 0.5) ** 2, axis=1)
        ang = X[:, : n_obj - 1] * (jnp.pi / 2)
        cos, sin = jnp.cos(ang), jnp.sin(ang)
        cols = []
        for m in range(n_obj):  # f_m = (1+g) cos(x_1)...cos(x_{M-1-m}) sin(x_{M-m})
            f = jnp.prod(cos[:, : n_obj - 1 - m], axis=1)
            if m > 0:
                f = f * sin[:, n_obj - 1 - m]
            cols.append((1.0 + g) * f)
        return jnp.stack(cols, axis=1)
    return fn


def _das_dennis(n_obj: int, n_points: int) -> np.ndarray:
    """Uniform simplex lattice with the most partitions giving at most n_points points."""
    from math import comb
    p = 1
    while comb(p + 1 + n_obj - 1, n_obj - 1) <= n_points:
        p += 1
    rows = []
    for bars in combinations(range(p + n_obj - 1), n_obj - 1):
        edges = (-1,) + bars + (p + n_obj - 1,)
        rows.append([edges[i + 1] - edges[i] - 1 for i in range(n_obj)])
    return np.asarray(rows, float) / p


def _front_zdt1(n):
    x = np.linspace(0, 1, n)
    return np.stack([x, 1 - np.sqrt(x)], 1)


def _front_zdt2(n):
    x = np.linspace(0, 1, n)
    return np.stack([x, 1 - x**2], 1)


def _front_zdt3(n):
    per = n // len(_ZDT3_REGIONS)
    x = np.concatenate([np.linspace(a, b, per) for a, b in _ZDT3_REGIONS])
    return np.stack([x, 1 - np.sqrt(x) - x * np.sin(10 * np.pi * x)], 1)


def _front_zdt6(n):
    x = np.linspace(_ZDT6_F1_MIN, 1, n)
    return np.stack([x, 1 - x**2], 1)


def _front_dtlz2(n_obj):
    def front(n):
        w = _das_dennis(n_obj, n)
        return w / np.linalg.norm(w, axis=1, keepdims=True)
    return front


def _check_n_var(name, n_var, minimum):
    if not isinstance(n_var, int) or n_var < minimum:
        raise ValueError(f"{name}: n_var must be an int >= {minimum}, got {n_var!r}")


def zdt1(n_var: int = 30) -> Problem:
    _check_n_var("zdt1", n_var, 2)
    return Problem("zdt1", n_var, 2, _zdt1, _front_zdt1, (1.1, 1.1), 1.1 - 1.0 / 3.0 + 0.11)


def zdt2(n_var: int = 30) -> Problem:
    _check_n_var("zdt2", n_var, 2)
    return Problem("zdt2", n_var, 2, _zdt2, _front_zdt2, (1.1, 1.1), 1.1 - 2.0 / 3.0 + 0.11)


def zdt3(n_var: int = 30) -> Problem:
    _check_n_var("zdt3", n_var, 2)
    return Problem("zdt3", n_var, 2, _zdt3, _front_zdt3, (1.1, 1.1), 1.33176170)  # numeric, 2e5 front points


def zdt6(n_var: int = 10) -> Problem:
    _check_n_var("zdt6", n_var, 2)
    return Problem("zdt6", n_var, 2, _zdt6, _front_zdt6, (1.1, 1.1), 0.50787586)  # numeric, 2e5 front points


def dtlz2(n_var: int = 12, n_obj: int = 3) -> Problem:
    if not isinstance(n_obj, int) or n_obj < 2:
        raise ValueError(f"dtlz2: n_obj must be an int >= 2, got {n_obj!r}")
    _check_n_var("dtlz2", n_var, n_obj)
    from math import gamma, pi
    # dominated volume of the unit-sphere orthant w.r.t. (1.1, ..., 1.1)
    ball = pi ** (n_obj / 2) / gamma(n_obj / 2 + 1) / 2**n_obj
    front_points = {2: 100, 3: 136}.get(n_obj, 100 * n_obj)
    return Problem("dtlz2", n_var, n_obj, _dtlz2(n_obj), _front_dtlz2(n_obj),
                   (1.1,) * n_obj, 1.1**n_obj - ball, front_points)


PROBLEMS = {"zdt1": zdt1, "zdt2": zdt2, "zdt3": zdt3, "zdt6": zdt6, "dtlz2": dtlz2}


def get(name: str, **kwargs) -> Problem:
    """A problem by name: one of PROBLEMS, with keyword arguments such as n_var."""
    try:
        return PROBLEMS[name.lower()](**kwargs)
    except KeyError:
        raise ValueError(f"unknown problem {name!r}; choose one of {sorted(PROBLEMS)}") from None
