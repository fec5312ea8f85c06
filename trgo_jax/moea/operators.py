"""Shared operators over population arrays: dominance, ranking, crowding, selection, variation.

Every function is pure, fixed-shape and jittable. Objectives are minimised. Decision vectors live
in the unit box [0, 1]^D (trgo_jax.robots.hexapod decodes it); the variation operators keep them there.

Non-finite objective values are read as the worst (largest) finite float, so that a NaN or an
infinity from a failed evaluation can never win a comparison nor break a sort (a failed gait's objectives are a finite penalty: trgo_jax.objectives).
"""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp

__all__ = [
    "sanitize_objectives",
    "dominance_matrix",
    "non_dominated_rank",
    "non_dominated_mask",
    "crowding_distance",
    "front_crowding",
    "survival_rank_crowding",
    "binary_tournament",
    "sbx",
    "polynomial_mutation",
    "repair_clip",
    "repair_midpoint",
]


def sanitize_objectives(F: jax.Array) -> jax.Array:
    """F: (N, M) float -> (N, M) finite: NaN and +inf become the largest float, -inf the smallest."""
    F = jnp.asarray(F)
    if not jnp.issubdtype(F.dtype, jnp.floating):
        F = F.astype(jnp.float32)
    big = jnp.finfo(F.dtype).max
    return jnp.nan_to_num(F, nan=big, posinf=big, neginf=-big)


@jax.jit
def dominance_matrix(F: jax.Array) -> jax.Array:
    """F: (N, M) -> D: (N, N) bool, D[i, j] = point i Pareto-dominates point j.

    Memory N^2 bytes (the (N, N, M) comparisons fuse into the reduction).
    """
    a, b = F[:, None, :], F[None, :, :]
    return jnp.all(a <= b, axis=-1) & jnp.any(a < b, axis=-1)


def _rank_2d(F: jax.Array, n_stop: int) -> jax.Array:
    """Front peeling for two objectives in O(N log N) + O(N) per front, no N^2 memory.

    After a lexicographic sort on (f1, f2), point j is dominated by an unranked point iff some
    unranked point strictly before its duplicate group has f2 <= f2_j: an exclusive running
    minimum of f2 over the unranked points answers that for all j at once.
    """
    n = F.shape[0]
    order = jnp.lexsort((F[:, 1], F[:, 0]))
    f1, f2 = F[order, 0], F[order, 1]
    idx = jnp.arange(n)
    new_group = jnp.concatenate(
        [jnp.ones((1,), bool), (f1[1:] != f1[:-1]) | (f2[1:] != f2[:-1])])
    group_start = jax.lax.cummax(jnp.where(new_group, idx, 0))
    inf = jnp.array(jnp.inf, F.dtype)

    def cond(c):
        k, rank_s, n_ranked = c
        return (n_ranked < n_stop) & (k < n)

    def body(c):
        k, rank_s, n_ranked = c
        free = rank_s == n
        running = jax.lax.cummin(jnp.where(free, f2, inf))
        excl = jnp.concatenate([jnp.full((1,), inf), running[:-1]])
        front = free & (f2 < excl[group_start])
        rank_s = jnp.where(front, k, rank_s)
        return k + 1, rank_s, n_ranked + jnp.sum(front)

    init = (jnp.int32(0), jnp.full((n,), n, jnp.int32), jnp.int32(0))
    _, rank_s, _ = jax.lax.while_loop(cond, body, init)
    return jnp.zeros((n,), jnp.int32).at[order].set(rank_s)


def _rank_general(F: jax.Array, n_stop: int) -> jax.Array:
    """Front peeling on the domination matrix (any M): N^2 bytes, O(N^2) per front."""
    n = F.shape[0]
    D = dominance_matrix(F)
    count = jnp.sum(D, axis=0, dtype=jnp.int32)

    def cond(c):
        k, rank, count, n_ranked = c
        return (n_ranked < n_stop) & (k < n)

    def body(c):
        k, rank, count, n_ranked = c
        front = (count == 0) & (rank == n)
        rank = jnp.where(front, k, rank)
        count = count - jnp.sum(D & front[:, None], axis=0, dtype=jnp.int32)
        return k + 1, rank, count, n_ranked + jnp.sum(front)

    init = (jnp.int32(0), jnp.full((n,), n, jnp.int32), count, jnp.int32(0))
    return jax.lax.while_loop(cond, body, init)[1]


