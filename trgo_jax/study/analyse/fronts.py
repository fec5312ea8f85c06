"""Final fronts in a normalised objective space (docs/experiments.md): the walking rows of a set of
populations, their pooled non-dominated front, its ideal and nadir, and the hypervolume after
normalising by them. Host code over numpy arrays (`trgo_jax.pareto`); F: (N, M) objectives,
minimised, M = 2 here (f1 = 1/Wv, f2 = St). IGD+ against the pooled front is
`trgo_jax.pareto.igd_plus`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from trgo_jax.pareto import first_front, hypervolume

__all__ = ["walking_mask", "pooled_front", "pooled_reference", "normalise", "normalised_hypervolume"]


def walking_mask(F, penalty: float) -> np.ndarray:
    """F: (N, M) -> (N,) bool: finite and no objective at the penalty (fallen or reversed gaits
    carry the penalty, `trgo_jax.objectives`)."""
    F = np.asarray(F, np.float64)
    if F.ndim != 2:
        raise ValueError(f"F must have shape (N, M), got {F.shape}")
    return np.all(np.isfinite(F), axis=1) & ~np.any(F == penalty, axis=1)


def _walking_rows(fronts: Sequence, penalty: float) -> np.ndarray:
    rows = [np.asarray(f, np.float64) for f in fronts]
    if not rows:
        raise ValueError("at least one front is needed")
    P = np.concatenate([f[walking_mask(f, penalty)] for f in rows])
    if P.shape[0] == 0:
        raise ValueError("no walking row in any front: nothing to pool")
    return P


def pooled_front(fronts: Sequence, penalty: float) -> np.ndarray:
    """The non-dominated set of the walking rows of all fronts, duplicates removed: (R, M).

    fronts: (N_i, M) arrays, e.g. every strategy and seed of one terrain and algorithm. It is
    the reference front for IGD+ and the source of `pooled_reference`.
    """
    P = np.unique(_walking_rows(fronts, penalty), axis=0)
    return P[first_front(P.astype(np.float32))]  # dominance in float32, the hypervolume's precision


def pooled_reference(fronts: Sequence, penalty: float) -> tuple[np.ndarray, np.ndarray]:
    """(ideal, nadir), each (M,): the componentwise min and max of `pooled_front`.

    The nadir point is defined on the Pareto set, so it is taken on the pooled non-dominated
    walking set. Normalised by these, the pooled front spans [0, 1]^M and the reference point
    is 1.1 in every objective (Ishibuchi et al. 2018, "How to specify a reference point in
    hypervolume calculation"). Where the front has no extent in an objective (one point
    dominates all), the nadir there is the worst walking value, and ideal + 1 if all are equal.
    """
    W = _walking_rows(fronts, penalty)
    P = pooled_front(fronts, penalty)
    ideal, nadir, worst = P.min(axis=0), P.max(axis=0), W.max(axis=0)
    nadir = np.where(nadir > ideal, nadir, np.where(worst > ideal, worst, ideal + 1.0))
    return ideal, nadir


def normalise(F, ideal, nadir) -> np.ndarray:
    """(F - ideal) / (nadir - ideal), F: (..., M), ideal and nadir: (M,), nadir > ideal."""
    F = np.asarray(F, np.float64)
    ideal, nadir = np.asarray(ideal, np.float64), np.asarray(nadir, np.float64)
    if ideal.shape != (F.shape[-1],) or nadir.shape != ideal.shape:
        raise ValueError(f"ideal and nadir must have shape ({F.shape[-1]},), got {ideal.shape} "
                         f"and {nadir.shape}")
    if not np.all(nadir > ideal):
        raise ValueError(f"nadir must exceed ideal in every objective, got {ideal} and {nadir}")
    return (F - ideal) / (nadir - ideal)


def normalised_hypervolume(F, ideal, nadir, *, ref: float = 1.1) -> float:
    """Hypervolume of F (N, M) after `normalise`, reference point (ref, ..., ref).

    In [0, ref^M] (1.21 for two objectives and 1.1): penalised and non-finite rows and points
    beyond the reference add nothing. Exact (`trgo_jax.pareto.hypervolume`, float32).
    """
    Z = normalise(F, ideal, nadir)
    return hypervolume(Z, np.full(Z.shape[-1], ref))
