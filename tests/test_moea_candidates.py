"""The pool a transfer source's POP_S is drawn from (trgo_jax.moea.base.pop_s_candidates): MOPSO's
repository and swarm together, the population for NSGA-II and RM-MEDA."""

import jax
import jax.numpy as jnp
import numpy as np

from trgo_jax import problems
from trgo_jax.moea import mopso, nsga2, rmmeda, run
from trgo_jax.moea.base import pop_s_candidates
from trgo_jax.moea.operators import survival_rank_crowding

N, G, POP_S = 200, 3, 100
PROB = problems.zdt1(n_var=10)
X0 = jax.random.uniform(jax.random.key(0), (N, 10))


def test_mopso_pool_is_repository_and_swarm_with_enough_members_for_pop_s():
    algo = mopso(generations=G)
    state = run(algo, jax.random.key(1), PROB, X0, PROB(X0), G)[0]
    states = jax.tree_util.tree_map(lambda a: a[None], state)  # the sweep vmaps over seeds
    X, F, valid = (np.asarray(a[0]) for a in jax.jit(jax.vmap(lambda s: pop_s_candidates(algo, s)))(states))
    assert X.shape == (2 * N, 10) and F.shape == (2 * N, 2)
    n = int(valid.sum())
    assert n >= POP_S and valid[:n].all()  # valid rows first
    pool = {r.tobytes() for r in X[valid]}
    assert len(pool) == n  # one row per distinct gait
    np.testing.assert_allclose(F[valid], np.asarray(PROB(jnp.asarray(X[valid]))), rtol=1e-5)
    rep_X, _, rep_valid = (np.asarray(a) for a in algo.archive(state))
    assert int(rep_valid.sum()) < POP_S  # the repository alone would not fill POP_S
    assert {r.tobytes() for r in rep_X[rep_valid]} <= pool
    assert {r.tobytes() for r in np.asarray(state.X)} <= pool
    idx = np.asarray(survival_rank_crowding(jnp.asarray(F[valid]), POP_S)[0])  # how the sweep takes POP_S
    assert len(set(idx.tolist())) == POP_S


def test_population_algorithms_pool_is_their_population():
    for algo in (nsga2(), rmmeda()):
        state = algo.init(jax.random.key(0), X0, PROB(X0))
        X, F, valid = pop_s_candidates(algo, state)
        Xp, Fp = algo.population(state)
        np.testing.assert_array_equal(X, Xp)
        np.testing.assert_array_equal(F, Fp)
        assert valid.shape == (N,) and bool(valid.all())
