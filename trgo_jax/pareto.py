"""Pareto fronts of two objectives on the host, in numpy: ranks, the first front, NSGA-II's best k
by rank and crowding, and the exact hypervolume and IGD+, for code that reads results rather than
computes them (the study's report, the Rerun sink). Nothing here imports JAX.

Each mirrors its jitted counterpart in ``trgo_jax.moea`` (``operators.non_dominated_rank``,
``operators.survival_rank_crowding``, ``indicators.hypervolume``, ``indicators.igd_plus``):
the same algorithm in the precision of its input, so float32 objectives give the same ranks,
selection and order. The indicators compute in float32, as the jitted ones do at JAX's default
precision, and sum in float64. Objectives are minimised; a non-finite objective counts as the
largest float (``operators.sanitize_objectives``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["non_dominated_rank", "first_front", "best_by_rank_crowding", "hypervolume", "igd_plus"]


def _two(F, name: str) -> np.ndarray:
    F = np.asarray(F)
    if F.ndim != 2 or F.shape[1] != 2:
        raise ValueError(f"{name} takes (N, 2) objectives, got shape {F.shape}")
    if not np.issubdtype(F.dtype, np.floating):
        F = F.astype(np.float64)
    big = np.finfo(F.dtype).max
    return np.nan_to_num(F, nan=big, posinf=big, neginf=-big)


def non_dominated_rank(F, n_stop: int | None = None) -> np.ndarray:
    """(N,) int: the Pareto rank of each row of ``F (N, 2)``, 0 the first front; identical rows
    share a rank. Peeling stops once at least ``n_stop`` rows are ranked; the rest get N.

    Sorted by (f1, f2), a row is in the next front iff its f2 is below that of every unranked row
    before its group of duplicates: an exclusive running minimum answers that for all rows."""
    F = _two(F, "non_dominated_rank")
    n = F.shape[0]
    n_stop = n if n_stop is None else min(int(n_stop), n)
    order = np.lexsort((F[:, 1], F[:, 0]))
    f1, f2 = F[order, 0], F[order, 1]
    new_group = np.concatenate([[True], (f1[1:] != f1[:-1]) | (f2[1:] != f2[:-1])])
    group_start = np.maximum.accumulate(np.where(new_group, np.arange(n), 0))
    rank_s = np.full(n, n)
    k = ranked = 0
    while ranked < n_stop and k < n:
        free = rank_s == n
        running = np.minimum.accumulate(np.where(free, f2, np.inf))
        before = np.concatenate([[np.inf], running[:-1]])
        front = free & (f2 < before[group_start])
        rank_s[front] = k
        k, ranked = k + 1, ranked + int(front.sum())
    rank = np.empty(n, np.int64)
    rank[order] = rank_s
    return rank


def first_front(F) -> np.ndarray:
    """(N,) bool: the rows of ``F (N, 2)`` that no other row dominates (ties kept), in float64;
    a row with a NaN objective is in no front."""
    F = np.asarray(F, np.float64)
    return (non_dominated_rank(F, n_stop=1) == 0) & ~np.isnan(F).any(axis=1)


def _front_crowding(F: np.ndarray, rank: np.ndarray) -> np.ndarray:
    """Crowding distance within each front (Deb et al. 2002), with inf at its two ends: along a
    front of two objectives ascending f1 is descending f2, so both share neighbours."""
    n = F.shape[0]
    idx = np.arange(n)
    order = np.lexsort((F[:, 0], rank))
    r, f1, f2 = rank[order], F[order, 0], F[order, 1]
    first = np.concatenate([[True], r[1:] != r[:-1]])
    last = np.concatenate([r[1:] != r[:-1], [True]])
    start = np.maximum.accumulate(np.where(first, idx, 0))
    end = np.minimum.accumulate(np.where(last, idx, n - 1)[::-1])[::-1]
    span1, span2 = f1[end] - f1[start], f2[start] - f2[end]
    one = np.ones((), F.dtype)
    prv, nxt = np.maximum(idx - 1, 0), np.minimum(idx + 1, n - 1)
    d = (f1[nxt] - f1[prv]) / np.where(span1 > 0, span1, one) + (f2[prv] - f2[nxt]) / np.where(span2 > 0, span2, one)
    out = np.empty(n, F.dtype)
    out[order] = np.where(first | last, np.inf, d)
    return out


def best_by_rank_crowding(F, k: int) -> np.ndarray:
    """(k,) indices of the best k rows of ``F (N, 2)``, NSGA-II's survival: the whole fronts before
    the one that reaches k, then that front's rows by decreasing crowding, ties in row order."""
    F = _two(F, "best_by_rank_crowding")
    n = F.shape[0]
    if not 0 < k <= n:
        raise ValueError(f"k must be in [1, {n}], got {k}")
    rank = non_dominated_rank(F, n_stop=k)
    crowd = _front_crowding(F, rank)
    r_last = np.searchsorted(np.cumsum(np.bincount(rank, minlength=n + 1)), k)
    key = np.where(rank < r_last, np.inf, np.where(rank == r_last, np.minimum(crowd, np.finfo(F.dtype).max), -np.inf))
    return np.argsort(-key, kind="stable")[:k]


def hypervolume(F, ref) -> float:
    """Exact hypervolume dominated by ``F (N, 2)`` and bounded by ``ref (2,)`` (Zitzler & Thiele
    1998): sorted by f1, the region between consecutive f1 values is a rectangle under the
    running minimum of f2. Points not better than ref in both objectives add nothing; rows with
    a non-finite objective are ignored."""
    F = np.asarray(F, np.float32)
    if F.ndim != 2 or F.shape[1] != 2:
        raise ValueError(f"hypervolume takes (N, 2) objectives, got shape {F.shape}")
    ref = np.asarray(ref, np.float32)
    if ref.shape != (2,):
        raise ValueError(f"ref must have shape (2,), got {ref.shape}")
    ok = np.all(np.isfinite(F), axis=1)
    F = np.where(ok[:, None], np.minimum(F, ref), ref)
    order = np.lexsort((F[:, 1], F[:, 0]))
    x, y = F[order, 0], F[order, 1]
    width = np.concatenate([x[1:], ref[:1]]) - x
    height = ref[1] - np.minimum.accumulate(y)
    return float(np.float32(np.sum(width * height, dtype=np.float64)))


def igd_plus(F, front, mask=None) -> float:
    """IGD+ (Ishibuchi et al. 2015): the mean over the reference ``front (R, M)`` of the distance
    to the nearest row of ``F (N, M)``, counting only the objectives in which that row is worse,
    d+(z, a) = ||max(a - z, 0)||. ``mask`` (N,) bool: the rows to measure (inf when none)."""
    F = np.asarray(F, np.float32)
    F = np.nan_to_num(F, nan=np.finfo(np.float32).max, posinf=np.finfo(np.float32).max,
                      neginf=-np.finfo(np.float32).max)
    front = np.asarray(front, np.float32)
    if F.ndim != 2 or front.ndim != 2 or F.shape[1] != front.shape[1]:
        raise ValueError(f"igd_plus needs F (N, M) and front (R, M), got {F.shape} and {front.shape}")
    with np.errstate(over="ignore"):  # a row at the largest float is infinitely far
        d2 = np.sum(np.maximum(F[None, :, :] - front[:, None, :], np.float32(0.0)) ** 2, axis=-1)
    if mask is not None:
        d2 = np.where(np.asarray(mask, bool)[None, :], d2, np.float32(np.inf))
    d = np.sqrt(np.min(d2, axis=1))
    return float(np.float32(np.sum(d, dtype=np.float64) / d.size))
