"""EvaluationPool: concurrent callers' simulations batched across terrains (trgo_jax.sim.pool),
and the sweep's concurrent mjx path built on it. Real MJX physics on CPU, short episodes."""

import dataclasses
import threading

import jax
import numpy as np
import pytest
from hypothesis import given, strategies as st

from trgo_jax import sim
from trgo_jax.robots import hexapod
from trgo_jax.sim import mjx_jax, warp
from trgo_jax.sim.pool import EvaluationPool, bucket, default_max_batch

EPISODE = 0.05


@given(st.integers(1, 100_000), st.sampled_from([1, 8, 64, 256]), st.sampled_from([1, 2, 4, 8]))
def test_bucket_bounds(n, minimum, multiple):
    b = bucket(n, minimum, multiple)
    assert b >= max(n, minimum) and b % multiple == 0
    assert b <= 1.25 * max(n, minimum) + multiple  # quarter-octave steps: at most 25 % padding


def test_bucket_few_shapes():
    assert len({bucket(n) for n in range(1, 20_000)}) <= 4 * 9  # about four sizes per octave


# Pool plumbing on the feet-only model: MJX-JAX compiles the whole-body one several times slower on a
# CPU (its physics is checked in tests/test_contact.py)
FEET = {"contact": "feet"}


@pytest.fixture(scope="module")
def evaluators():
    return {t: sim.make_evaluator(t, backend="mjx", episode_s=EPISODE, physics=FEET) for t in ("E1", "E2")}


def call_together(pool, calls, names=None, timeout=600):
    """``pool.evaluator(terrain)(X)`` for each (terrain, X) of ``calls``, each in a registered
    worker thread (named ``names[i]`` where given), all released at once; their results."""
    results = [None] * len(calls)
    start = threading.Barrier(len(calls))

    def work(i, name, x):
        with pool.worker():
            start.wait()
            results[i] = pool.evaluator(name)(x)

    threads = [threading.Thread(target=work, args=(i, *c), name=names[i] if names else None)
               for i, c in enumerate(calls)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=timeout)
    return results


def test_concurrent_calls_are_one_batch_and_match_direct_evaluation(evaluators):
    pool = EvaluationPool(evaluators)  # 64-row programs, as the sweep test below compiles
    # the cap of one program follows the physics: MJX-JAX's here, a smaller one on MuJoCo Warp
    assert pool.max_batch == default_max_batch("jax") == mjx_jax.JAX_MAX_BATCH
    assert default_max_batch("warp") == warp.WARP_MAX_BATCH < pool.max_batch
    X = np.asarray(hexapod.sample(jax.random.PRNGKey(3), 16, mode="tripod"))
    calls = [("E1", X[:5]), ("E2", X[5:12]), ("E1", X[12:15])]
    results = call_together(pool, calls)
    assert pool.batches == 1 and pool.rows == 15 and pool.padded_rows == 2 * 64
    # the same rows simulated directly, one terrain at a time (8 rows a call)
    e1 = np.concatenate([X[:5], X[12:15]])
    direct = {"E1": evaluators["E1"](e1)[0], "E2": evaluators["E2"](np.concatenate([X[5:12], X[:1]]))[0]}
    np.testing.assert_allclose(results[0][0], direct["E1"][:5], atol=1e-5)
    np.testing.assert_allclose(results[2][0], direct["E1"][5:8], atol=1e-5)
    np.testing.assert_allclose(results[1][0], direct["E2"][:7], atol=1e-5)
    for F, m in results:
        assert F.shape[1] == 2 and np.all(np.isfinite(F)) and set(m) >= {"fell", "reversed", "success"}
        assert all(v.shape == (F.shape[0],) for v in m.values())


