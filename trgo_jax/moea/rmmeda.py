"""RM-MEDA (Zhang, Zhou and Jin 2008) as pure functions over population arrays.

Modelling: local PCA (Kambhatla and Leen 1997) partitions the population into K = 5 clusters
(at most 50 iterations, stopping early when the partition is stable); each cluster carries an
(m-1)-dimensional principal manifold, the box spanned by its members' projections extended by
25 % at both ends, and isotropic Gaussian noise whose variance is the mean of the residual
eigenvalues. Sampling (as in Zhou's reference code): every cluster with more than one member
gets at least 2 offspring and the rest in proportion to its manifold volume, latent coordinates
are Latin-hypercube samples within the cluster's box, and components that leave the unit box
move halfway back to the bound from the parent of the same index. Selection: non-dominated
sorting, then the splitting front loses its most crowded member one at a time, recomputing
crowding distance after each removal.

Departures, to keep shapes fixed: exactly N offspring per generation; clusters with fewer than
2 members produce nothing (the reference code still samples 2 points around their mean); the
remainder of the proportional split goes to the largest fractional shares (Hamilton) rather
than the reference code's loop; local PCA starts from K distinct random members as centres.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import jax
import jax.numpy as jnp

from trgo_jax.moea.base import check_population, check_told, is_number, require
from trgo_jax.moea.operators import front_crowding, non_dominated_rank, repair_midpoint
from trgo_jax.parallel import tree_dot, tree_sum

__all__ = ["RMMEDAConfig", "RMMEDAState", "RMMEDA", "rmmeda", "local_pca", "select_iterative"]


@dataclasses.dataclass(frozen=True)
class RMMEDAConfig:
    """RM-MEDA settings (Zhang, Zhou and Jin 2008; docs/moea.md)."""

    n_clusters: int = 5
    max_pca_iter: int = 50
    extension: float = 0.25

    def __post_init__(self):
        n = "rmmeda"
        for f in ("n_clusters", "max_pca_iter"):
            v = getattr(self, f)
            require(isinstance(v, int) and not isinstance(v, bool) and v >= 1, n,
                    f"{f} must be an int >= 1, got {v!r}")
        require(is_number(self.extension) and self.extension >= 0, n,
                f"extension must be >= 0, got {self.extension!r}")


class RMMEDAState(NamedTuple):
    X: jax.Array  # (N, D) population in [0, 1]
    F: jax.Array  # (N, M)
    generation: jax.Array  # () int32
    n_evals: jax.Array  # () int32


class LocalPCA(NamedTuple):
    labels: jax.Array  # (N,) int32 cluster of each point
    count: jax.Array  # (K,) members per cluster
    mean: jax.Array  # (K, D)
    U: jax.Array  # (K, D, q) principal directions
    resid: jax.Array  # (K,) mean residual eigenvalue (noise variance)
    lo: jax.Array  # (K, q) smallest projection of a member on each direction
    hi: jax.Array  # (K, q) largest


def _fit(X, labels, k, q):
    """Mean, top-q eigenvectors, residual variance and member count of each cluster."""
    d = X.shape[1]
    W = jax.nn.one_hot(labels, k, dtype=X.dtype)  # (N, K)
    # sums over the population axis in a fixed order (tree_sum, tree_dot), not a matmul: a matmul
    # over a sharded axis adds per-device partial sums, and the model would then depend on the
    # device count (docs/parallel.md)
    count = jnp.sum(labels[:, None] == jnp.arange(k), axis=0).astype(X.dtype)  # exact integers
    mean = tree_sum(W[:, :, None] * X[:, None]) / jnp.maximum(count, 1.0)[:, None]
    Xc = X[None] - mean[:, None]  # (K, N, D)
    Wc = W.T[:, :, None] * Xc  # exact: W is 0/1
    cov = tree_dot(Wc[:, :, :, None], Xc[:, :, None, :], axis=1) / jnp.maximum(count, 1.0)[:, None, None]
    # one matrix per LAPACK call: jaxlib 0.10's batched CPU eigh waits on sub-tasks in the
    # intra-op pool, and several devices doing so at once can exhaust it and hang
    evals, evecs = jax.lax.map(jnp.linalg.eigh, cov)  # ascending
    resid = jnp.mean(jnp.maximum(evals[:, : d - q], 0.0), axis=1)
    return count, mean, evecs[:, :, d - q:], resid, Xc


def _project(Xc, U):
    """Xc: (K, N, D), U: (K, D, q) -> (K, N, q) coordinates on each cluster's directions.

    A fixed-order sum over D: einsum's order changed with the number of rows on a device."""
    return tree_dot(Xc[..., None], U[:, None], axis=2)


