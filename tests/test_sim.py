"""Both backends on the real model: walking, standing, parity, terrain placement, no recompiles.

The parity and plumbing checks run the model with only the feet in contact (``FEET``): MJX-JAX
compiles and steps the whole-body model several times slower on a CPU, and its whole-body
physics is checked against C MuJoCo in ``tests/test_contact.py``."""

import dataclasses
from pathlib import Path

import jax
import numpy as np
import pytest
from scipy.stats import spearmanr

from trgo_jax import objectives, terrain_config, terrains
from trgo_jax.robots import hexapod
from trgo_jax.sim import make_evaluator, mjx_jax, mjx_rollout

# Documented minimum: the tripod template walks at least this far along +x in 5 s on E0.
TRIPOD_MIN_DISPLACEMENT = 0.8  # m (measured: about 1.16 m in both backends)
N_RANK = 24
FEET = {"contact": "feet"}


def _bump_terrain(leg: int) -> terrains.Terrain:
    """Flat ground with one 4 cm plateau under the given foot of the initial posture."""
    flat = terrains.load("E0")
    m = hexapod.build_model(flat)
    import mujoco

    d = hexapod.initial_data(m)
    fx, fy = d.geom_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"leg{leg}_foot")][:2]
    g = flat.heights.shape[0]
    xs = np.linspace(-flat.half_size, flat.half_size, g)
    h = np.zeros((g, g), np.float32)
    h[np.ix_(np.abs(xs - fy) < 0.08, np.abs(xs - fx) < 0.08)] = 0.04
    return dataclasses.replace(flat, name=f"bump{leg}", heights=h)


@pytest.fixture(scope="module")
def random_gaits():
    return np.concatenate([hexapod.tripod()[None], hexapod.sample(jax.random.PRNGKey(42), N_RANK - 1)])


@pytest.fixture(scope="module")
def trajectories(random_gaits):
    """5 s trajectories of (tripod, standing, two random gaits) on E0, E1 and the two bump
    terrains with both backends (one MJX compilation), their metrics, and the MJX compile
    counts while switching terrain."""
    X = np.stack([hexapod.tripod(), hexapod.standing(), random_gaits[1], random_gaits[2]])
    out, sizes = {}, []
    for name in ("E0", "E1", "bump1", "bump2"):
        ter = _bump_terrain(int(name[-1])) if name.startswith("bump") else terrains.load(name)
        for b in ("native", "mjx"):
            ev = make_evaluator(ter, backend=b, episode_s=5.0, physics=FEET)
            m = ev_metrics(ev)(ev.simulator.sensors(X).astype(np.float32))
            tr = ev.trajectory(X)
            out[name, b] = tr, {"f1": np.asarray(m.f1), "f2": np.asarray(m.f2),
                                **{k: np.asarray(v) for k, v in m.metrics.items()}}
            if b == "mjx":
                sizes.append(mjx_rollout.rollout_sensors_jit._cache_size())
    return out, sizes


@pytest.mark.parametrize("backend", ["native", "mjx"])
def test_tripod_walks_forward_and_standing_stands(trajectories, backend):
    traj, m = trajectories[0]["E0", backend]
    assert m["wv"][0] > 0 and not m["fell"][0] and not m["reversed"][0]
    assert m["dx"][0] >= TRIPOD_MIN_DISPLACEMENT
    assert abs(m["dy"][0]) < 0.2 * m["dx"][0]
    assert m["success"][0]
    assert m["f1"][0] < 2.0
    # Zero amplitudes: no drift, no fall, level torso at standing height.
    assert not m["fell"][1]
    drift = np.linalg.norm(traj["pos"][1, -1, :2] - traj["pos"][1, 0, :2])
    assert drift < 0.005
    roll, pitch = objectives.roll_pitch(traj["quat"][1])
    assert np.abs(np.asarray(roll)).max() < 0.02 and np.abs(np.asarray(pitch)).max() < 0.02
    assert 0.10 < traj["pos"][1, -1, 2] < 0.14
    # Not walking forward is a failed walk on f1 (penalty), but its stability is real.
    assert m["f1"][1] == objectives.DEFAULT_PENALTY and m["f2"][1] < 0.1


