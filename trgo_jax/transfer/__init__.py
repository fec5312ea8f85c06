"""Tr-GO transfer (paper Section III.C-D): TCA (or the identity map), Tr-GIGP with pluggable
inner solvers, and the initial-population strategies (``STRATEGIES``: the paper's ``random``,
``platdata``, ``trgo``, the baselines ``mutation`` and ``best_of_k``, and Tr-GO's ablations). See
docs/transfer.md."""

from .gigp import MAPS, GIGPConfig, GIGPResult, tr_gigp
from .identity import IdentityMap, identity_map
from .inner import SOLVERS, SurrogateConfig
from .inner_es import ESConfig
from .population import InitialPopulation, best_by_nds
from .strategies import (REGISTRY, STRATEGIES, Strategy, initial_population, resolve_strategy,
                         simulation_budget)
from .tca import TCA, mmd2, tca, tca_fit

__all__ = [
    "TCA", "tca", "tca_fit", "mmd2", "IdentityMap", "identity_map",
    "tr_gigp", "GIGPConfig", "GIGPResult", "MAPS", "SOLVERS", "ESConfig", "SurrogateConfig",
    "initial_population", "InitialPopulation", "STRATEGIES", "REGISTRY", "Strategy", "resolve_strategy",
    "simulation_budget", "best_by_nds",
]
