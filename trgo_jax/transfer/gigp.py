"""Tr-GIGP: generate the initial gait population by transfer learning (paper Algorithm 3)."""

from __future__ import annotations

import dataclasses

import jax
import numpy as np

from . import inner
from .evaluation import CountedEvaluator, outliers, take
from .identity import identity_map
from .tca import SCALES, LatentMap, tca

MAPS = ("tca", "identity")


@dataclasses.dataclass(frozen=True)
class GIGPConfig:
    """Tr-GIGP settings: the inner ``solver`` (``inner.SOLVERS``) and its ``solver_options``
    (``inner_es.ESConfig`` / ``inner.SurrogateConfig`` fields; none for ``nearest``), the latent
    ``map`` (``"tca"``, or ``"identity"``: plain matching of the scaled objectives, the ablation
    without TCA; see ``identity.py``), and TCA's ``dim``, ``mu``, ``gamma`` (unused by the identity
    map) and objective ``scale`` (both maps). ``gamma`` defaults to 0.3 (kernel width 1.3 pooled
    standard deviations with ``scale="standardize"``), wider than ``tca``'s 1.0, so that the latent
    distance still guides the search from source gaits outside the target samples' cloud
    (docs/transfer.md has the measurement)."""

    solver: str = "es"
    solver_options: dict | None = None
    dim: int = 20
    mu: float = 0.5
    gamma: float = 0.3
    scale: str = "standardize"
    map: str = "tca"

    def __post_init__(self):
        inner.make_config(self.solver, self.solver_options)  # names a bad solver or option
        if self.map not in MAPS:
            raise ValueError(f"unknown latent map {self.map!r}; allowed: {MAPS}")
        if self.scale not in SCALES:
            raise ValueError(f"scale must be one of {SCALES}, got {self.scale!r}")
        # the upper bound of dim (m + kept target samples) is only known with the data: tca checks it
        if isinstance(self.dim, bool) or not isinstance(self.dim, int) or self.dim < 1:
            raise ValueError(f"dim must be an integer >= 1, got {self.dim!r}")
        if not (self.mu > 0 and self.gamma > 0):
            raise ValueError(f"mu and gamma must be > 0, got mu={self.mu!r}, gamma={self.gamma!r}")

    @property
    def solver_config(self):
        """The inner solver's config (``inner_es.ESConfig``, ``inner.SurrogateConfig`` or None)."""
        return inner.make_config(self.solver, self.solver_options)

    def fit(self, F_source, F_target, kept) -> LatentMap:
        """The latent map fitted on ``F_source: (m, k)`` and the ``kept`` rows of ``F_target``."""
        if self.map == "identity":
            return identity_map(F_source, F_target, scale=self.scale, target_mask=kept)
        return tca(F_source, F_target, dim=self.dim, mu=self.mu, gamma=self.gamma, scale=self.scale,
                   target_mask=kept)


@dataclasses.dataclass(frozen=True)
class GIGPResult:
    """Output of ``tr_gigp``.

    X: (m, D) transferred gaits (one per source point, same order), F: (m, k) their target
    objectives, metrics: dict of (m,) arrays. n_evals: simulations spent inside ``tr_gigp``
    (target sampling when it evaluated ``X_target`` itself, plus the inner solver). n_inner_evals:
    the inner solver's part. error: (m,) latent distance ``||phi(F_T(x)) - phi(F_S(p))||``.
    fit: the latent map (``TCA``, or ``IdentityMap`` with ``map="identity"``). X_target, F_target,
    metrics_target: all evaluated target samples (n rows), kept: (n,) bool, the non-outliers the
    map was fitted on. sample_index: for ``nearest``, the index into the n target samples of each
    chosen gait, else None.
    """

    X: np.ndarray
    F: np.ndarray
    metrics: dict
    n_evals: int
    n_inner_evals: int
    error: np.ndarray
    fit: LatentMap
    X_target: np.ndarray
    F_target: np.ndarray
    metrics_target: dict
    kept: np.ndarray
    sample_index: np.ndarray | None