def _sqnorm(V):
    return tree_dot(V, V, axis=-1)


def _assign(Xc, U, count):
    """Squared distance of every point to every cluster's affine principal subspace -> labels."""
    d2 = _sqnorm(Xc) - _sqnorm(_project(Xc, U))
    d2 = jnp.where(count[:, None] > 0, d2, jnp.inf)
    return jnp.argmin(d2, axis=0).astype(jnp.int32)


def local_pca(key: jax.Array, X: jax.Array, n_clusters: int, q: int, max_iter: int) -> LocalPCA:
    """Local PCA of X: (N, D) into n_clusters clusters with q-dimensional principal subspaces."""
    n = X.shape[0]
    centres = X[jax.random.choice(key, n, (n_clusters,), replace=False)]
    labels = jnp.argmin(_sqnorm(X[:, None] - centres[None]), axis=1).astype(jnp.int32)

    def cond(c):
        it, labels, changed = c
        return changed & (it < max_iter)

    def body(c):
        it, labels, _ = c
        count, _, U, _, Xc = _fit(X, labels, n_clusters, q)
        new = _assign(Xc, U, count)
        return it + 1, new, jnp.any(new != labels)

    _, labels, _ = jax.lax.while_loop(cond, body, (jnp.int32(0), labels, jnp.bool_(True)))
    count, mean, U, resid, Xc = _fit(X, labels, n_clusters, q)
    proj = _project(Xc, U)
    member = (labels[None, :] == jnp.arange(n_clusters)[:, None])[..., None]
    lo = jnp.min(jnp.where(member, proj, jnp.inf), axis=1)
    hi = jnp.max(jnp.where(member, proj, -jnp.inf), axis=1)
    empty = (count == 0)[:, None]
    return LocalPCA(labels, count, mean, U, resid, jnp.where(empty, 0.0, lo), jnp.where(empty, 0.0, hi))


def _allocate(model: LocalPCA, n: int) -> jax.Array:
    """Offspring per cluster, (K,) int32 summing to n: 2 per cluster of >1 member, rest by volume."""
    exist = model.count > 1
    vol = jnp.where(exist, jnp.prod(model.hi - model.lo, axis=1), 0.0)
    weight = jnp.where(jnp.sum(vol) > 0, vol, exist.astype(vol.dtype))
    share = (n - 2 * jnp.sum(exist)) * weight / jnp.sum(weight)
    cn = 2 * exist + jnp.floor(share).astype(jnp.int32)
    frac = jnp.where(exist, share - jnp.floor(share), -1.0)
    order = jnp.argsort(-frac)
    bonus = jnp.zeros_like(cn).at[order].set(jnp.arange(cn.shape[0]) < n - jnp.sum(cn))
    return cn + bonus


def _sample(key, model: LocalPCA, n: int, extension: float, dtype) -> jax.Array:
    """n points from the cluster models: Latin hypercube on the extended latent box plus noise."""
    k, q = model.lo.shape
    d = model.mean.shape[1]
    k_perm, k_u, k_eps = jax.random.split(key, 3)
    cn = _allocate(model, n)
    slot = jnp.arange(n)
    ends = jnp.cumsum(cn)
    cluster = jnp.searchsorted(ends, slot, side="right")
    cluster = jnp.where(cluster < k, cluster, jnp.argmax(cn))  # guard against rounding leftovers
    start = (ends - cn)[cluster]
    size = jnp.maximum(cn[cluster], 1)
    # Latin hypercube in each latent dimension: a random permutation of the slots of a cluster
    r = jax.random.uniform(k_perm, (q, n))
    order = jax.vmap(lambda ri: jnp.lexsort((ri, cluster)))(r)
    pos = jnp.zeros((q, n), jnp.int32).at[jnp.arange(q)[:, None], order].set(slot[None, :])
    strata = (pos - start[None, :] + 1 - jax.random.uniform(k_u, (q, n))) / size[None, :]
    width = model.hi - model.lo
    lo = model.lo - extension * width
    span = (1.0 + 2.0 * extension) * width
    theta = lo[cluster] + strata.T * span[cluster]  # (n, q)
    mean = model.mean[cluster]
    line = tree_dot(model.U[cluster], theta[:, None, :], axis=2)
    noise = jnp.sqrt(model.resid)[cluster][:, None] * jax.random.normal(k_eps, (n, d))
    return (mean + line + noise).astype(dtype)


