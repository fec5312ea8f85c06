"""NSGA-II (Deb, Pratap, Agarwal and Meyarivan 2002) as pure functions over population arrays.

Follows the paper: crowded binary tournament on (rank, -crowding distance), SBX (eta_c = 20,
p_c = 0.9, each variable with probability 0.5) and polynomial mutation (eta_m = 20, each variable
with probability 1/D), then (mu + lambda) survival by non-dominated rank with crowding distance
on the splitting front. Departures, all to keep shapes fixed: exactly `n_offspring` (default N)
offspring per generation, the odd one of an odd count dropped; no duplicate elimination
(pymoo's default removes duplicate offspring and re-samples, a variable-size loop). The stored
rank and crowding are those computed on the merged 2N set, which is what the paper's
tournament reads.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import jax
import jax.numpy as jnp

from trgo_jax.moea.base import check_population, check_told, is_number, require
from trgo_jax.moea.operators import (binary_tournament, crowding_distance, non_dominated_rank,
                                     polynomial_mutation, sbx, survival_rank_crowding)

__all__ = ["NSGA2Config", "NSGA2State", "NSGA2", "nsga2"]


@dataclasses.dataclass(frozen=True)
class NSGA2Config:
    """NSGA-II settings (Deb et al. 2002; docs/moea.md). p_mutation_var None means 1/D; n_offspring None means N."""

    eta_c: float = 20.0
    eta_m: float = 20.0
    p_crossover: float = 0.9
    p_crossover_var: float = 0.5
    p_mutation_var: float | None = None
    n_offspring: int | None = None

    def __post_init__(self):
        n = "nsga2"
        require(is_number(self.eta_c) and self.eta_c >= 0, n, f"eta_c must be >= 0, got {self.eta_c!r}")
        require(is_number(self.eta_m) and self.eta_m >= 0, n, f"eta_m must be >= 0, got {self.eta_m!r}")
        for f in ("p_crossover", "p_crossover_var"):
            v = getattr(self, f)
            require(is_number(v) and 0 <= v <= 1, n, f"{f} must be in [0, 1], got {v!r}")
        v = self.p_mutation_var
        require(v is None or (is_number(v) and 0 <= v <= 1), n,
                f"p_mutation_var must be None (1/D) or in [0, 1], got {v!r}")
        v = self.n_offspring
        require(v is None or (isinstance(v, int) and not isinstance(v, bool) and v >= 2), n,
                f"n_offspring must be None (= N) or an int >= 2, got {v!r}")


class NSGA2State(NamedTuple):
    X: jax.Array  # (N, D) population in [0, 1]
    F: jax.Array  # (N, M) objectives
    rank: jax.Array  # (N,) int32, 0 = first front
    crowd: jax.Array  # (N,) crowding distance within the front
    generation: jax.Array  # () int32, tells so far
    n_evals: jax.Array  # () int32, evaluations told so far (initial population included)


@dataclasses.dataclass(frozen=True)
class NSGA2:
    config: NSGA2Config = NSGA2Config()
    name = "nsga2"
    min_population = 2  # one SBX pair

    def init(self, key: jax.Array, X: jax.Array, F: jax.Array) -> NSGA2State:
        """X: (N, D) in [0, 1], F: (N, M) its objectives. The key is unused (no sampling)."""
        del key
        X, F = check_population(self.name, X, F, self.min_population)
        rank = non_dominated_rank(F)
        return NSGA2State(X, F, rank, crowding_distance(F, rank), jnp.int32(0),
                          jnp.int32(X.shape[0]))

    def _n_offspring(self, state) -> int:
        return self.config.n_offspring or state.X.shape[0]

    def ask(self, key: jax.Array, state: NSGA2State) -> tuple[jax.Array, NSGA2State]:
        """Offspring (n_offspring, D) in [0, 1]: tournament, SBX, polynomial mutation."""
        c = self.config
        n_off = self._n_offspring(state)
        n_pairs = -(-n_off // 2)
        k_sel, k_x, k_m = jax.random.split(key, 3)
        parents = binary_tournament(k_sel, state.rank, state.crowd, 2 * n_pairs)
        P = state.X[parents]
        C1, C2 = sbx(k_x, P[0::2], P[1::2], c.eta_c, c.p_crossover, c.p_crossover_var)
        # interleave so that both children of a pair sit next to each other
        C = jnp.stack([C1, C2], axis=1).reshape(2 * n_pairs, -1)[:n_off]
        return polynomial_mutation(k_m, C, c.eta_m, c.p_mutation_var), state

    def tell(self, state: NSGA2State, X: jax.Array, F: jax.Array) -> NSGA2State:
        """(mu + lambda) survival of the N best of parents and offspring."""
        n, d = state.X.shape
        X, F = check_told(self.name, X, F, self._n_offspring(state), d, state.F.shape[1])
        XX = jnp.concatenate([state.X, X.astype(state.X.dtype)])
        FF = jnp.concatenate([state.F, F.astype(state.F.dtype)])
        idx, rank, crowd = survival_rank_crowding(FF, n)
        return NSGA2State(XX[idx], FF[idx], rank, crowd, state.generation + 1,
                          state.n_evals + X.shape[0])

    def population(self, state: NSGA2State) -> tuple[jax.Array, jax.Array]:
        return state.X, state.F


def nsga2(**config) -> NSGA2:
    """NSGA-II with the given NSGA2Config fields (defaults: docs/moea.md)."""
    return NSGA2(NSGA2Config(**config))