def test_backends_agree_on_the_5s_tripod_walk(trajectories):
    a, b = trajectories[0]["E0", "native"][1], trajectories[0]["E0", "mjx"][1]
    assert a["dx"][0] == pytest.approx(b["dx"][0], rel=0.05)


@pytest.mark.parametrize("terrain", ["E0", "E1"])
def test_short_horizon_trajectory_parity(trajectories, terrain):
    """Over the first 0.5 s (50 samples) the torso trajectories of the two backends agree."""
    a, b = trajectories[0][terrain, "native"][0], trajectories[0][terrain, "mjx"][0]
    pos_err = np.abs(a["pos"][:, :50] - b["pos"][:, :50]).max()
    quat_err = np.abs(a["quat"][:, :50] - b["quat"][:, :50]).max()
    assert pos_err < 0.01, pos_err  # metres
    assert quat_err < 0.02, quat_err


def test_switching_terrain_does_not_recompile(trajectories):
    _, sizes = trajectories
    assert sizes[0] >= 1
    assert sizes == [sizes[0]] * len(sizes), sizes


@pytest.mark.parametrize("backend", ["native", "mjx"])
def test_heightfield_orientation_with_an_asymmetric_bump(trajectories, backend):
    """A bump under the left front foot raises the left side and the front: roll > 0 (left up)
    and pitch < 0 (nose up); under the right front foot the roll flips. Standing gait, t = 1 s."""
    out, _ = trajectories
    r1, p1 = (float(v) for v in objectives.roll_pitch(out["bump1", backend][0]["quat"][1, 100]))
    r2, p2 = (float(v) for v in objectives.roll_pitch(out["bump2", backend][0]["quat"][1, 100]))
    assert r1 > 0.01 and p1 < -0.005, (r1, p1)
    assert r2 < -0.01 and p2 < -0.005, (r2, p2)
    assert r1 == pytest.approx(-r2, rel=0.2)


@pytest.fixture(scope="module")
def ranked(random_gaits):
    out = {}
    for ter in ("E0", "E1"):
        for b in ("native", "mjx"):
            out[ter, b] = make_evaluator(ter, backend=b, episode_s=1.0, physics=FEET)(random_gaits)
    return out


@pytest.mark.parametrize("terrain", ["E0", "E1"])
def test_backends_rank_objectives_alike(ranked, terrain):
    (Fa, _), (Fb, _) = ranked[terrain, "native"], ranked[terrain, "mjx"]
    for k in range(2):
        rho = spearmanr(Fa[:, k], Fb[:, k]).statistic
        assert rho >= 0.9, (terrain, k, rho)
    for F in (Fa, Fb):
        assert F.shape == (N_RANK, 2) and np.all(np.isfinite(F))


def test_the_native_backend_loads_neither_mjx_nor_warp():
    """C MuJoCo's backend, imported and run in a fresh interpreter, leaves MJX and MuJoCo Warp
    unloaded (importing them takes most of a minute where warp-lang is installed)."""
    import subprocess
    import sys

    code = ("import sys, numpy as np; import trgo_jax.sim.native; "
            "loaded = lambda: sorted(m for m in ('mujoco.mjx', 'warp') if m in sys.modules); "
            "print(loaded()); from trgo_jax.sim import make_evaluator; "
            "make_evaluator('E0', backend='native', episode_s=0.02)(np.full((1, 54), 0.5)); print(loaded())")
    root = Path(__file__).resolve().parents[1]  # `python -c` imports this checkout's trgo_jax
    out = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True, timeout=300,
                         check=True)
    assert out.stdout.split() == ["[]", "[]"], out.stdout + out.stderr