@partial(jax.jit, static_argnames="n_stop")
def non_dominated_rank(F: jax.Array, mask: jax.Array | None = None,
                       n_stop: int | None = None) -> jax.Array:
    """Pareto rank of each point, 0 = first (non-dominated) front (Deb et al. 2002, §III-A).

    F: (N, M) objectives (minimised). mask: optional (N,) bool; invalid points neither dominate
    nor get a rank. n_stop: stop peeling once at least this many points are ranked (NSGA-II only
    needs the fronts that fill the next population). Returns (N,) int32; points left unranked
    (invalid, or beyond n_stop) get rank N. Identical points share a rank: neither dominates the
    other. Two objectives use a sort-based peel with O(N) memory; M > 2 a domination matrix of
    N^2 bytes.
    """
    F = sanitize_objectives(F)
    if F.ndim != 2:
        raise ValueError(f"F must be (N, M), got shape {F.shape}")
    n = F.shape[0]
    if mask is not None:
        # invalid rows sit at the largest float: they dominate no valid point, and they still
        # get peeled (so the loop ends), then their rank is overwritten below
        F = jnp.where(jnp.asarray(mask, bool)[:, None], F, jnp.finfo(F.dtype).max)
    n_stop = n if n_stop is None else min(int(n_stop), n)
    rank = _rank_2d(F, n_stop) if F.shape[1] == 2 else _rank_general(F, n_stop)
    if mask is not None:
        rank = jnp.where(jnp.asarray(mask, bool), rank, n)
    return rank


@jax.jit
def non_dominated_mask(F: jax.Array, mask: jax.Array | None = None) -> jax.Array:
    """(N,) bool: point is valid and dominated by no valid point. Duplicates are all kept."""
    return non_dominated_rank(F, mask, n_stop=1) == 0


@jax.jit
def crowding_distance(F: jax.Array, rank: jax.Array) -> jax.Array:
    """Crowding distance of each point within its front (Deb et al. 2002, §III-B).

    F: (N, M), rank: (N,) int, points of equal rank form one front. Returns (N,) float: the sum
    over objectives of (f[next] - f[prev]) / (f_max - f_min) of the front, with +inf at both
    extremes of every objective. A zero objective range contributes 0 to interior points (the
    divisor becomes 1) instead of NaN; among exact duplicates only the ends of the run get the
    neighbours' distance, so duplicates are dropped first.
    """
    F = sanitize_objectives(F)
    n, m = F.shape
    rank = jnp.asarray(rank, jnp.int32)
    idx = jnp.arange(n)
    total = jnp.zeros((n,), F.dtype)
    for j in range(m):  # M is static and small
        order = jnp.lexsort((F[:, j], rank))
        r, f = rank[order], F[order, j]
        first = jnp.concatenate([jnp.ones((1,), bool), r[1:] != r[:-1]])
        last = jnp.concatenate([r[1:] != r[:-1], jnp.ones((1,), bool)])
        start = jax.lax.cummax(jnp.where(first, idx, 0))
        end = jax.lax.cummin(jnp.where(last, idx, n - 1), reverse=True)
        span = f[end] - f[start]
        span = jnp.where(span > 0, span, 1.0)
        prev = f[jnp.maximum(idx - 1, 0)]
        nxt = f[jnp.minimum(idx + 1, n - 1)]
        d = jnp.where(first | last, jnp.inf, (nxt - prev) / span)
        total = total.at[order].add(d)
    return total


