"""Inner solvers of Tr-GIGP (paper Algorithm 3, lines 10-13).

For each latent source point ``t_i = phi(F_S(p_i))`` find a gait ``x`` in the unit box with
``phi(F_T(x))`` nearest to ``t_i`` (squared Euclidean latent distance). The paper used MATLAB's
interior-point solver; here the solver is chosen by name:

- ``es``: one evosax strategy per source point (default Sep-CMA-ES), vmapped over all points and
  warm-started at the source gait ``p_i``; ``population_size * generations`` simulations per
  point (:mod:`trgo_jax.transfer.inner_es`).
- ``surrogate``: kernel-ridge regression of the target objectives (in TCA's scaled objective
  space) on the evaluated, non-outlier target samples, Gaussian kernel on ``x`` with half the
  median pairwise distance as length scale (default); the latent distance of the prediction is
  minimised with optax Adam from ``x0 = p_i``, projected onto the box after each step; then one
  true evaluation per point (``m`` simulations).
- ``nearest``: among the evaluated non-outlier target samples, the one whose embedding is nearest;
  when there are at least ``m`` of them each source point gets a distinct sample (minimum total
  latent distance, ``scipy.optimize.linear_sum_assignment``), otherwise plain arg-min (repeats).
  No simulations.
"""

from __future__ import annotations

import dataclasses
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
import optax
from scipy.optimize import linear_sum_assignment

from . import inner_es
from .evaluation import CountedEvaluator
from .inner_es import ESConfig
from .tca import LatentMap

SOLVERS = ("es", "surrogate", "nearest")


@dataclasses.dataclass(frozen=True)
class SurrogateConfig:
    """``surrogate`` inner solver: kernel ridge + projected Adam, then one simulation per point."""

    steps: int = 100
    learning_rate: float = 0.01
    ridge: float = 1e-2
    lengthscale: float | None = None  # None: half the median pairwise distance of the samples

    def __post_init__(self):
        if self.steps < 1 or not self.learning_rate > 0 or not self.ridge > 0:
            raise ValueError(f"surrogate needs steps >= 1, learning_rate > 0, ridge > 0; got {self}")
        if self.lengthscale is not None and not self.lengthscale > 0:
            raise ValueError(f"lengthscale must be > 0 or None, got {self.lengthscale}")


@dataclasses.dataclass(frozen=True)
class InnerResult:
    """X: (m, D) found gaits, F: (m, k) their target objectives, metrics: (m,) arrays,
    n_evals: simulations spent, error: (m,) latent distance ``||phi(F) - t||``,
    sample_index: (m,) indices into all n target samples, kept ones only (``nearest`` only)."""

    X: np.ndarray
    F: np.ndarray
    metrics: dict
    n_evals: int
    error: np.ndarray
    sample_index: np.ndarray | None = None


def make_config(solver: str, options: dict | None):
    if solver not in SOLVERS:
        raise ValueError(f"unknown inner solver {solver!r}; allowed: {SOLVERS}")
    options = dict(options or {})
    if solver == "es":
        return ESConfig(**options)
    if solver == "surrogate":
        return SurrogateConfig(**options)
    if options:
        raise ValueError(f"the 'nearest' solver takes no options, got {sorted(options)}")
    return None


def _latent_error(fit: LatentMap, F, targets) -> np.ndarray:
    return np.sqrt(np.sum((np.asarray(fit.transform(F)) - targets) ** 2, axis=1))


# ----------------------------------------------------------------------------------- nearest
def nearest(fit: LatentMap, targets, F_samples, kept) -> InnerResult:
    """sample_index: indices into all n samples, only kept ones chosen."""
    lat = np.asarray(fit.transform(F_samples))
    cost = np.sum((targets[:, None, :] - lat[None, :, :]) ** 2, axis=-1)  # (m, n)
    cost = np.where(kept[None, :], cost, np.inf)
    if kept.sum() >= cost.shape[0]:
        cols = np.flatnonzero(kept)
        rows, c = linear_sum_assignment(cost[:, cols])
        idx = cols[c[np.argsort(rows)]]
    else:
        idx = np.argmin(cost, axis=1)
    err = np.sqrt(cost[np.arange(cost.shape[0]), idx])
    return InnerResult(X=None, F=None, metrics=None, n_evals=0, error=err, sample_index=idx)


