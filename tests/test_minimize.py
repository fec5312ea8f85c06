"""trgo_jax.minimize and the algorithm registry: convergence, determinism of keys, callbacks and
early stopping, continuing from a state, the host-evaluator path, batches of seeds, a user's
algorithm by name, and argument errors.

Every NSGA-II run here has the same shapes (ZDT1, 30 variables, N = 100) and reference point, so
the module compiles each program once; the other runs use a small user algorithm that compiles
in a moment.
"""

import dataclasses
import subprocess
import sys
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import trgo_jax
from trgo_jax import moea, problems
from trgo_jax.moea import igd, minimize, nsga2

ZDT1 = problems.zdt1()
FRONT = ZDT1.pareto_front()
N, G = 100, 40
REF = (1.1, 1.1)


def run(key=0, generations=G, **kw):
    key = jax.random.key(key) if isinstance(key, int) else key
    kw = {"pop_size": N, **kw} if "state" not in kw and "X0" not in kw else kw
    return minimize(kw.pop("problem", ZDT1), kw.pop("algorithm", "nsga2"), key=key,
                    generations=generations, ref_point=REF, **kw)


def same(a, b):
    return (np.array_equal(np.asarray(a.X), np.asarray(b.X)) and np.array_equal(np.asarray(a.F), np.asarray(b.F))
            and a.history.keys() == b.history.keys()
            and all(np.array_equal(a.history[k], b.history[k]) for k in a.history))


@pytest.fixture(scope="module")
def base():
    return run()


# ---------------------------------------------------------------- the jitted path


def test_nsga2_on_zdt1_converges_with_a_consistent_history(base):
    # the bound test_moea_algorithms.py sets for the scan driver at the same budget (4 000
    # evaluations); the random start has IGD ~2.4
    assert float(igd(base.F, FRONT)) < 0.35
    assert base.X.shape == (N, 30) and base.F.shape == (N, 2) and not base.stopped
    assert base.generations == G and base.n_evals == N * (G + 1) == int(base.state.n_evals)
    h = base.history
    assert list(h["generation"]) == list(range(1, G + 1))
    assert list(h["n_evals"]) == [N * (g + 1) for g in range(1, G + 1)]
    assert h["f_min"].shape == h["f_mean"].shape == (G, 2) and h["hv"].shape == (G,)
    # (mu + lambda) survival never loses the population's hypervolume
    assert np.all(np.diff(h["hv"]) >= -1e-6) and h["hv"][-1] > h["hv"][0] + 0.1
    np.testing.assert_allclose(h["hv"][-1], moea.hypervolume(base.F, jnp.asarray(REF)), rtol=1e-6)
    assert base.algorithm == nsga2()
    X, F = base.non_dominated()
    assert 0 < len(F) <= N and not np.any(np.all(F[:, None] <= F[None], -1) & np.any(F[:, None] < F[None], -1))


def test_same_key_same_run_other_key_other_run(base):
    assert same(run(), base)
    other = run(key=1)
    assert not np.array_equal(np.asarray(other.X), np.asarray(base.X))
    assert float(igd(other.F, FRONT)) < 0.35


def test_callbacks_see_every_generation_and_stop_early_at_the_same_state(base):
    seen = []

    def watch(info):
        seen.append((info.generation, info.n_evals, info.X_new.shape, info.F_new.shape, float(info.stats["hv"])))
        np.testing.assert_array_equal(info.X, nsga2().population(info.state)[0])

    stop_at = 7
    res = run(callbacks=[watch, lambda info: info.generation == stop_at])
    assert res.stopped and res.generations == stop_at and len(res.history["hv"]) == stop_at
    assert [s[0] for s in seen] == list(range(1, stop_at + 1))
    assert [s[1] for s in seen] == [N * (g + 1) for g in range(1, stop_at + 1)]
    assert seen[0][2] == (N, 30) and seen[0][3] == (N, 2)
    np.testing.assert_array_equal([s[4] for s in seen], res.history["hv"])
    # the same key with and without callbacks: the same generations
    assert same(res, run(generations=stop_at))
    np.testing.assert_array_equal(res.history["hv"], base.history["hv"][:stop_at])


