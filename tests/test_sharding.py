"""Sharded runs equal unsharded ones on 4 forced host devices, and trgo_jax.parallel.

The device count is fixed before JAX starts, so the checks run in subprocesses: with 4 forced
host devices, one runs the algorithm checks; with ``-m slow``, one more runs the mjx check beside
one with a single device that evaluates its reference.

- populations of NSGA-II, MOPSO and RM-MEDA sharded along the population axis: bit-identical;
- 4 seeds of NSGA-II vmapped, sharded along the seed axis, and seed x population on a 2 x 2
  mesh: bit-identical;
- the mjx evaluator, 8 gaits split 2 a device, against one device evaluating all 8: equal to a
  relative 1e-5. Not bit-identical: XLA compiles the 4-device program separately, and the
  rollout's arithmetic rounds a few ulps apart (measured: 2.4e-6 on f1 ~ 2.4 for 0.2 s episodes;
  most likely fusion choices, as CPU XLA turns some a * b + c into fused multiply-adds). A
  shard_map of the unchanged per-device program, 2 gaits a device against 2 on one device, also
  differed by a few ulps. Expected to fail until sim/mjx_jax.py replicates its model over
  the devices (it is on device 0 only, and a sharded batch cannot meet it).
"""

import os
import socket
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from trgo_jax import parallel

# MJX on XLA-CPU can hang at large batch (docs/parallel.md): 2 gaits a device here, and timeouts
SCHEDULER = "--xla_cpu_enable_concurrency_optimized_scheduler=false"
TIMEOUT_S = 300

GAITS = "X = hexapod.sample(jax.random.PRNGKey(4), 8)"

FOUR = textwrap.dedent("""
    import sys, jax, numpy as np
    from trgo_jax import parallel, problems
    from trgo_jax.moea import driver, mopso, nsga2, rmmeda
    assert len(jax.devices()) == 4, jax.devices()
    same = lambda a, b: all(np.array_equal(np.asarray(x), np.asarray(y))
                            for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b)))
    prob = problems.zdt1(n_var=30)
    X0 = jax.random.uniform(jax.random.PRNGKey(0), (64, 30))
    F0 = prob(X0)
    pop = parallel.mesh()
    for make in [{"nsga2": nsga2, "mopso": mopso, "rmmeda": rmmeda}[a] for a in sys.argv[1].split(",")]:
        algo = make()
        run = jax.jit(lambda k, X, F: algo.population(driver.run(algo, k, prob, X, F, 10)[0]))
        key = jax.random.PRNGKey(1)
        print("=", make.__name__, same(run(key, X0, F0), run(key, *parallel.shard((X0, F0), pop, "pop"))))

    algo = nsga2()
    keys = jax.random.split(jax.random.PRNGKey(2), 4)
    XS = jax.random.uniform(jax.random.PRNGKey(3), (4, 32, 30))
    runs = jax.jit(jax.vmap(lambda k, X: algo.population(driver.run(algo, k, prob, X, prob(X), 10)[0])))
    ref = runs(keys, XS)
    if sys.argv[2] == "seeds":
        print("=", "seeds", same(ref, runs(*parallel.shard((keys, XS), parallel.mesh(axes=("seed",)), "seed"))))
    else:
        grid = parallel.mesh((2, 2), ("seed", "pop"))
        print("=", "seeds_x_pop", same(ref, runs(parallel.shard(keys, grid, "seed"),
                                            parallel.shard(XS, grid, "seed", "pop"))))
    sys.stdout.flush()
""")

# the mjx part of the 4-device checks, in a process of its own so that it runs beside FOUR
FOUR_MJX = textwrap.dedent("""
    import sys, jax, numpy as np
    from trgo_jax import sim
    from trgo_jax.robots import hexapod
    assert len(jax.devices()) == 4, jax.devices()
    ev = sim.make_evaluator("E1", backend="mjx", episode_s=0.2, physics={"contact": "feet"})
    GAITS
    try:
        F, m = ev(X)  # padded and sharded over the 4 devices by the backend
    except ValueError as e:
        print("=", "mjx_error", str(e).replace(" ", "_")[:300])
    else:
        np.savez(sys.argv[1], F=F, **m)
        print("=", "mjx_saved")
""").replace("GAITS", GAITS)

ONE = textwrap.dedent("""
    import sys, jax, numpy as np
    from trgo_jax import sim
    from trgo_jax.robots import hexapod
    assert len(jax.devices()) == 1, jax.devices()
    ev = sim.make_evaluator("E1", backend="mjx", episode_s=0.2, physics={"contact": "feet"})
    GAITS
    F, m = ev(X)
    np.savez(sys.argv[1], F=F, **m)
""").replace("GAITS", GAITS)


def _env(xla_flags):
    return dict(os.environ, XLA_FLAGS=xla_flags, JAX_PLATFORMS="cpu")


