"""Populations sharded over 4 forced host devices evolve exactly as unsharded ones (issue 8).

Runs in a subprocess: the device count must be fixed before JAX starts.
RM-MEDA is not covered yet: its clustering and PCA reductions change order when the population
is sharded, and its runs diverge (measured: max |dF| 2.3 after 20 generations on ZDT1).
"""

import os
import subprocess
import sys
import textwrap

SCRIPT = textwrap.dedent("""
    import jax, numpy as np
    from jax.sharding import Mesh, NamedSharding, PartitionSpec as P
    from trgo_jax import problems
    from trgo_jax.moea import driver, mopso, nsga2
    assert len(jax.devices()) == 4, jax.devices()
    prob = problems.zdt1(n_var=30)
    sharding = NamedSharding(Mesh(np.array(jax.devices()), ("pop",)), P("pop"))
    X0 = jax.random.uniform(jax.random.PRNGKey(0), (64, 30))
    F0 = prob(X0)
    for make in (nsga2, mopso):
        algo = make()
        run = jax.jit(lambda k, X, F: driver.run(algo, k, prob, X, F, 20)[0])
        X1, F1 = algo.population(run(jax.random.PRNGKey(1), X0, F0))
        X2, F2 = algo.population(run(jax.random.PRNGKey(1), jax.device_put(X0, sharding),
                                     jax.device_put(F0, sharding)))
        assert np.array_equal(np.asarray(X1), np.asarray(X2)), make.__name__
        assert np.array_equal(np.asarray(F1), np.asarray(F2)), make.__name__
        print(make.__name__, "equal")
""")


def test_sharded_and_unsharded_runs_give_the_same_populations():
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=4", JAX_PLATFORMS="cpu")
    out = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stdout.split() == ["nsga2", "equal", "mopso", "equal"]