def test_bad_decision_vectors_get_clear_errors():
    ev = make_evaluator("E0", backend="native", episode_s=0.1)
    with pytest.raises(ValueError, match=r"shape \(N, 54\)"):
        ev(np.zeros((3, 50)))
    with pytest.raises(ValueError, match="unit box"):
        ev(np.full((2, 54), 1.5))
    edge = np.full((2, 54), 0.5)
    edge[0, 3], edge[1, 9] = 1.0 + 1e-7, -1e-7  # round-off at the box's faces is clipped, not refused
    F_edge, _ = ev(edge)
    clipped = np.clip(edge, 0.0, 1.0)
    np.testing.assert_array_equal(F_edge, ev(clipped)[0])
    far = np.full((2, 54), 0.5)
    far[1, 5] = 1.0 + 1e-4
    with pytest.raises(ValueError, match=r"unit box .*X\[1, 5\] = 1.0001"):
        ev(far)
    bad = np.full((2, 54), 0.5)
    bad[1, 7] = np.nan
    with pytest.raises(ValueError, match=r"finite; X\[1, 7\]"):
        ev(bad)
    with pytest.raises(ValueError, match="backend"):
        make_evaluator("E0", backend="cuda")
    with pytest.raises(terrain_config.TerrainConfigError, match="unknown terrain 'E9'"):
        make_evaluator("E9", backend="native")
    with pytest.raises(ValueError, match=r"episode_s must be at least 0.02 seconds .*got 0.005"):
        make_evaluator("E0", backend="native", episode_s=0.005)
    assert ev.n_evals == 4  # the two edge batches; refused ones are not counted


def test_non_finite_physics_marks_only_that_individual_fallen():
    """A blown-up simulation (non-finite state) is a fall with penalty objectives; the rest of the
    batch is untouched. Real rollout samples with one individual's samples corrupted."""
    ev = make_evaluator("E0", backend="native", episode_s=0.5)
    X = np.stack([hexapod.tripod(), hexapod.tripod(), hexapod.standing()])
    s = ev.simulator.sensors(X).astype(np.float32)
    F_ok, _ = ev(X)
    s[1, 20:, 0] = np.nan
    s[1, 30:, 5] = np.inf
    m = ev_metrics(ev)(s)
    f1, f2, fell = (np.asarray(v) for v in (m.f1, m.f2, m.fell))
    np.testing.assert_array_equal(fell, [False, True, False])
    assert f1[1] == f2[1] == objectives.DEFAULT_PENALTY
    np.testing.assert_allclose(np.stack([f1, f2], 1)[[0, 2]], F_ok[[0, 2]], rtol=1e-5)
    for v in [m.F, *m.metrics.values()]:
        assert np.all(np.isfinite(np.asarray(v, np.float64)))


def ev_metrics(ev):
    """Sensor samples ``(N, S, n_sensor)`` -> Evaluation, as the evaluator computes them."""
    from trgo_jax.sim.episode import samples_to_metrics
    import jax.numpy as jnp

    p0 = jnp.asarray(hexapod.initial_qpos(ev.model)[:3], jnp.float32)
    f = samples_to_metrics(ev.episode)
    return lambda sens: f(jnp.asarray(sens, jnp.float32), p0)


def test_tripod_walks_with_the_whole_body_in_contact():
    """The default physics (every robot geom collides): the tripod walks on E0 and E2 in C MuJoCo."""
    for name in ("E0", "E2"):
        F, m = make_evaluator(name, backend="native", episode_s=5.0)(hexapod.tripod()[None])
        assert m["dx"][0] >= TRIPOD_MIN_DISPLACEMENT * (1.0 if name == "E0" else 0.5), (name, m["dx"])
        assert not m["fell"][0] and m["success"][0] and not m["stuck"][0]


def test_unstable_simulations_are_falls_and_do_not_crash_the_batch():
    """One solver iteration makes some E1 walks unstable: C MuJoCo's guard (mjWARN_BADQACC)
    resets them mid-episode. Those individuals, and only those, are falls with penalties."""
    import mujoco
    from mujoco import rollout as mj_rollout

    from trgo_jax.sim import native

    X = hexapod.sample(jax.random.PRNGKey(1), 16)
    ev = make_evaluator("E1", backend="native", episode_s=5.0, solver_iterations=1, ls_iterations=4)
    F, m = ev(X)
    # Ground truth, one individual at a time with the warning counter.
    s0, _ = native.initial_state(ev.model)
    ctrl = native.controls(X, omega=ev.omega, steps=ev.steps_per_episode, dt=ev.model.opt.timestep)
    blew = []
    with mj_rollout.Rollout(nthread=0) as pool:
        for i in range(len(X)):
            d = mujoco.MjData(ev.model)
            pool.rollout(ev.model, d, s0[None], ctrl[i:i + 1], nstep=ev.steps_per_episode)
            blew.append(d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0)
    blew = np.array(blew)
    assert blew.any(), "expected at least one unstable rollout at 1 solver iteration"
    assert np.all(m["fell"][blew])
    assert np.all(F[blew] == objectives.DEFAULT_PENALTY)
    assert np.all(np.isfinite(F))