def tr_gigp(
    key: jax.Array,
    evaluate,
    X_source,
    F_source,
    X_target,
    *,
    F_target=None,
    metrics_target=None,
    **settings,
) -> GIGPResult:
    """Paper Algorithm 3 for source gaits ``X_source: (m, D)`` with source objectives
    ``F_source: (m, k)`` and random target samples ``X_target: (n, D)``.

    1. Evaluate ``X_target`` on the target (skipped when ``F_target`` and ``metrics_target`` are
       given; then those samples cost nothing here) and drop outliers (``fell`` or ``reversed``).
    2. Fit the latent map ``map`` on ``F_source`` and ``F_target[kept]``: TCA
       (``tca(..., dim, mu, gamma, scale)``) or the identity on the scaled objectives.
    3. Map every source point, ``t_i = phi(F_source[i])``.
    4. For each, find ``x`` with ``phi(F_T(x))`` nearest to ``t_i`` with the inner solver
       ``solver`` in ``inner.SOLVERS``, warm-started at ``X_source[i]``.

    ``settings``: ``GIGPConfig`` fields (``solver``, ``solver_options``, ``dim``, ``mu``, ``gamma``,
    ``scale``, ``map``; defaults: ``es``, TCA). ``evaluate`` is any ``X -> (F, metrics)`` callable
    (see ``trgo_jax.sim``); with ``.jittable`` and ``.fn`` the ``es`` search runs as one compiled
    loop.
    """
    config = GIGPConfig(**settings)
    solver, cfg = config.solver, config.solver_config
    X_source = np.asarray(X_source, np.float64)
    F_source = np.asarray(F_source, np.float64)
    X_target = np.asarray(X_target, np.float64)
    if X_source.ndim != 2 or X_source.shape[0] == 0:
        raise ValueError(f"X_source must be a non-empty (m, D) array, got shape {X_source.shape}")
    if F_source.ndim != 2 or F_source.shape[0] != X_source.shape[0]:
        raise ValueError(f"F_source must be (m, k) with m = {X_source.shape[0]}, got shape {F_source.shape}")
    if X_target.ndim != 2 or X_target.shape[0] == 0:
        raise ValueError(
            f"no target samples: X_target must be a non-empty (n, D) array, got shape {X_target.shape}"
        )
    if X_target.shape[1] != X_source.shape[1]:
        raise ValueError(
            f"decision dimension mismatch: source gaits have {X_source.shape[1]} variables, "
            f"target samples {X_target.shape[1]}"
        )
    for name, X in (("X_source", X_source), ("X_target", X_target)):
        if not np.all(np.isfinite(X)) or X.min() < 0 or X.max() > 1:
            raise ValueError(f"{name} must be finite and inside the unit box [0, 1]")
    if isinstance(evaluate, CountedEvaluator):  # share the caller's counter
        ev = evaluate
        if ev.n_obj is not None and ev.n_obj != F_source.shape[1]:
            raise ValueError(f"objective dimension mismatch: evaluator checks {ev.n_obj}, F_source has {F_source.shape[1]}")
    else:
        ev = CountedEvaluator(evaluate, n_obj=F_source.shape[1])
    n0 = ev.count
    if F_target is None:
        F_target, metrics_target = ev(X_target)
    else:
        if metrics_target is None:
            raise ValueError("F_target given without metrics_target (needed for the outlier flags)")
        F_target, metrics_target = ev.check(F_target, metrics_target, X_target.shape[0])
    n_sampling = ev.count - n0
    kept = ~outliers(metrics_target)
    if not kept.any():
        raise ValueError(
            f"all {len(kept)} target samples are outliers (fallen or reversed): nothing to fit TCA on; "
            "sample more or closer to a working gait"
        )
    # the mask keeps one compiled TCA for any number of outliers
    fit = config.fit(F_source, F_target, kept)
    targets = np.asarray(fit.transform(F_source))
    if solver == "nearest":
        res = inner.nearest(fit, targets, F_target, kept)
        idx = res.sample_index
        res = dataclasses.replace(res, X=X_target[idx], F=F_target[idx], metrics=take(metrics_target, idx))
        sample_index = idx
    elif solver == "surrogate":
        res = inner.surrogate(cfg, fit, targets, X_source, X_target, F_target, kept, ev)
        sample_index = None
    else:
        res = inner.es(cfg, key, fit, targets, X_source, ev)
        sample_index = None
    return GIGPResult(
        X=res.X, F=res.F, metrics=res.metrics, n_evals=ev.count - n0, n_inner_evals=ev.count - n0 - n_sampling,
        error=res.error, fit=fit, X_target=X_target, F_target=F_target, metrics_target=metrics_target,
        kept=kept, sample_index=sample_index,
    )
