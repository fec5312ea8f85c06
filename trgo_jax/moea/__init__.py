"""Multi-objective evolutionary algorithms as pure functional JAX transforms.

    algo = nsga2()                       # or rmmeda(), mopso(generations=G)
    state = algo.init(key, X0, F0)       # X0 (N, D) in [0, 1], F0 (N, M), minimised
    X, state = algo.ask(key, state)      # offspring / moved swarm, (N, D)
    state = algo.tell(state, X, F)       # F = evaluate(X), (N, M)
    X, F = algo.population(state)        # fixed shape

    res = minimize(problem, "nsga2", key=key, generations=G)   # a whole run: res.X, res.F, res.history

Algorithms by name: `get(name, **cfg)`, `names()`, `register(name, factory)`.
`driver.run` scans a whole run for a jittable objective; `driver.generation` gives one jittable
step. Shared operators live in `operators`, indicators in `indicators`.
"""

from trgo_jax.moea import driver, registry
from trgo_jax.moea.driver import generation, run
from trgo_jax.moea.indicators import hypervolume, igd
from trgo_jax.moea.optimize import GenerationInfo, MinimizeResult, minimize
from trgo_jax.moea.mopso import mopso
from trgo_jax.moea.nsga2 import nsga2
from trgo_jax.moea.operators import crowding_distance, non_dominated_mask, non_dominated_rank
from trgo_jax.moea.registry import get, names, register
from trgo_jax.moea.rmmeda import rmmeda

# name -> factory, a read-only view of the registry (registered algorithms appear in it)
ALGORITHMS = registry.FACTORIES

__all__ = ["nsga2", "rmmeda", "mopso", "ALGORITHMS", "register", "get", "names", "minimize",
           "MinimizeResult", "GenerationInfo", "non_dominated_rank", "crowding_distance",
           "non_dominated_mask", "hypervolume", "igd", "driver", "run", "generation"]
