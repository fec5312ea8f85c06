"""Quality indicators in JAX: exact hypervolume (2 and 3 objectives), IGD and IGD+.

Objectives are minimised. Both accept an optional (N,) validity mask so that fixed-capacity
archives (MOPSO's repository) can be measured without compaction.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from trgo_jax.moea.operators import sanitize_objectives

__all__ = ["hypervolume", "igd", "igd_plus"]


def _hv2(F: jax.Array, ref: jax.Array) -> jax.Array:
    """Exact 2-D hypervolume of points already clipped to the reference box.

    Sorted by f1, the dominated region between consecutive f1 values is a rectangle of height
    ref2 - min(f2 so far): one sort and one running minimum, O(N log N), no filtering needed
    (dominated points add nothing, points at the reference add zero width or height).
    """
    order = jnp.lexsort((F[:, 1], F[:, 0]))
    x, y = F[order, 0], F[order, 1]
    width = jnp.concatenate([x[1:], ref[:1]]) - x
    height = ref[1] - jax.lax.cummin(y)
    return jnp.sum(width * height)


def _hv3(F: jax.Array, ref: jax.Array) -> jax.Array:
    """Exact 3-D hypervolume by slicing along f3: sum over slices of a 2-D volume, O(N^2 log N)."""
    n = F.shape[0]
    order = jnp.argsort(F[:, 2])
    P = F[order]
    z = P[:, 2]
    thick = jnp.concatenate([z[1:], ref[2:]]) - z
    idx = jnp.arange(n)

    def slice_area(k):
        active = idx <= k  # the points whose f3 lies below this slice
        Q = jnp.where(active[:, None], P[:, :2], ref[:2])
        return _hv2(Q, ref[:2])

    return jnp.sum(jax.vmap(slice_area)(idx) * thick)


@jax.jit
def hypervolume(F: jax.Array, ref, mask: jax.Array | None = None) -> jax.Array:
    """Exact hypervolume dominated by F and bounded by the reference point (Zitzler & Thiele 1998).

    F: (N, M) with M in {2, 3}; ref: (M,). Points not strictly better than ref in every
    objective contribute nothing (no filtering needed); invalid (mask False) and non-finite
    points are ignored. Returns a scalar.
    """
    F = jnp.asarray(F)
    if F.ndim != 2 or F.shape[1] not in (2, 3):
        raise ValueError(f"hypervolume needs F of shape (N, 2) or (N, 3), got {F.shape}")
    ref = jnp.asarray(ref, F.dtype if jnp.issubdtype(F.dtype, jnp.floating) else jnp.float32)
    if ref.shape != (F.shape[1],):
        raise ValueError(f"ref must have shape ({F.shape[1]},), got {ref.shape}")
    ok = jnp.all(jnp.isfinite(F), axis=1)
    if mask is not None:
        ok = ok & jnp.asarray(mask, bool)
    F = jnp.where(ok[:, None], jnp.minimum(sanitize_objectives(F), ref), ref)
    return _hv2(F, ref) if F.shape[1] == 2 else _hv3(F, ref)


@jax.jit
def igd(F: jax.Array, front: jax.Array, mask: jax.Array | None = None) -> jax.Array:
    """Inverted generational distance: mean over the reference front of the Euclidean distance to
    the nearest point of F (Coello & Reyes Sierra 2004; pymoo's IGD).

    F: (N, M), front: (R, M) samples of the true Pareto front, mask: optional (N,) bool.
    Returns a scalar (inf when no point is valid).
    """
    F = sanitize_objectives(F)
    front = jnp.asarray(front, F.dtype)
    if F.ndim != 2 or front.ndim != 2 or F.shape[1] != front.shape[1]:
        raise ValueError(f"igd needs F (N, M) and front (R, M), got {F.shape} and {front.shape}")
    d2 = jnp.sum((front[:, None, :] - F[None, :, :]) ** 2, axis=-1)
    if mask is not None:
        d2 = jnp.where(jnp.asarray(mask, bool)[None, :], d2, jnp.inf)
    return jnp.mean(jnp.sqrt(jnp.min(d2, axis=1)))


@jax.jit
def igd_plus(F: jax.Array, front: jax.Array, mask: jax.Array | None = None) -> jax.Array:
    """IGD+ (Ishibuchi et al. 2015, "Modified distance calculation in generational distance and
    inverted generational distance", EMO 2015, LNCS 9018): mean over the reference front of the
    distance to the nearest point of F, where the distance from a reference point z to a solution
    a counts only the objectives in which a is worse, d+(z, a) = ||max(a - z, 0)||.

    Unlike IGD it is weakly Pareto compliant: a set that dominates another never scores worse.
    It is at most IGD, and 0 when every front point is weakly dominated by a point of F.
    F: (N, M), front: (R, M), mask: optional (N,) bool. Returns a scalar (inf when no point is
    valid).
    """
    F = sanitize_objectives(F)
    front = jnp.asarray(front, F.dtype)
    if F.ndim != 2 or front.ndim != 2 or F.shape[1] != front.shape[1]:
        raise ValueError(f"igd_plus needs F (N, M) and front (R, M), got {F.shape} and {front.shape}")
    d2 = jnp.sum(jnp.maximum(F[None, :, :] - front[:, None, :], 0.0) ** 2, axis=-1)
    if mask is not None:
        d2 = jnp.where(jnp.asarray(mask, bool)[None, :], d2, jnp.inf)
    return jnp.mean(jnp.sqrt(jnp.min(d2, axis=1)))
