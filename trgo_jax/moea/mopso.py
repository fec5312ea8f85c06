"""MOPSO (Coello Coello, Toscano Pulido and Salazar Lechuga 2004) as pure functions over arrays.

A swarm of N particles with velocities and personal bests, and an external repository of
non-dominated solutions of fixed capacity with a validity mask. An adaptive hypercube grid
(7 divisions per objective over the repository's range inflated by alpha = 0.1 on each side)
drives leader selection, by roulette over occupied hypercubes with P(cube) ∝ exp(-beta·count)
(beta = 2) then a uniform member of the cube, and repository truncation, removing members one by
one from cubes drawn with P ∝ exp(gamma·count) (gamma = 2). Velocity
v = w·v + c1·r1·(pbest - x) + c2·r2·(leader - x), w = 0.5 damped by 0.99 per generation,
c1 = 1, c2 = 2; a particle leaving the box is put on the bound and its velocity reversed
there. Mutation (the YPEA form of the paper's operator): with probability
pm = (1 - t/(T-1))^(1/mu), mu = 0.1, one random variable is redrawn uniformly within ±pm of its
value. A personal best is replaced by a dominating position, kept against a dominated one, and
replaced with probability 1/2 otherwise.

Departures, to keep shapes fixed and one evaluation per particle per generation: the mutation
acts on the moved particle before it is evaluated (YPEA evaluates twice and keeps the mutant
only if it wins); the grid has exactly 7 cells per objective (no open cells beyond the
inflated range); the repository keeps one member per distinct objective vector, so that many
identical penalty points fill a single slot.

`population(state)` is the repository: (archive_size, D) and (archive_size, M), with the
invalid slots filled by repeating the valid members in order (slot i holds valid member
i mod n_valid), so hypervolume, IGD and the non-dominated set are those of the repository and
objective means are those of the repository up to the repetition. `archive(state)` gives
the raw arrays with the mask. `pop_s_candidates(state)` adds the swarm to the repository, the
pool a transfer source's POP_S is chosen from.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import jax
import jax.numpy as jnp

from trgo_jax.moea.base import check_population, check_told, is_number, require
from trgo_jax.moea.operators import dominance_matrix, non_dominated_mask

__all__ = ["MOPSOConfig", "MOPSOState", "MOPSO", "mopso"]


@dataclasses.dataclass(frozen=True)
class MOPSOConfig:
    """MOPSO settings (Coello, Pulido and Lechuga 2004; docs/moea.md). archive_size None means N; generations sets the mutation schedule."""

    archive_size: int | None = None
    n_grid: int = 7
    alpha: float = 0.1
    beta: float = 2.0
    gamma: float = 2.0
    w: float = 0.5
    w_damp: float = 0.99
    c1: float = 1.0
    c2: float = 2.0
    mutation_rate: float = 0.1
    generations: int = 100

    def __post_init__(self):
        n = "mopso"
        v = self.archive_size
        require(v is None or (isinstance(v, int) and not isinstance(v, bool) and v >= 1), n,
                f"archive_size must be None (= N) or an int >= 1, got {v!r}")
        for f in ("n_grid", "generations"):
            v = getattr(self, f)
            require(isinstance(v, int) and not isinstance(v, bool) and v >= 1, n,
                    f"{f} must be an int >= 1, got {v!r}")
        for f in ("alpha", "beta", "gamma", "w", "c1", "c2"):
            v = getattr(self, f)
            require(is_number(v) and v >= 0, n, f"{f} must be a number >= 0, got {v!r}")
        require(is_number(self.w_damp) and 0 < self.w_damp <= 1, n,
                f"w_damp must be in (0, 1], got {self.w_damp!r}")
        require(is_number(self.mutation_rate) and self.mutation_rate > 0, n,
                f"mutation_rate must be > 0, got {self.mutation_rate!r}")


class MOPSOState(NamedTuple):
    X: jax.Array  # (N, D) particle positions in [0, 1]
    V: jax.Array  # (N, D) velocities
    F: jax.Array  # (N, M) objectives of X
    pbest_X: jax.Array  # (N, D)
    pbest_F: jax.Array  # (N, M)
    rep_X: jax.Array  # (A, D) repository
    rep_F: jax.Array  # (A, M)
    rep_valid: jax.Array  # (A,) bool
    key: jax.Array  # randomness for the next tell (drawn in ask)
    generation: jax.Array  # () int32
    n_evals: jax.Array  # () int32


def _grid_cells(F, valid, n_grid, alpha):
    """Hypercube index of each row (flattened over objectives) on the grid of the valid rows."""
    big = jnp.inf
    fmin = jnp.min(jnp.where(valid[:, None], F, big), axis=0)
    fmax = jnp.max(jnp.where(valid[:, None], F, -big), axis=0)
    dc = fmax - fmin
    lo, width = fmin - alpha * dc, (1.0 + 2.0 * alpha) * dc
    u = (F - lo) / jnp.where(width > 0, width, 1.0)
    cell = jnp.clip(jnp.floor(u * n_grid), 0, n_grid - 1).astype(jnp.int32)
    weights = n_grid ** jnp.arange(F.shape[1], dtype=jnp.int32)
    return jnp.sum(cell * weights, axis=1)


def _cell_counts(cell, valid, n_cells):
    count = jnp.zeros((n_cells,), jnp.int32).at[cell].add(valid.astype(jnp.int32))
    return count[cell]


def _unique_rows(A, keep):
    """keep & first occurrence of each distinct row of A: (N, C) among the kept rows."""
    n, m = A.shape
    order = jnp.lexsort(tuple(A[:, j] for j in reversed(range(m))) + (~keep,))
    As, ks = A[order], keep[order]
    same = jnp.concatenate([jnp.zeros((1,), bool), jnp.all(As[1:] == As[:-1], axis=1) & ks[:-1]])
    return jnp.zeros((n,), bool).at[order].set(ks & ~same)


def _compact(keep, X, F, size):
    """The kept rows of X and F first, in order, in ``size`` slots (the unused ones repeat row 0),
    and the (size,) mask of the kept slots."""
    idx = jnp.nonzero(keep, size=size, fill_value=0)[0]
    return X[idx], F[idx], jnp.arange(size) < jnp.sum(keep)


@dataclasses.dataclass(frozen=True)
class MOPSO:
    config: MOPSOConfig = MOPSOConfig()
    name = "mopso"
    min_population = 2  # a swarm of one has no neighbours to learn from

    def _n_cells(self, m: int) -> int:
        n_cells = self.config.n_grid ** m
        if n_cells > 2**24:
            raise ValueError(f"mopso: n_grid ** M = {n_cells} hypercubes is too many; lower n_grid")
        return n_cells

    def _update_repository(self, key, rep_X, rep_F, rep_valid, X, F):
        """Merge (X, F) into the repository: non-dominated, distinct, truncated to capacity."""
        a = rep_X.shape[0]
        cX = jnp.concatenate([rep_X, X])
        cF = jnp.concatenate([rep_F, F])
        valid = jnp.concatenate([rep_valid, jnp.ones((X.shape[0],), bool)])
        keep = _unique_rows(cF, non_dominated_mask(cF, valid))
        c = self.config
        cell = _grid_cells(cF, keep, c.n_grid, c.alpha)
        n_cells = self._n_cells(cF.shape[1])

        def cond(s):
            return jnp.sum(s[0]) > a

        def body(s):
            keep, key = s
            key, sub = jax.random.split(key)
            cnt = _cell_counts(cell, keep, n_cells).astype(cF.dtype)
            # P(member) = P(cube) / count with P(cube) ∝ exp(gamma * count)
            logits = jnp.where(keep, c.gamma * cnt - jnp.log(jnp.maximum(cnt, 1.0)), -jnp.inf)
            return keep.at[jax.random.categorical(sub, logits)].set(False), key

        keep, _ = jax.lax.while_loop(cond, body, (keep, key))
        return _compact(keep, cX, cF, a)

    def init(self, key: jax.Array, X: jax.Array, F: jax.Array) -> MOPSOState:
        """X: (N, D) initial swarm in [0, 1], F: (N, M). Velocities start at 0, personal bests at
        X, and the repository holds the distinct non-dominated members of (X, F)."""
        X, F = check_population(self.name, X, F, self.min_population)
        n, d = X.shape
        m = F.shape[1]
        self._n_cells(m)
        a = self.config.archive_size or n
        k_rep, k_next = jax.random.split(key)
        empty_X, empty_F = jnp.zeros((a, d), X.dtype), jnp.zeros((a, m), F.dtype)
        rep = self._update_repository(k_rep, empty_X, empty_F, jnp.zeros((a,), bool), X, F)
        return MOPSOState(X, jnp.zeros_like(X), F, X, F, *rep, k_next, jnp.int32(0), jnp.int32(n))

    def ask(self, key: jax.Array, state: MOPSOState) -> tuple[jax.Array, MOPSOState]:
        """Move the swarm: leaders from the repository grid, velocity update, box, mutation."""
        c = self.config
        n, d = state.X.shape
        k_lead, k_r1, k_r2, k_mut, k_dim, k_val, k_tell = jax.random.split(key, 7)
        valid = state.rep_valid
        cell = _grid_cells(state.rep_F, valid, c.n_grid, c.alpha)
        cnt = _cell_counts(cell, valid, self._n_cells(state.rep_F.shape[1])).astype(state.X.dtype)
        # P(member) = P(cube) / count with P(cube) ∝ exp(-beta * count)
        logits = jnp.where(valid, -c.beta * cnt - jnp.log(jnp.maximum(cnt, 1.0)), -jnp.inf)
        leader = state.rep_X[jax.random.categorical(k_lead, logits, shape=(n,))]
        t = state.generation.astype(state.X.dtype)
        w = c.w * c.w_damp ** t
        r1 = jax.random.uniform(k_r1, (n, d), state.X.dtype)
        r2 = jax.random.uniform(k_r2, (n, d), state.X.dtype)
        V = w * state.V + c.c1 * r1 * (state.pbest_X - state.X) + c.c2 * r2 * (leader - state.X)
        X = state.X + V
        out = (X < 0.0) | (X > 1.0)
        V = jnp.where(out, -V, V)
        X = jnp.clip(X, 0.0, 1.0)
        # mutation, shrinking from every particle over the whole box to none at the last generation
        frac = jnp.clip(t / max(c.generations - 1, 1), 0.0, 1.0)
        pm = (1.0 - frac) ** (1.0 / c.mutation_rate)
        hit = jax.random.uniform(k_mut, (n,)) < pm
        j = jax.random.randint(k_dim, (n,), 0, d)
        xj = X[jnp.arange(n), j]
        lo, hi = jnp.maximum(xj - pm, 0.0), jnp.minimum(xj + pm, 1.0)
        new = lo + (hi - lo) * jax.random.uniform(k_val, (n,), state.X.dtype)
        X = X.at[jnp.arange(n), j].set(jnp.where(hit, new, xj))
        return X, state._replace(V=V, key=k_tell)

    def tell(self, state: MOPSOState, X: jax.Array, F: jax.Array) -> MOPSOState:
        n, d = state.X.shape
        X, F = check_told(self.name, X, F, n, d, state.F.shape[1])
        X, F = X.astype(state.X.dtype), F.astype(state.F.dtype)
        k_pb, k_rep = jax.random.split(state.key)
        new_dom = jax.vmap(lambda a, b: dominance_matrix(jnp.stack([a, b]))[0, 1])(F, state.pbest_F)
        old_dom = jax.vmap(lambda a, b: dominance_matrix(jnp.stack([a, b]))[0, 1])(state.pbest_F, F)
        coin = jax.random.uniform(k_pb, (n,)) < 0.5
        take = new_dom | (~old_dom & coin)
        pbest_X = jnp.where(take[:, None], X, state.pbest_X)
        pbest_F = jnp.where(take[:, None], F, state.pbest_F)
        rep = self._update_repository(k_rep, state.rep_X, state.rep_F, state.rep_valid, X, F)
        return state._replace(X=X, F=F, pbest_X=pbest_X, pbest_F=pbest_F, rep_X=rep[0],
                              rep_F=rep[1], rep_valid=rep[2], generation=state.generation + 1,
                              n_evals=state.n_evals + n)

    def archive(self, state: MOPSOState) -> tuple[jax.Array, jax.Array, jax.Array]:
        """The repository as stored: X (A, D), F (A, M), valid (A,) bool (valid slots first)."""
        return state.rep_X, state.rep_F, state.rep_valid

    def population(self, state: MOPSOState) -> tuple[jax.Array, jax.Array]:
        """The repository with invalid slots filled by repeating the valid members in order."""
        a = state.rep_X.shape[0]
        src = jnp.arange(a) % jnp.maximum(jnp.sum(state.rep_valid), 1)
        return state.rep_X[src], state.rep_F[src]

    def pop_s_candidates(self, state: MOPSOState) -> tuple[jax.Array, jax.Array, jax.Array]:
        """The pool a transfer source's POP_S is drawn from (best by non-dominated sorting): the
        repository and the current swarm, one row per distinct decision vector, with objectives.
        X (A + N, D), F (A + N, M), valid (A + N,) bool, valid rows first. The repository holds
        only non-dominated members, often fewer than POP_S; the swarm adds the later fronts."""
        X = jnp.concatenate([state.rep_X, state.X])
        F = jnp.concatenate([state.rep_F, state.F])
        keep = _unique_rows(X, jnp.concatenate([state.rep_valid, jnp.ones(state.X.shape[0], bool)]))
        return _compact(keep, X, F, X.shape[0])


def mopso(**config) -> MOPSO:
    """MOPSO with the given MOPSOConfig fields (defaults: docs/moea.md)."""
    return MOPSO(MOPSOConfig(**config))