def front_crowding(F: jax.Array, rank: jax.Array) -> jax.Array:
    """crowding_distance(F, rank) for a non-dominated ranking (equal-rank points mutually
    non-dominated), with one sort instead of M when M = 2: within a front, ascending f1 is
    descending f2, so both objectives share neighbours and extremes. Groups that are not fronts
    (e.g. unranked points) get meaningless values; callers never select on them."""
    F = sanitize_objectives(F)
    if F.shape[1] != 2:
        return crowding_distance(F, rank)
    n = F.shape[0]
    idx = jnp.arange(n)
    order = jnp.lexsort((F[:, 0], rank))
    r, f1, f2 = rank[order], F[order, 0], F[order, 1]
    first = jnp.concatenate([jnp.ones((1,), bool), r[1:] != r[:-1]])
    last = jnp.concatenate([r[1:] != r[:-1], jnp.ones((1,), bool)])
    start = jax.lax.cummax(jnp.where(first, idx, 0))
    end = jax.lax.cummin(jnp.where(last, idx, n - 1), reverse=True)
    span1, span2 = f1[end] - f1[start], f2[start] - f2[end]
    prv, nxt = jnp.maximum(idx - 1, 0), jnp.minimum(idx + 1, n - 1)
    d = ((f1[nxt] - f1[prv]) / jnp.where(span1 > 0, span1, 1.0)
         + (f2[prv] - f2[nxt]) / jnp.where(span2 > 0, span2, 1.0))
    d = jnp.where(first | last, jnp.inf, d)
    return jnp.zeros((n,), F.dtype).at[order].set(d)


@partial(jax.jit, static_argnames="n_survive")
def survival_rank_crowding(F: jax.Array, n_survive: int) -> tuple[jax.Array, jax.Array, jax.Array]:
    """(mu + lambda) survival of NSGA-II: the n_survive best by (rank, -crowding distance).

    F: (N, M). Returns (idx (n_survive,), rank (n_survive,), crowding (n_survive,)) of the
    survivors: the whole fronts before the splitting one, then the splitting front's members by
    decreasing crowding. Peeling stops once n_survive points are ranked.
    """
    n = F.shape[0]
    if not 0 < n_survive <= n:
        raise ValueError(f"n_survive must be in [1, {n}], got {n_survive}")
    rank = non_dominated_rank(F, n_stop=n_survive)
    crowd = front_crowding(F, rank)
    # the splitting front: the first rank whose cumulative size reaches n_survive
    counts = jnp.zeros((n + 1,), jnp.int32).at[rank].add(1)
    r_last = jnp.searchsorted(jnp.cumsum(counts), n_survive)
    # one top_k instead of a two-key sort: earlier fronts at +inf, the splitting front by
    # crowding (its extremes at the largest float, below +inf), everything after at -inf
    big = jnp.finfo(crowd.dtype).max
    key = jnp.where(rank < r_last, jnp.inf,
                    jnp.where(rank == r_last, jnp.minimum(crowd, big), -jnp.inf))
    idx = jax.lax.top_k(key, n_survive)[1]
    return idx, rank[idx], crowd[idx]


