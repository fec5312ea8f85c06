"""EvaluationPool on C MuJoCo (trgo_jax.sim.pool, trgo_jax.sim.native.stack_native): concurrent
callers' rows in shared rollouts, a model per row, and the sweep's concurrent native path. Real
physics, short episodes."""

import threading

import jax
import numpy as np
import pytest

from trgo_jax import sim
from trgo_jax.robots import hexapod
from trgo_jax.sim.pool import EvaluationPool

from test_pool import FEET, call_together, tiny_config


def test_native_calls_of_many_threads_are_one_rollout_with_the_numbers_of_each_alone():
    """C MuJoCo in a pool: concurrent callers on two terrains share rollouts, a model per row,
    and each caller gets exactly what its own evaluator gives it alone (rows are independent)."""
    evs = {t: sim.make_evaluator(t, backend="native", episode_s=0.2) for t in ("E1", "E2")}
    pool = EvaluationPool(evs)
    assert pool.native and pool.max_batch > 10_000
    X = np.asarray(hexapod.sample(jax.random.PRNGKey(5), 11))
    calls = [("E1", X[:4]), ("E2", X[4:9]), ("E1", X[9:])]
    results = call_together(pool, calls, names=["u0", "u1", "u2"], timeout=300)
    # a batch starts whenever the physics is idle: the first caller's alone, or all three
    assert 1 <= pool.batches <= 3 and pool.rows == 11 and pool.padded_rows == 11
    for (name, x), (F, m) in zip(calls, results):
        F0, m0 = evs[name](x)
        np.testing.assert_array_equal(F, F0)
        assert set(m) == set(m0) and all(np.array_equal(m[k], m0[k]) for k in m0)
    with pytest.raises(ValueError, match="one backend, mjx or native"):
        EvaluationPool({"E1": evs["E1"], "E2": sim.make_evaluator("E2", backend="mjx", episode_s=0.05,
                                                                  physics=FEET)})


def test_a_busy_thread_holds_back_no_native_batch():
    """On C MuJoCo a registered thread that is not simulating (compiling, say) does not hold back
    another's call, as it does on mjx, where one program waits for every thread."""
    ev = sim.make_evaluator("E1", backend="native", episode_s=0.1)
    pool = EvaluationPool({"E1": ev})
    X = np.asarray(hexapod.sample(jax.random.PRNGKey(6), 3))
    busy, done = threading.Event(), threading.Event()

    def other():
        with pool.worker():
            busy.set()
            done.wait(timeout=30)  # were the call held back, it would return only after this

    t = threading.Thread(target=other)
    t.start()
    busy.wait(timeout=60)
    with pool.worker():
        F, _ = pool.evaluator("E1")(X)
    assert t.is_alive()  # the call returned while the other thread still worked
    done.set()
    t.join(timeout=60)
    np.testing.assert_array_equal(F, ev(X)[0])
    assert pool.batches == 1 and pool.rows == 3


def test_sweep_on_native_runs_units_concurrently_with_the_numbers_of_one_after_another(tmp_path):
    """On C MuJoCo the sweep runs the units of a phase in threads whose simulations are pooled
    (two terrains and a Tr-GO unit here); every cell equals, array for array, the same config
    run with --sequential."""
    import yaml

    from trgo_jax import cli

    cfg_path = tiny_config(tmp_path, "nat", seeds=[0], strategies=["random", "platdata", "trgo"])
    raw = yaml.safe_load(cfg_path.read_text())
    raw.update(backend="native", targets=["E1", "E2"], simulation={"episode_s": 0.5},
               transfer={"solver": "es", "dim": 2, "solver_options": {"population_size": 2, "generations": 1}})
    cfg_path.write_text(yaml.safe_dump(raw))
    base = ["--config", str(cfg_path), "--no-progress"]
    assert cli.sweep(base + ["--out", str(tmp_path / "pooled")]) == 0
    assert cli.sweep(base + ["--out", str(tmp_path / "one_by_one"), "--sequential"]) == 0
    cells = sorted(p.name for p in (tmp_path / "pooled" / "cells").glob("*.npz"))
    assert len(cells) == 2 * 3
    for name in cells:
        with np.load(tmp_path / "pooled" / "cells" / name) as a, np.load(tmp_path / "one_by_one" / "cells" / name) as b:
            for k in a.files:
                if k != "info" and k != "hist_wall_s":
                    np.testing.assert_array_equal(a[k], b[k], err_msg=f"{name}: {k}")
