"""NSGA-II, RM-MEDA and MOPSO: one compiled run vmapped over 8 seeds on ZDT1 with failed
evaluations mixed in (NaN and identical penalty points), plus the driver and bad input."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from trgo_jax import problems
from trgo_jax.moea import ALGORITHMS, generation, igd, mopso, nsga2, rmmeda, run

N, G, SEEDS = 100, 40, 8
ZDT1 = problems.zdt1()
FRONT = ZDT1.pareto_front()
TRACES = {"n": 0}


def objective(X):
    """ZDT1, except x0 in (0.85, 0.95]: the penalty (100, 100), and x0 > 0.95: NaN."""
    TRACES["n"] += 1  # runs once per trace, so counts compilations
    F = ZDT1.fn(X)
    F = jnp.where(X[:, :1] > 0.85, 100.0, F)
    return jnp.where(X[:, :1] > 0.95, jnp.nan, F)


def metrics(algo, state):
    X, F = algo.population(state)
    return {"igd": igd(F, FRONT), "x_min": X.min(), "x_max": X.max(),
            "x_finite": jnp.all(jnp.isfinite(X)), "shape_X": jnp.array(X.shape),
            "shape_F": jnp.array(F.shape)}


def make(name):
    return mopso(generations=G) if name == "mopso" else ALGORITHMS[name]()


# loose bounds after 4 000 evaluations: the initial population has IGD ~2.4 and a wrong
# selection or variation operator stays well above; the 25 000-evaluation figures are in
# benchmarks/results/quality.md
IGD_BOUND = {"nsga2": 0.35, "rmmeda": 1.2, "mopso": 1.0}


@pytest.mark.parametrize("name", ["nsga2", "rmmeda", "mopso"])
def test_run_jits_once_vmaps_over_seeds_and_keeps_population_sane(name):
    algo = make(name)

    def one(key):
        k0, k1 = jax.random.split(key)
        X0 = jax.random.uniform(k0, (N, ZDT1.n_var))
        return run(algo, k1, objective, X0, objective(X0), G, metrics)

    f = jax.jit(jax.vmap(one))
    before = TRACES["n"]
    state, m = f(jax.random.split(jax.random.key(0), SEEDS))
    _, m2 = f(jax.random.split(jax.random.key(1), SEEDS))
    assert TRACES["n"] - before <= 2  # one trace of `one` (the initial evaluation + the scan body)
    m, m2 = jax.tree.map(np.asarray, (m, m2))
    for mm in (m, m2):
        assert mm["igd"].shape == (SEEDS, G)
        assert mm["x_finite"].all() and (mm["x_min"] >= 0).all() and (mm["x_max"] <= 1).all()
        assert (mm["shape_X"] == [N, ZDT1.n_var]).all() and (mm["shape_F"] == [N, 2]).all()
    X, F = jax.vmap(algo.population)(state)
    assert X.shape == (SEEDS, N, ZDT1.n_var) and np.isfinite(np.asarray(F)).all()
    assert int(state.n_evals[0]) == N * (G + 1)
    final = m["igd"][:, -1]
    assert final.mean() < IGD_BOUND[name], final
    assert (final < m["igd"][:, 0]).all()  # every seed improved


def test_generation_step_drives_a_host_loop():
    algo = nsga2()
    step = generation(algo, ZDT1.fn)
    X0 = jax.random.uniform(jax.random.key(2), (8, ZDT1.n_var))
    state = algo.init(jax.random.key(3), X0, ZDT1.fn(X0))
    # tracing only (no compilation): the step maps a state to a state of the same structure
    out, m = jax.eval_shape(step, state, jax.random.key(4))
    assert jax.tree.structure(out) == jax.tree.structure(state)
    assert jax.tree.map(lambda a: a.shape, out) == jax.tree.map(lambda a: a.shape, state)
    assert m["f_mean"].shape == (2,)


@pytest.mark.parametrize("name", ["nsga2", "rmmeda", "mopso"])
def test_ask_tell_protocol_and_shape_errors(name):
    algo = make(name)
    X0 = jax.random.uniform(jax.random.key(0), (12, 6))
    F0 = jnp.stack([X0[:, 0], 1 - X0[:, 0] + X0[:, 1:].sum(1)], 1)
    key = jax.random.key(1)
    # abstract evaluation traces without compiling; shape checks run at trace time
    state = jax.eval_shape(algo.init, key, X0, F0)
    X, state = jax.eval_shape(algo.ask, key, state)
    assert X.shape == (12, 6)
    with pytest.raises(ValueError, match="tell"):
        jax.eval_shape(algo.tell, state, X0[:5], F0[:5])
    with pytest.raises(ValueError, match=r"\(12, 2\)"):
        jax.eval_shape(algo.tell, state, X0, F0[:, :1])
    with pytest.raises(ValueError, match="rows"):
        jax.eval_shape(algo.init, key, X0, F0[:5])
    with pytest.raises(ValueError, match="objectives"):
        jax.eval_shape(algo.init, key, X0, F0[:, :1])
    with pytest.raises(ValueError, match=r"\(N, D\)"):
        jax.eval_shape(algo.init, key, X0[0], F0)
    with pytest.raises(ValueError, match="too small"):
        jax.eval_shape(algo.init, key, X0[:1], F0[:1])


def test_population_too_small_for_rmmeda_clusters():
    key = jax.random.key(0)
    with pytest.raises(ValueError, match="at least 10"):
        jax.eval_shape(rmmeda().init, key, jnp.zeros((9, 4)), jnp.zeros((9, 2)))
    with pytest.raises(ValueError, match="D >= M"):
        jax.eval_shape(rmmeda(n_clusters=2).init, key, jnp.zeros((9, 2)), jnp.zeros((9, 3)))


@pytest.mark.parametrize("factory, kwargs, match", [
    (nsga2, {"eta_c": -1.0}, "eta_c"),
    (nsga2, {"p_crossover": 1.5}, "p_crossover"),
    (nsga2, {"n_offspring": 1}, "n_offspring"),
    (nsga2, {"p_mutation_var": "x"}, "p_mutation_var"),
    (rmmeda, {"n_clusters": 0}, "n_clusters"),
    (rmmeda, {"extension": -0.1}, "extension"),
    (rmmeda, {"max_pca_iter": 2.5}, "max_pca_iter"),
    (mopso, {"n_grid": 0}, "n_grid"),
    (mopso, {"w_damp": 0.0}, "w_damp"),
    (mopso, {"archive_size": 0}, "archive_size"),
    (mopso, {"mutation_rate": 0}, "mutation_rate"),
    (nsga2, {"no_such_option": 1}, "no_such_option"),
])
def test_invalid_config(factory, kwargs, match):
    with pytest.raises((ValueError, TypeError), match=match):
        factory(**kwargs)


def test_configs_are_frozen_and_hash_equal():
    a, b = nsga2(), nsga2()
    assert a == b and hash(a) == hash(b) and nsga2(eta_c=15.0) != a
    with pytest.raises(Exception):
        a.config.eta_c = 3.0


def test_mopso_repository_penalty_duplicates_truncation_and_fill():
    algo = mopso(archive_size=8)
    init, tell = jax.jit(algo.init), jax.jit(algo.tell)
    X0 = jax.random.uniform(jax.random.key(0), (20, 5))
    # every individual failed: identical penalty points take a single slot
    state = init(jax.random.key(1), X0, jnp.full((20, 2), 100.0))
    X, F, valid = algo.archive(state)
    assert int(valid.sum()) == 1 and X.shape == (8, 5)
    PX, PF = algo.population(state)
    assert PF.shape == (8, 2) and bool(jnp.all(PF == 100.0)) and bool(jnp.all(PX == PX[0]))
    # three distinct non-dominated points and a dominated one: slot i holds member i mod 3
    F3 = jnp.concatenate([jnp.array([[0.0, 1.0], [1.0, 0.0], [0.5, 0.5]]), jnp.full((17, 2), 2.0)])
    state = init(jax.random.key(1), X0, F3)
    got = np.asarray(algo.population(state)[1])
    np.testing.assert_array_equal(got[:3], got[3:6])
    assert sorted(map(tuple, got[:3].tolist())) == [(0.0, 1.0), (0.5, 0.5), (1.0, 0.0)]
    # a real front larger than the archive: truncated to capacity, all valid and distinct
    state = tell(state, X0, jnp.stack([X0[:, 0], 1 - X0[:, 0]], 1))
    X, F, valid = algo.archive(state)
    assert bool(valid.all()) and len(np.unique(np.asarray(F), axis=0)) == 8
