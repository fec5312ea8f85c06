"""Tr-GO transfer (paper Section III.C-D): TCA, Tr-GIGP with pluggable inner solvers, and the
three initial-population strategies (``random``, ``platdata``, ``trgo``). See docs/transfer.md."""

from .gigp import MAPS, GIGPConfig, GIGPResult, tr_gigp
from .identity import IdentityMap, identity_map
from .inner import SOLVERS, ESConfig, SurrogateConfig
from .strategies import STRATEGIES, InitialPopulation, best_by_nds, initial_population
from .tca import TCA, mmd2, tca, tca_fit

__all__ = [
    "TCA", "tca", "tca_fit", "mmd2", "IdentityMap", "identity_map",
    "tr_gigp", "GIGPConfig", "GIGPResult", "MAPS", "SOLVERS", "ESConfig", "SurrogateConfig",
    "initial_population", "InitialPopulation", "STRATEGIES", "best_by_nds",
]