@settings(max_examples=4, deadline=None)
@given(split=st.integers(1, 5))
def test_continuing_from_a_state_is_the_uninterrupted_run(split):
    whole = run(generations=6)
    first = run(generations=split)
    rest = run(generations=6 - split, state=first.state)
    assert rest.generations == 6 and rest.n_evals == whole.n_evals
    np.testing.assert_array_equal(rest.history["generation"], np.arange(split + 1, 7))
    np.testing.assert_array_equal(rest.history["n_evals"], whole.history["n_evals"][split:])
    np.testing.assert_array_equal(np.asarray(rest.X), np.asarray(whole.X))
    np.testing.assert_array_equal(rest.history["hv"], whole.history["hv"][split:])


# ---------------------------------------------------------------- the host path


def test_host_evaluator_runs_the_same_generations_as_the_jitted_path(base):
    f = jax.jit(ZDT1.fn)
    calls, rows = [], []

    def host(X):  # numpy in, (F, metrics) out, like trgo_jax.sim's evaluators
        assert isinstance(X, np.ndarray)
        calls.append(X.shape)
        return np.asarray(f(X), np.float64), {"x0": X[:, 0].copy()}

    res = run(problem=host, n_var=30, callbacks=lambda info: rows.append(info.metrics["x0"]))
    assert calls == [(N, 30)] * (G + 1)  # the initial population, then one call per generation
    assert same(res, base)  # the same numbers in, the same selections out
    assert rows[0].shape == (N,)


def test_pure_numpy_objective_is_close_to_the_jitted_one(base):
    def zdt1_numpy(X):  # rounds differently from XLA (summation order), so only close
        X = np.asarray(X, np.float32)
        g = 1 + 9 * X[:, 1:].mean(1)
        return np.stack([X[:, 0], g * (1 - np.sqrt(X[:, 0] / g))], 1), {}

    res = run(problem=zdt1_numpy, n_var=30)
    assert abs(float(igd(res.F, FRONT)) - float(igd(base.F, FRONT))) < 0.02
    np.testing.assert_allclose(zdt1_numpy(np.asarray(res.X))[0], np.asarray(res.F), rtol=1e-5, atol=1e-6)


# ---------------------------------------------------------------- a user's algorithm, by name


@dataclasses.dataclass(frozen=True)
class HillConfig:
    sigma: float = 0.1
    generations: int = 1  # a schedule, as MOPSO's: minimize sets it when built by name


class HillState(NamedTuple):
    X: jax.Array
    F: jax.Array
    generation: jax.Array
    n_evals: jax.Array


@dataclasses.dataclass(frozen=True)
class Hill:
    """Gaussian steps, keep the N best by the sum of objectives: only the protocol matters."""

    config: HillConfig = HillConfig()

    def init(self, key, X, F):
        return HillState(X, F, jnp.int32(0), jnp.int32(X.shape[0]))

    def ask(self, key, s):
        return jnp.clip(s.X + self.config.sigma * jax.random.normal(key, s.X.shape), 0, 1), s

    def tell(self, s, X, F):
        XX, FF = jnp.concatenate([s.X, X]), jnp.concatenate([s.F, F])
        keep = jnp.argsort(FF.sum(1))[: s.X.shape[0]]
        return HillState(XX[keep], FF[keep], s.generation + 1, s.n_evals + X.shape[0])

    def population(self, s):
        return s.X, s.F


moea.register("test-hill", lambda **cfg: Hill(HillConfig(**cfg)), override=True)
SMALL = problems.zdt1(n_var=4)


def test_registry_names_get_and_errors():
    assert {"nsga2", "rmmeda", "mopso", "test-hill"} <= set(moea.names())
    assert moea.names() == tuple(sorted(moea.names()))
    assert moea.get("nsga2", eta_c=15.0) == nsga2(eta_c=15.0)
    assert moea.ALGORITHMS["nsga2"] is moea.nsga2 and "test-hill" in moea.ALGORITHMS
    with pytest.raises(ValueError, match=r"unknown algorithm 'nsga3'.*mopso, nsga2, rmmeda"):
        moea.get("nsga3")
    with pytest.raises(ValueError, match="already registered.*override=True"):
        moea.register("nsga2", nsga2)
    with pytest.raises(TypeError, match="factory"):
        moea.register("broken", 42)
    with pytest.raises(ValueError, match="name"):
        moea.register("", nsga2)
    moea.register("test-bad", lambda: object(), override=True)
    with pytest.raises(TypeError, match="lacks init, ask, tell, population"):
        moea.get("test-bad")
    with pytest.raises(TypeError, match="eta"):
        moea.get("nsga2", eta=1)
    # a class is a factory; an algorithm object registers as it is
    moea.register("test-hill-class", Hill, override=True)
    assert moea.get("test-hill-class") == Hill() and moea.get("test-hill-class", config=HillConfig(0.2)) != Hill()
    hill = Hill(HillConfig(sigma=0.3))
    moea.register("test-hill-03", hill, override=True)
    assert moea.get("test-hill-03") is hill
    with pytest.raises(TypeError, match="no configuration"):
        moea.get("test-hill-03", sigma=1.0)