def test_map_from_a_worker_releases_it_and_batches_the_children(evaluators):
    pool = EvaluationPool(evaluators)  # 64-row programs, as the sweep test below compiles
    X = np.asarray(hexapod.sample(jax.random.PRNGKey(5), 6, mode="tripod"))
    parts = [("E1", X[:2]), ("E2", X[2:4]), ("E1", X[4:])]
    with pool.worker():  # e.g. a sweep unit whose seeds start in parallel
        out = pool.map(lambda c: pool.evaluator(c[0])(c[1])[0], parts, ["u/0", "u/1", "u/2"])
    assert pool.batches == 1 and pool.rows == 6  # the waiting parent did not hold the batch back
    np.testing.assert_allclose(np.concatenate([out[0], out[2]]), evaluators["E1"](
        np.concatenate([X[:2], X[4:], X[:4]]))[0][:4], atol=1e-5)
    with pytest.raises(ZeroDivisionError):
        pool.map(lambda c: 1 / 0, [1], ["bad"])


def test_lone_caller_and_bad_input(evaluators):
    pool = EvaluationPool(evaluators)  # 64-row programs, as the sweep test below compiles
    X = np.asarray(hexapod.sample(jax.random.PRNGKey(4), 8, mode="tripod"))
    F, _ = pool.evaluator("E2")(X)  # not registered as a worker: a batch of its own
    np.testing.assert_allclose(F, evaluators["E2"](X)[0], atol=1e-5)
    # alone, it waited for its own share plus the (uncharged) compilation of the program: what it
    # waited beyond its charge covers at least the compilation
    assert pool.compile_seconds > 0.0 and pool.excess_s() >= pool.compile_seconds
    # the first run of a shape is kept apart (Warp compiles its kernels there): no steady rate yet
    assert pool.first_run_rows == pool.padded_rows == 64 and pool.steady_steps_per_s() == 0.0
    assert 0.0 < pool.first_run_seconds <= pool.sim_seconds
    F2, _ = pool.evaluator("E2")(X)  # the same program again: a steady batch
    np.testing.assert_array_equal(F2, F)
    assert pool.first_run_rows == 64 and pool.padded_rows == 128 and pool.steady_steps_per_s() > 0.0
    with pytest.raises(KeyError, match="not in this pool"):
        pool.evaluator("E3")
    with pytest.raises(ValueError, match="unit box"):
        pool.evaluator("E1")(X * 2.0)
    with pytest.raises(ValueError, match=r"one backend, mjx or native; got \['mjx', 'native'\]"):
        EvaluationPool({"E0": sim.make_evaluator("E0", backend="native", episode_s=EPISODE), "E2": evaluators["E2"]})


def _out_of_memory_first(stacked, fails: int, message: str):
    """The pool's program, failing its first ``fails`` runs with ``message`` (an injected fault:
    a real device that runs out of memory cannot be had on the CPU); the rest runs as it is."""
    left = [fails]

    def compile(X, idx):
        exe, spent = stacked.compile(X, idx)

        def run(X, idx):
            if left[0] > 0:
                left[0] -= 1
                raise RuntimeError(message)
            return exe(X, idx)

        return run, spent

    return dataclasses.replace(stacked, compile=compile)


def test_a_batch_out_of_memory_runs_again_smaller_and_other_errors_pass(evaluators):
    X = np.asarray(hexapod.sample(jax.random.PRNGKey(4), 8, mode="tripod"))
    want, _ = EvaluationPool(evaluators, max_batch=512).evaluator("E1")(X)  # the same 64-row program
    pool = EvaluationPool(evaluators, max_batch=512)
    pool._fn = _out_of_memory_first(pool._fn, 2, "FFI callback error: RuntimeError: Failed to allocate 1981808640 bytes")
    with pytest.warns(RuntimeWarning, match="ran out of device memory"):
        F, _ = pool.evaluator("E1")(X)
    np.testing.assert_array_equal(F, want)  # the same rows once it fits
    assert pool.shrunk == [(512, 256), (256, 128)] and pool.max_batch == 128
    assert pool.batches == 1 and pool.padded_rows == 64  # the failed attempts are not counted
    # at the floor (min_rows a terrain) an out-of-memory is raised, as is any other error at once
    pool = EvaluationPool(evaluators, max_batch=64)
    pool._fn = _out_of_memory_first(pool._fn, 1, "RESOURCE_EXHAUSTED: Out of memory while trying to allocate")
    with pytest.raises(RuntimeError, match="RESOURCE_EXHAUSTED"):
        pool.evaluator("E1")(X)
    pool = EvaluationPool(evaluators, max_batch=512)
    pool._fn = _out_of_memory_first(pool._fn, 1, "unit box violated")
    with pytest.raises(RuntimeError, match="unit box violated"):
        pool.evaluator("E1")(X)
    assert pool.shrunk == [] and pool.max_batch == 512