# ---------------------------------------------------------------------------------- surrogate
def _sqdist(A, B):
    return jnp.maximum(jnp.sum(A * A, 1)[:, None] + jnp.sum(B * B, 1)[None] - 2 * A @ B.T, 0.0)


@partial(jax.jit, static_argnames=("steps",))
def _surrogate_search(fit, X0, targets, Xs, Ss, valid, lengthscale, ridge, lr, steps):
    """Masked kernel ridge on the valid samples (one compile for any outlier count) + Adam."""
    v = valid.astype(Xs.dtype)
    mean = jnp.sum(Ss * v[:, None], 0) / jnp.sum(v)
    Kx = jnp.exp(-_sqdist(Xs, Xs) / (2 * lengthscale**2)) * v[:, None] * v[None, :]
    Kx = Kx + jnp.diag(ridge * v + (1.0 - v))  # identity rows for masked samples: alpha = 0 there
    cho = jax.scipy.linalg.cho_factor(Kx)
    alpha = jax.scipy.linalg.cho_solve(cho, (Ss - mean) * v[:, None])

    def loss(x, t):
        s = (jnp.exp(-_sqdist(x[None], Xs) / (2 * lengthscale**2)) * v) @ alpha + mean
        return jnp.sum((fit.embed_scaled(s)[0] - t) ** 2)

    opt = optax.adam(lr)

    def one(x0, t):
        def step(carry, _):
            x, s = carry
            g = jax.grad(loss)(x, t)
            u, s = opt.update(g, s, x)
            return (jnp.clip(optax.apply_updates(x, u), 0.0, 1.0), s), None

        (x, _), _ = jax.lax.scan(step, (x0, opt.init(x0)), None, length=steps)
        return x

    return jax.vmap(one)(X0, targets)


def surrogate(cfg: SurrogateConfig, fit: LatentMap, targets, X0, X_samples, F_samples, kept,
              evaluator: CountedEvaluator) -> InnerResult:
    X_samples = np.asarray(X_samples, np.float64)
    if cfg.lengthscale is None:
        Xk = X_samples[kept]
        d = np.sqrt(np.maximum(np.sum((Xk[:, None] - Xk[None]) ** 2, -1), 0))
        off = d[np.triu_indices(len(Xk), 1)]
        # half the median distance: the median itself (~1.3 for 10 uniform variables) lets the
        # model extrapolate linearly to the box corners, where the analytic tests' outliers sit
        ls = 0.5 * float(np.median(off)) if off.size and np.median(off) > 0 else 1.0
    else:
        ls = cfg.lengthscale
    with jax.enable_x64(True):
        S = fit.scale_objectives(jnp.asarray(F_samples, jnp.float64))
        X = _surrogate_search(
            fit, jnp.asarray(X0, jnp.float64), jnp.asarray(targets, jnp.float64), jnp.asarray(X_samples), S,
            jnp.asarray(kept), ls, cfg.ridge, cfg.learning_rate, steps=cfg.steps,
        )
        X = np.clip(np.asarray(X), 0.0, 1.0)
    n0 = evaluator.count
    F, metrics = evaluator(X)
    return InnerResult(X=X, F=F, metrics=metrics, n_evals=evaluator.count - n0, error=_latent_error(fit, F, targets))


# ----------------------------------------------------------------------------------------- es
def es(cfg: ESConfig, key, fit: LatentMap, targets, X0, evaluator: CountedEvaluator) -> InnerResult:
    """The ``es`` solver (:func:`trgo_jax.transfer.inner_es.search`)."""
    n0 = evaluator.count
    X, F, metrics = inner_es.search(cfg, key, fit, targets, X0, evaluator)
    return InnerResult(X=X, F=F, metrics=metrics, n_evals=evaluator.count - n0, error=_latent_error(fit, F, targets))