def _finish(proc):
    try:
        out, err = proc.communicate(timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail(f"subprocess hung (> {TIMEOUT_S} s); stderr tail:\n{err[-2000:]}")
    assert proc.returncode == 0, err[-3000:]
    # "= ..." lines only: mujoco.mjx prints its optional-import notes on stdout
    return [w for line in out.splitlines() if line.startswith("= ") for w in line.split()[1:]]


KW = dict(stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
FOUR_ENV = f"--xla_force_host_platform_device_count=4 {SCHEDULER}"


def test_sharded_and_unsharded_algorithm_runs_give_bit_identical_populations():
    four = subprocess.Popen([sys.executable, "-c", FOUR, "nsga2,mopso", "seeds"], env=_env(FOUR_ENV), **KW)
    assert _finish(four) == ["nsga2", "True", "mopso", "True", "seeds", "True"]


@pytest.fixture(scope="module")
def mjx_results(tmp_path_factory):
    root = tmp_path_factory.mktemp("sharding")
    four_mjx = subprocess.Popen([sys.executable, "-c", FOUR_MJX, str(root / "four.npz")], env=_env(FOUR_ENV), **KW)
    one = subprocess.Popen([sys.executable, "-c", ONE, str(root / "one.npz")], env=_env(SCHEDULER), **KW)
    out = _finish(four_mjx)
    _finish(one)
    return out, root


@pytest.mark.slow
def test_rmmeda_and_a_seeds_by_population_grid_are_bit_identical_sharded():
    """The rest of the 4-device checks (a minute more on 2 cores: run with -m slow)."""
    env = _env(f"--xla_force_host_platform_device_count=4 {SCHEDULER}")
    proc = subprocess.Popen([sys.executable, "-c", FOUR, "rmmeda", "grid"], env=env, **KW)
    assert _finish(proc) == ["rmmeda", "True", "seeds_x_pop", "True"]


@pytest.mark.slow  # two MJX compilations of their own, about two minutes on 2 cores: run with -m slow
def test_mjx_objectives_on_4_devices_equal_one_device(mjx_results):
    out, root = mjx_results
    assert out == ["mjx_saved"], out
    four, one = np.load(root / "four.npz"), np.load(root / "one.npz")
    assert sorted(four.files) == sorted(one.files)
    assert not np.array_equal(one["F"][0], one["F"][1])  # distinct gaits, not a degenerate batch
    for k in one.files:
        if one[k].dtype == bool:
            assert np.array_equal(four[k], one[k]), k
        else:
            np.testing.assert_allclose(four[k], one[k], rtol=1e-5, atol=1e-6, err_msg=k)


def test_tree_dot_and_tree_sum_match_a_float64_sum():
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(2, 37, 5)).astype(np.float32)
    exact = (a.astype(np.float64) * b).sum(0)
    np.testing.assert_allclose(np.asarray(parallel.tree_dot(a, b)), exact, rtol=0, atol=1e-5)
    np.testing.assert_allclose(np.asarray(parallel.tree_sum(a)), a.astype(np.float64).sum(0),
                               rtol=0, atol=1e-5)


def test_shard_refuses_an_axis_that_does_not_divide_and_pad_rows_fixes_it():
    m = parallel.mesh()
    if m.size > 1:
        with pytest.raises(ValueError, match="does not divide"):
            parallel.shard(np.zeros((m.size + 1, 2), np.float32), m, "pop")
    Xp, n = parallel.pad_rows(np.arange(10.0).reshape(5, 2), 4)
    assert n == 5 and Xp.shape == (8, 2) and (Xp[5:] == Xp[4]).all()
    with pytest.raises(ValueError, match="local devices"):
        parallel.mesh((m.size + 1,))


@pytest.mark.parametrize("env, launched", [
    ({}, False),
    ({"SLURM_NTASKS": "4", "SLURM_PROCID": "0"}, False),  # a batch script before srun
    ({"SLURM_STEP_NUM_TASKS": "4"}, True),
    ({"SLURM_STEP_NUM_TASKS": "1"}, False),
    ({"OMPI_COMM_WORLD_SIZE": "2"}, True),
    ({"JAX_COORDINATOR_ADDRESS": "10.0.0.1:1234"}, True),
    ({"TRGO_DISTRIBUTED": "1"}, True),
    ({"TRGO_DISTRIBUTED": "0", "SLURM_STEP_NUM_TASKS": "4"}, False),
])
def test_cluster_launch_detection(env, launched):
    assert parallel._launched_as_several(env) is launched


def test_initialize_distributed_is_a_no_op_on_one_machine_and_starts_one_process_when_asked():
    clean = {k: v for k, v in _env(SCHEDULER).items()
             if not k.startswith(("SLURM_", "OMPI_", "JAX_COORDINATOR", "TRGO_DISTRIBUTED"))}
    code = ("from trgo_jax import parallel; import jax; "
            "print(parallel.initialize_distributed(), jax.process_count())")
    run = lambda env: subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                                     text=True, timeout=60)
    out = run(clean)
    assert out.stdout.split() == ["False", "1"], out.stderr[-2000:]
    with socket.socket() as sock:  # a free port for the coordinator
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    out = run(dict(clean, TRGO_DISTRIBUTED="1", JAX_COORDINATOR_ADDRESS=f"127.0.0.1:{port}",
                   JAX_NUM_PROCESSES="1", JAX_PROCESS_ID="0"))
    assert out.stdout.split() == ["True", "1"], out.stderr[-2000:]