def test_a_registered_algorithm_runs_by_name_over_a_batch_of_seeds():
    keys = jax.random.split(jax.random.key(3), 3)
    res = minimize(SMALL, "test-hill", key=keys, generations=5, pop_size=8, ref_point=REF)
    assert res.algorithm == Hill(HillConfig(generations=5))  # the run's length, as for MOPSO
    assert res.X.shape == (3, 8, 4) and res.F.shape == (3, 8, 2) and res.n_evals == 8 * 6
    assert res.history["hv"].shape == (3, 5) and res.history["generation"].shape == (5,)
    assert len(res.non_dominated()) == 3
    # seed i of the batch is the run with key i alone
    for i in range(3):
        one = minimize(SMALL, "test-hill", key=keys[i], generations=5, pop_size=8, ref_point=REF)
        np.testing.assert_array_equal(np.asarray(res.X[i]), np.asarray(one.X))
        np.testing.assert_array_equal(res.history["hv"][i], one.history["hv"])
    # a host evaluator sees the whole batch in one call per generation
    calls = []

    def host(X):
        F = np.asarray(SMALL.fn(X))  # raises for the tracer that evaluation="auto" probes with
        calls.append(X.shape)
        return F, {}

    res_host = minimize(host, "test-hill", key=keys, generations=5, pop_size=8, n_var=4, ref_point=REF)
    assert calls == [(24, 4)] * 6
    np.testing.assert_array_equal(np.asarray(res_host.X), np.asarray(res.X))


def test_given_X0_and_F0_legacy_keys_and_shared_X0_over_seeds():
    X0 = jax.random.uniform(jax.random.key(9), (8, 4))
    F0 = SMALL.fn(X0)
    calls = []

    def host(X):
        calls.append(X.shape)
        return np.asarray(SMALL.fn(X))

    res = minimize(host, Hill(), key=jax.random.PRNGKey(0), generations=2, X0=X0, F0=F0, evaluation="host")
    assert calls == [(8, 4)] * 2  # F0 given: X0 is not evaluated
    assert res.n_evals == 8 * 3 and res.algorithm == Hill()  # an object is used as it is
    # one X0 for every seed of a batch: the seeds differ from the first generation on
    res = minimize(SMALL, "test-hill", key=jax.random.split(jax.random.key(3), 3), generations=5, X0=X0,
                   ref_point=REF)
    assert res.X.shape == (3, 8, 4) and not np.array_equal(np.asarray(res.X[0]), np.asarray(res.X[1]))


def test_unhashable_problem_and_algorithm_objects_run():
    class Problem:  # __eq__ without __hash__: unhashable, so not a static argument as it is
        n_var = 4

        def __eq__(self, other):
            return self is other

        def __call__(self, X):
            return SMALL.fn(X)

    class Algorithm(Problem):
        init, ask, tell, population = Hill.init, Hill.ask, Hill.tell, Hill.population
        config = HillConfig()

    algo = Algorithm()
    res = minimize(Problem(), algo, key=jax.random.key(0), generations=2, pop_size=8)
    assert res.algorithm is algo and res.X.shape == (8, 4) and res.generations == 2


# ---------------------------------------------------------------- argument errors


@settings(max_examples=10, deadline=None)
@given(g=st.one_of(st.integers(max_value=0), st.floats(), st.booleans(), st.text(max_size=3), st.none()))
def test_generations_must_be_a_positive_int(g):
    with pytest.raises(ValueError, match="generations must be a positive int"):
        minimize(SMALL, "test-hill", key=jax.random.key(0), generations=g)