def test_speed_study_options_cap_the_contacts_and_are_validated():
    """max_contacts caps MJX's contact rows: 4 heightfield points a robot geom (25 geoms, 6 of them
    feet) unless capped; the mjx evaluator caps them at MJX_MAX_CONTACTS.
    (unroll only passes lax's unroll to the loops; comparing its numbers costs a 30 s compile.)"""
    from mujoco import mjx

    m = hexapod.build_model(terrains.load("E1"), 8, 16)
    assert mjx.make_data(m, impl="jax")._impl.ncon == 25 * 4
    feet = hexapod.build_model(terrains.load("E1"), 8, 16, contact="feet")
    assert mjx.make_data(feet, impl="jax")._impl.ncon == 6 * 4
    capped = hexapod.build_model(terrains.load("E1"), 8, 16, max_contacts=12)
    assert mjx.make_data(capped, impl="jax")._impl.ncon == 12
    ev = make_evaluator("E1", backend="mjx", episode_s=0.02)
    assert mjx.make_data(ev.model, impl="jax")._impl.ncon == mjx_jax.MJX_MAX_CONTACTS
    with pytest.raises(ValueError, match="contact must be one of"):
        hexapod.build_model(terrains.load("E1"), contact="torso")
    for bad in (0, 2.5, "12"):
        with pytest.raises(ValueError, match="max_contacts"):
            hexapod.build_model(terrains.load("E1"), max_contacts=bad)
    with pytest.raises(ValueError, match="allowed: .*max_contacts"):
        make_evaluator("E1", backend="mjx", physics={"contacts": 12})
    with pytest.raises(ValueError, match="unroll"):
        make_evaluator("E0", backend="mjx", episode_s=0.02, unroll=0)


def test_impl_option_is_validated():
    """impl picks MJX's implementation: auto, jax or warp (mjx only; warp needs warp-lang)."""
    import importlib.util

    with pytest.raises(ValueError, match="mjx implementation; backend 'native' has none"):
        make_evaluator("E0", backend="native", impl="warp")
    with pytest.raises(ValueError, match="impl .*auto, jax, warp, got 'cuda'"):
        make_evaluator("E0", backend="mjx", impl="cuda")
    if importlib.util.find_spec("warp") is None:
        with pytest.raises(ValueError, match="warp-lang"):
            make_evaluator("E0", backend="mjx", episode_s=0.02, impl="warp")
    assert make_evaluator("E0", backend="native", episode_s=0.02).impl == "jax"
    # the default, auto, is MJX-JAX on this CPU whether or not warp-lang is installed
    assert make_evaluator("E0", backend="mjx", episode_s=0.02).impl == "jax"


def test_auto_impl_is_warp_only_on_an_nvidia_gpu_with_warp_installed():
    from trgo_jax.sim import pick_impl

    h100 = "NVIDIA H100 80GB HBM3"
    assert pick_impl("auto", "mjx", device_kind=h100, warp_installed=True) == "warp"
    assert pick_impl("auto", "mjx", device_kind=h100, warp_installed=False) == "jax"
    for kind in ("cpu", "AMD Instinct MI250X", "TPU v5 lite"):
        assert pick_impl("auto", "mjx", device_kind=kind, warp_installed=True) == "jax"
    for impl in ("jax", "warp"):  # an explicit choice is kept
        assert pick_impl(impl, "mjx", device_kind="cpu", warp_installed=False) == impl
    assert pick_impl("auto", "native", device_kind=h100, warp_installed=True) == "jax"
    assert pick_impl("jax", "native") == "jax"