def select_iterative(F: jax.Array, n_survive: int) -> jax.Array:
    """Non-dominated sorting, then one-by-one removal of the most crowded point of the splitting
    front with crowding recomputed after each removal. F: (N, M) -> (n_survive,) indices."""
    n = F.shape[0]
    rank = non_dominated_rank(F, n_stop=n_survive)
    r_last = jnp.sort(rank)[n_survive - 1]
    alive = rank <= r_last
    last = rank == r_last

    def cond(c):
        return jnp.sum(c) > n_survive

    def body(alive):
        cd = front_crowding(F, jnp.where(alive, rank, n + 1))
        # candidates' inf (front extremes) -> largest float, so a candidate always wins argmin
        cd = jnp.where(alive & last, jnp.minimum(cd, jnp.finfo(cd.dtype).max), jnp.inf)
        return alive.at[jnp.argmin(cd)].set(False)

    alive = jax.lax.while_loop(cond, body, alive)
    return jnp.nonzero(alive, size=n_survive)[0]


@dataclasses.dataclass(frozen=True)
class RMMEDA:
    config: RMMEDAConfig = RMMEDAConfig()
    name = "rmmeda"

    def min_population(self) -> int:
        return 2 * self.config.n_clusters

    def init(self, key: jax.Array, X: jax.Array, F: jax.Array) -> RMMEDAState:
        """X: (N, D) in [0, 1], F: (N, M); needs N >= 2 * n_clusters and D >= M."""
        del key
        X, F = check_population(self.name, X, F, self.min_population())
        if X.shape[1] < F.shape[1]:
            raise ValueError(f"rmmeda: an (m-1)-dimensional model needs D >= M variables, got "
                             f"D = {X.shape[1]}, M = {F.shape[1]}")
        return RMMEDAState(X, F, jnp.int32(0), jnp.int32(X.shape[0]))

    def model(self, key: jax.Array, state: RMMEDAState) -> LocalPCA:
        """The probability model built from the current population."""
        c = self.config
        return local_pca(key, state.X, c.n_clusters, state.F.shape[1] - 1, c.max_pca_iter)

    def ask(self, key: jax.Array, state: RMMEDAState) -> tuple[jax.Array, RMMEDAState]:
        """N offspring (N, D) in [0, 1] sampled from the local-PCA model."""
        k_model, k_sample = jax.random.split(key)
        model = self.model(k_model, state)
        X = _sample(k_sample, model, state.X.shape[0], self.config.extension, state.X.dtype)
        return repair_midpoint(X, state.X), state

    def tell(self, state: RMMEDAState, X: jax.Array, F: jax.Array) -> RMMEDAState:
        n, d = state.X.shape
        X, F = check_told(self.name, X, F, n, d, state.F.shape[1])
        XX = jnp.concatenate([state.X, X.astype(state.X.dtype)])
        FF = jnp.concatenate([state.F, F.astype(state.F.dtype)])
        idx = select_iterative(FF, n)
        return RMMEDAState(XX[idx], FF[idx], state.generation + 1, state.n_evals + n)

    def population(self, state: RMMEDAState) -> tuple[jax.Array, jax.Array]:
        return state.X, state.F


def rmmeda(**config) -> RMMEDA:
    """RM-MEDA with the given RMMEDAConfig fields (defaults: docs/moea.md)."""
    return RMMEDA(RMMEDAConfig(**config))