def tiny_config(tmp_path, name: str, seeds: list[int], strategies: list[str]):
    """A sweep config of toy sizes on mjx (E0 -> E1, NSGA-II, 2 generations of 8), written to a file."""
    path = tmp_path / f"{name}.yaml"
    path.write_text(f"""
name: {name}
seeds: {seeds}
backend: mjx
sampling: tripod
simulation: {{episode_s: {EPISODE}, physics: {{contact: feet}}}}
source: {{terrain: E0, algorithm: same, pop_size: 8, generations: 2, pop_s: 4}}
targets: [E1]
algorithms: [nsga2]
strategies: [{", ".join(strategies)}]
pop_size: 8
generations: 2
benchmark_generation: 1
checkpoint_every: 1
hv_ref: {{default: [25.0, 10.0]}}
""")
    return path


def test_sweep_concurrent_mjx_path(tmp_path, evaluators):
    """The sweep on mjx runs units concurrently through the pool; the final populations'
    objectives are those of their gaits simulated directly, and every simulation is counted."""
    from trgo_jax import cli

    cfg_path = tiny_config(tmp_path, "tiny", seeds=[0], strategies=["random", "platdata"])
    out = tmp_path / "run"
    assert cli.sweep(["--config", str(cfg_path), "--out", str(out), "--no-progress"]) == 0
    for t in ("E1",):
        for s in ("random", "platdata"):
            with np.load(out / "cells" / f"{t}__nsga2__{s}__s0.npz") as z:
                X, F, evals = z["X"], z["F"], z["hist_evals"]
            assert X.shape == (8, 54) and evals[-1] == evals[0] + 2 * 8
            np.testing.assert_allclose(F, evaluators[t](X)[0], atol=1e-4)


def test_sweep_grows_by_seeds_with_the_same_numbers(tmp_path):
    """--seeds runs some of the config's seeds into a folder that keeps the others: seed 1 run
    alone, then seed 0 beside it, gives the cells of both seeds run as one batched unit (the
    keys depend on a cell's identity, not on the seeds batched beside it); bad --seeds are refused
    before anything runs."""
    from trgo_jax import cli

    cfg_path = tiny_config(tmp_path, "two", seeds=[0, 1], strategies=["platdata"])
    apart, together = tmp_path / "apart", tmp_path / "together"
    base = ["--config", str(cfg_path), "--no-progress"]
    for bad in ("2", "0,0", "x", "0,2"):
        assert cli.sweep(base + ["--out", str(apart), "--seeds", bad]) == 2
    assert cli.sweep(base + ["--out", str(apart), "--seeds", "0", "--fresh"]) == 2
    assert not (apart / "cells").exists() or not any((apart / "cells").iterdir())
    assert cli.sweep(base + ["--out", str(apart), "--seeds", "1"]) == 0
    assert sorted(p.name for p in (apart / "cells").glob("*.npz")) == ["E1__nsga2__platdata__s1.npz"]
    assert cli.sweep(base + ["--out", str(apart), "--seeds", "0"]) == 0
    assert cli.sweep(base + ["--out", str(together)]) == 0
    for s in (0, 1):
        name = f"E1__nsga2__platdata__s{s}.npz"
        with np.load(apart / "cells" / name) as a, np.load(together / "cells" / name) as b:
            for k in ("X", "F", "hist_evals"):
                np.testing.assert_array_equal(a[k], b[k], err_msg=f"{name}: {k}")
    assert "2 of 2 target cells finished" in (apart / "report.md").read_text()