@pytest.mark.parametrize("kwargs, error, match", [
    ({"key": 0}, TypeError, "key must be a JAX PRNG key"),
    ({"key": np.zeros(3, np.uint32)}, TypeError, "key must be a JAX PRNG key"),
    ({"algorithm": "nsga3"}, ValueError, "unknown algorithm 'nsga3'"),
    ({"algorithm": object()}, TypeError, "lacks init, ask, tell, population"),
    ({"problem": "zdt1"}, TypeError, "problem_or_evaluator must be a callable"),
    ({"pop_size": 0}, ValueError, "pop_size must be a positive int"),
    ({"pop_size": 7, "X0": np.full((8, 4), 0.5)}, ValueError, "pop_size = 7 but X0 has 8 rows"),
    ({"X0": np.full((8, 5), 0.5)}, ValueError, "X0 has 5 columns but the problem has n_var = 4"),
    ({"X0": np.full((8,), 0.5)}, ValueError, r"X0 must have shape \(N, D\)"),
    ({"X0": np.full((8, 4), 1.5)}, ValueError, "unit box"),
    ({"X0": np.full((8, 4), 0.5), "F0": np.zeros((7, 2))}, ValueError, "F0 must have one row per row"),
    ({"problem": lambda X: X[:, :2]}, ValueError, "n_var"),
    ({"problem": lambda X: X[:, 0], "n_var": 4}, ValueError, r"must return F of shape \(8, M\)"),
    ({"evaluation": "gpu"}, ValueError, "evaluation must be one of auto, jit, host"),
    ({"callbacks": [print, 3]}, TypeError, r"callbacks\[1\] must be callable"),
    ({"ref_point": (1.1, 1.1, 1.1)}, ValueError, "ref_point must be 2 finite numbers"),
    ({"state": HillState(jnp.zeros((8, 4)), jnp.zeros((8, 2)), 0, 8), "pop_size": 8}, ValueError,
     "pop_size must be None when continuing"),
    ({"state": HillState(jnp.zeros((8, 4)), jnp.zeros((8, 2)), 0, 8), "pop_size": None,
      "key": jax.random.split(jax.random.key(0), 2)}, ValueError, "a batch of 2 keys continues a batch of 2 states"),
])
def test_bad_arguments_name_the_argument(kwargs, error, match):
    args = {"problem": SMALL, "algorithm": "test-hill", "key": jax.random.key(0), "pop_size": 8,
            "generations": 2, **kwargs}
    with pytest.raises(error, match=match):
        minimize(args.pop("problem"), args.pop("algorithm"), **args)


def test_package_exports_and_import_stays_light():
    assert trgo_jax.minimize is minimize and trgo_jax.moea.register is moea.register
    out = subprocess.run([sys.executable, "-c", "import sys, trgo_jax; print('jax' in sys.modules)"],
                         capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


@pytest.mark.parametrize("pure", [True, False])
def test_compile_generation_runs_minimizes_generations(pure):
    """A loop over compile_generation's programs (the study runner's) continues a state exactly as
    minimize does, for a pure function and around a host evaluation, over a batch of seeds."""
    from trgo_jax.moea.compiled import compile_generation

    keys = jax.random.split(jax.random.key(5), 2)
    host = lambda X: np.asarray(SMALL.fn(X))  # noqa: E731 - the host evaluator of both loops
    start = minimize(SMALL, "test-hill", key=keys, generations=1, pop_size=8)
    want = minimize(SMALL if pure else host, start.algorithm, key=keys, generations=3, state=start.state,
                    evaluation="jit" if pure else "host")
    state = start.state
    if pure:
        step = compile_generation(start.algorithm, state, keys, SMALL.fn)
        for g in (2, 3, 4):
            state, (_, X_new, F_new, _) = step(state, jax.vmap(lambda k: jax.random.fold_in(k, g))(keys))
    else:
        ask, tell = compile_generation(start.algorithm, state, keys)
        for g in (2, 3, 4):
            X_new, asked = ask(jax.vmap(lambda k: jax.random.fold_in(k, g))(keys), state)
            F_new = jnp.asarray(host(np.asarray(X_new).reshape(-1, 4)).reshape(2, 8, 2), X_new.dtype)
            state = tell(asked, X_new, F_new)
    assert X_new.shape == (2, 8, 4) and F_new.shape == (2, 8, 2)
    for a, b in zip(jax.tree.leaves(state), jax.tree.leaves(want.state)):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
