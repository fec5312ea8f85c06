"""Multi-objective evolutionary algorithms as pure functional JAX transforms (SPEC §6, §10)."""

from trgo_jax.moea.indicators import hypervolume, igd
from trgo_jax.moea.operators import crowding_distance, non_dominated_mask, non_dominated_rank

__all__ = ["non_dominated_rank", "crowding_distance", "non_dominated_mask", "hypervolume", "igd"]