def test_warp_impl_ranks_like_c_mujoco_and_pools():
    """MuJoCo Warp (the optional warp extra) on the CPU: the same gaits rank alike on E1, and
    the pool runs two terrains in one program with the direct calls' numbers."""
    pytest.importorskip("warp")
    from trgo_jax.sim.pool import EvaluationPool

    X = np.asarray(hexapod.sample(jax.random.PRNGKey(1), 8, mode="tripod"))
    ev = make_evaluator("E1", backend="mjx", episode_s=0.5, impl="warp")
    assert ev.impl == "warp" and ev.solver == (100, 50)
    F, m = ev(X)
    Fn, _ = make_evaluator("E1", backend="native", episode_s=0.5)(X)
    assert F.shape == (8, 2) and np.all(np.isfinite(F))
    assert spearmanr(F[:, 1], Fn[:, 1]).statistic > 0.8  # St of 0.5 s walks
    # the pool runs both terrains in one program (one model, each world moves its terrain's
    # heightfield into place): the direct calls' numbers, bit for bit, on the CPU
    ev2 = make_evaluator("E2", backend="mjx", episode_s=0.5, impl="warp")
    F2, _ = ev2(X)
    assert not np.array_equal(F2, F)  # the terrains matter, so a pool that mixed them up would fail
    pool = EvaluationPool({"E1": ev, "E2": ev2}, min_rows=8)
    (Fp, _), (Fp2, _) = pool.map(lambda n: pool.evaluator(n)(X), ["E1", "E2"], ["a", "b"])
    assert pool.programs == {(2, 8)}
    np.testing.assert_array_equal(Fp, F)
    np.testing.assert_array_equal(Fp2, F2)


@pytest.mark.parametrize("kwargs, field", [
    ({"episode_s": "5"}, "episode_s"), ({"episode_s": 0}, "episode_s"), ({"omega": float("nan")}, "omega"),
    ({"penalty": -1}, "penalty"), ({"timestep": "0.005"}, "timestep"), ({"target_distance": 0}, "target_distance"),
    ({"fall_tilt_deg": 200}, "fall_tilt_deg"), ({"solver_iterations": 2.5}, "solver_iterations"),
    ({"physics": {"contact": "torso"}}, "contact"),
])
def test_evaluator_arguments_get_errors_that_name_them(kwargs, field):
    with pytest.raises(ValueError, match=field):
        make_evaluator("E0", backend="native", **kwargs)


@pytest.mark.parametrize("terrain", [None, 3, object()])
def test_evaluator_refuses_what_is_not_a_terrain(terrain):
    with pytest.raises(ValueError, match="terrain must be a terrain name"):
        make_evaluator(terrain, backend="native")


@pytest.mark.slow  # a compile of its own (about a minute on 2 cores); the quadruped's native path runs by default
def test_a_second_robot_runs_on_mjx_like_on_native():
    """The quadruped through MJX: ``ev.fn`` is a pure function returning the same Evaluation type
    (jax arrays) as a host call (numpy), and the first 0.5 s track C MuJoCo's."""
    import jax.numpy as jnp

    from trgo_jax.robots import quadruped

    X = np.stack([quadruped.trot(), quadruped.standing()])
    ev = make_evaluator("E0", backend="mjx", episode_s=0.5, robot="quadruped", physics=FEET)
    host = ev(X)
    traced = jax.jit(ev.fn)(jnp.asarray(X, jnp.float32))
    assert type(host) is type(traced) is objectives.Evaluation and isinstance(traced.F, jax.Array)
    np.testing.assert_allclose(np.asarray(traced.F, np.float64), host.F, rtol=1e-6)
    assert ev.n_params == 24 and ev.trajectory(X)["pos"].shape == (2, 50, 3)
    ref = make_evaluator("E0", backend="native", episode_s=0.5, robot="quadruped", physics=FEET)
    np.testing.assert_allclose(ev.trajectory(X)["pos"], ref.trajectory(X)["pos"], atol=2e-3)