def binary_tournament(key: jax.Array, rank: jax.Array, crowd: jax.Array, n_select: int) -> jax.Array:
    """Crowded binary tournament (Deb et al. 2002): lower rank wins, then larger crowding.

    Competitors are drawn from stacked random permutations, so every individual enters about
    2 * n_select / N tournaments (the scheme of Deb's reference code). Returns (n_select,) indices.
    """
    n = rank.shape[0]
    n_perm = -(-2 * n_select // n)
    keys = jax.random.split(key, n_perm)
    comp = jax.vmap(lambda k: jax.random.permutation(k, n))(keys).reshape(-1)[: 2 * n_select]
    a, b = comp[0::2], comp[1::2]
    a_wins = (rank[a] < rank[b]) | ((rank[a] == rank[b]) & (crowd[a] >= crowd[b]))
    return jnp.where(a_wins, a, b)


def sbx(key: jax.Array, P1: jax.Array, P2: jax.Array, eta: float = 20.0, prob: float = 0.9,
        prob_var: float = 0.5) -> tuple[jax.Array, jax.Array]:
    """Simulated binary crossover, bounded form (Deb & Agrawal 1995; Deb's NSGA-II code), in [0, 1].

    P1, P2: (P, D) parent pairs -> two (P, D) children. Each pair crosses with probability
    `prob`, each variable with `prob_var`; children's variables swap with probability 0.5.
    """
    k_pair, k_var, k_u, k_swap = jax.random.split(key, 4)
    p, d = P1.shape
    y1, y2 = jnp.minimum(P1, P2), jnp.maximum(P1, P2)
    diff = y2 - y1
    do = (jax.random.uniform(k_pair, (p, 1)) < prob) & (jax.random.uniform(k_var, (p, d)) < prob_var)
    do = do & (diff > 1e-14)
    safe = jnp.where(diff > 1e-14, diff, 1.0)
    u = jax.random.uniform(k_u, (p, d))
    e1 = 1.0 / (eta + 1.0)

    def betaq(beta):
        alpha = 2.0 - beta ** (-(eta + 1.0))
        return jnp.where(u <= 1.0 / alpha, (u * alpha) ** e1,
                         (1.0 / jnp.maximum(2.0 - u * alpha, 1e-30)) ** e1)

    c1 = 0.5 * (y1 + y2 - betaq(1.0 + 2.0 * y1 / safe) * diff)
    c2 = 0.5 * (y1 + y2 + betaq(1.0 + 2.0 * (1.0 - y2) / safe) * diff)
    c1, c2 = jnp.clip(c1, 0.0, 1.0), jnp.clip(c2, 0.0, 1.0)
    swap = jax.random.uniform(k_swap, (p, d)) < 0.5
    c1, c2 = jnp.where(swap, c2, c1), jnp.where(swap, c1, c2)
    return jnp.where(do, c1, P1), jnp.where(do, c2, P2)


def polynomial_mutation(key: jax.Array, X: jax.Array, eta: float = 20.0,
                        prob_var: float | None = None) -> jax.Array:
    """Polynomial mutation, bounded form (Deb & Goyal 1996; Deb's NSGA-II code), in [0, 1].

    X: (N, D). Each variable mutates with probability prob_var (default 1/D: one on average).
    """
    n, d = X.shape
    prob_var = 1.0 / d if prob_var is None else prob_var
    k_do, k_u = jax.random.split(key)
    do = jax.random.uniform(k_do, (n, d)) < prob_var
    u = jax.random.uniform(k_u, (n, d))
    # Deb's formula, val = 2u + (1-2u)(1-x)^(eta+1) and dq = val^(1/(eta+1)) - 1 for u < 0.5
    # (mirrored for u >= 0.5), written with log1p/expm1: in float32, (1 - x) rounds to 1 for
    # x < 6e-8 and the plain form stops moving variables near a bound, where ZDT6's optimum
    # (x ~ 1e-12) lies
    e = 1.0 / (eta + 1.0)
    lower = u < 0.5
    dist = jnp.where(lower, X, 1.0 - X)  # distance to the bound the step heads for
    s = jnp.where(lower, 1.0 - 2.0 * u, 2.0 * u - 1.0)  # in [0, 1]
    val_m1 = s * jnp.expm1((eta + 1.0) * jnp.log1p(-jnp.minimum(dist, 1.0)))  # val - 1 in [-1, 0]
    step = -jnp.expm1(e * jnp.log1p(jnp.maximum(val_m1, -1.0 + 1e-7)))  # 1 - val^e >= 0
    dq = jnp.where(lower, -step, step)
    return jnp.where(do, jnp.clip(X + dq, 0.0, 1.0), X)


def repair_clip(X: jax.Array) -> jax.Array:
    """Project onto the unit box; NaN becomes the box centre."""
    return jnp.clip(jnp.nan_to_num(X, nan=0.5), 0.0, 1.0)


def repair_midpoint(X: jax.Array, X_ref: jax.Array) -> jax.Array:
    """Out-of-box components move halfway from the violated bound to X_ref's value.

    X, X_ref: (N, D), X_ref inside the box (a parent). This is the boundary check of Zhou's
    reference RM-MEDA code: it keeps offspring spread near a bound instead of piling them onto
    it as clipping does. NaN components are treated as below the lower bound.
    """
    ref = jnp.clip(X_ref, 0.0, 1.0)
    X = jnp.where((X < 0.0) | jnp.isnan(X), 0.5 * ref, X)
    return jnp.where(X > 1.0, 0.5 * (ref + 1.0), X)
