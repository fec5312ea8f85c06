"""The robot registry, the quadruped, and the hexapod's numbers through the robot-generic
backends (C MuJoCo; the MJX path of both robots is plumbing-tested in tests/test_sim.py)."""

import dataclasses

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from trgo_jax import robots, sim, terrain_config, terrains
from trgo_jax.objectives import Evaluation
from trgo_jax.robots import SensorLayout, get_robot, hexapod, quadruped, register_robot, robot_names

# 8 random tripod gaits (hexapod.sample(key(0), 8)) on E1, native, 5 s, default physics: F and metrics
# recorded before the backends took a robot (pinned mujoco, C MuJoCo on CPU).
HEXAPOD_E1_F = [[100.0, 0.29953432083129883], [3.6206109523773193, 0.3045250475406647],
                [1.944885015487671, 0.34025126695632935], [4.221685409545898, 0.37999242544174194],
                [3.892040252685547, 0.28900638222694397], [1.928512692451477, 0.4076504409313202],
                [3.3690764904022217, 0.3402179777622223], [7.424030780792236, 0.33739471435546875]]
HEXAPOD_E1_DX = [-0.08789991587400436, 0.31125229597091675, 0.4729738235473633, 0.16639219224452972,
                 0.3228033483028412, 0.6520527005195618, 0.2516445219516754, 0.11549191921949387]
HEXAPOD_E1_BODY_CONTACT = [0.014, 0.016, 0.012, 0.010, 0.008, 0.008, 0.008, 0.008]
HEXAPOD_E1_FLAGS = {"fell": [], "reversed": [0], "success": [5], "stuck": [7]}


@pytest.fixture(scope="module")
def quad_e0():
    return sim.make_evaluator("E0", backend="native", episode_s=5.0, robot="quadruped")


def test_registry_names_resolves_and_refuses():
    assert robot_names()[:2] == ("hexapod", "quadruped")
    assert get_robot() is get_robot("hexapod") is hexapod.ROBOT
    assert get_robot(quadruped.ROBOT) is quadruped.ROBOT
    with pytest.raises(ValueError, match="unknown robot 'spider'; allowed: hexapod, quadruped"):
        get_robot("spider")
    with pytest.raises(ValueError, match="is registered already"):
        register_robot("hexapod", quadruped.ROBOT)
    with pytest.raises(TypeError, match="must be a trgo_jax.robots.Robot"):
        register_robot("thing", object())
    mine = dataclasses.replace(quadruped.ROBOT, name="quadruped_copy")
    assert register_robot("quadruped_copy", mine) is mine and get_robot("quadruped_copy") is mine
    with pytest.raises(ValueError, match="unknown robot"):
        sim.make_evaluator("E0", backend="native", robot="spider")


def test_robot_records_are_validated():
    with pytest.raises(ValueError, match="n_params must be a positive integer"):
        dataclasses.replace(quadruped.ROBOT, n_params=0)
    with pytest.raises(ValueError, match="targets must be callable"):
        dataclasses.replace(quadruped.ROBOT, targets=None)
    with pytest.raises(ValueError, match="quat must be a slice of 4"):
        SensorLayout(acc=slice(0, 3), quat=slice(3, 6), pos=slice(7, 10), touch=slice(10, 15), n_sensor=15)
    with pytest.raises(ValueError, match="past n_sensor"):
        SensorLayout(acc=slice(0, 3), quat=slice(3, 7), pos=slice(7, 10), touch=slice(10, 15), n_sensor=12)


@pytest.mark.parametrize("robot", [hexapod.ROBOT, quadruped.ROBOT], ids=lambda r: r.name)
def test_layout_is_consistent_with_the_model(robot):
    m = robot.build_model(terrains.load("E0"))
    assert m.nu == robot.n_actuators and robot.n_params == 3 * m.nu
    assert m.nsensordata == robot.sensors.n_sensor
    feet = [g for g in range(m.ngeom) if (mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or "").endswith("_foot")]
    assert robot.sensors.touch.stop - robot.sensors.touch.start == 1 + len(feet)
    for name in ("template", "standing"):
        u = getattr(robot, name)()
        assert u.shape == (robot.n_params,) and 0.0 <= u.min() and u.max() <= 1.0
    X = robot.sample(jax.random.key(0), 5)
    assert X.shape == (5, robot.n_params) and 0.0 <= X.min() and X.max() <= 1.0
    np.testing.assert_array_equal(X, robot.sample(jax.random.key(0), 5, mode="template"))
    assert robot.sample(jax.random.key(0), 3, mode="uniform").shape == (3, robot.n_params)
    # one controller for numpy (native's precomputed controls) and jax.numpy (inside MJX's scan)
    t = np.linspace(0.0, 2.0, 7)
    th = robot.targets(X[:, None, :], t, 2 * np.pi, xp=np)
    assert th.shape == (5, 7, m.nu)
    assert np.all(th >= m.actuator_ctrlrange[:, 0] - 1e-6) and np.all(th <= m.actuator_ctrlrange[:, 1] + 1e-6)
    th_j = jax.vmap(lambda u: robot.targets(u, jnp.float32(0.5), 2 * np.pi))(jnp.asarray(X, jnp.float32))
    np.testing.assert_allclose(np.asarray(th_j), robot.targets(X, 0.5, 2 * np.pi, xp=np), atol=1e-5)


def test_every_quadruped_geom_touches_the_terrain_and_none_another():
    m = quadruped.build_model(terrains.load("E0"))
    hf = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "terrain")
    robot_geoms = [g for g in range(m.ngeom) if g != hf]
    assert all(m.geom_contype[g] & m.geom_conaffinity[hf] for g in robot_geoms)
    assert not any(m.geom_contype[g] & m.geom_conaffinity[h] for g in robot_geoms for h in robot_geoms)
    assert {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) for g in robot_geoms} == {"torso_geom"} | {
        f"leg{leg}_{p}" for leg in range(1, 5) for p in ("thigh_geom", "shank_geom", "foot")}
    feet = quadruped.build_model(terrains.load("E0"), contact="feet")
    assert sorted(mujoco.mj_id2name(feet, mujoco.mjtObj.mjOBJ_GEOM, g) for g in range(feet.ngeom)
                  if feet.geom_contype[g]) == [f"leg{leg}_foot" for leg in range(1, 5)]
    assert quadruped.FOOT_RADIUS <= 2 * terrain_config.HALF_SIZE / (terrains.GRID - 1)
    with pytest.raises(ValueError, match="foot_radius"):  # the hexapod's option, not the quadruped's
        sim.make_evaluator("E0", backend="native", robot="quadruped", physics={"foot_radius": 0.02})


def test_quadruped_stands_and_its_trot_walks_forward(quad_e0):
    X = np.stack([quadruped.standing(), quadruped.trot()])
    tr = quad_e0.trajectory(X)
    z = tr["pos"][0, :, 2]
    assert np.ptp(z[50:200]) < 0.005 and 0.25 < z[199] < 0.35  # 0.5-2 s standing still
    assert np.all(np.abs(tr["pos"][0, :200, :2]) < 0.02)
    F, m = quad_e0(X)
    assert not m["fell"].any()
    assert m["dx"][1] > 0.5 and not m["reversed"][1] and m["success"][1]  # 0.1 m/s over 5 s
    assert abs(m["dy"][1]) < 0.2 and F[1, 0] < 5.0


def test_evaluator_runs_the_quadruped_and_returns_one_result_type(quad_e0):
    assert quad_e0.n_params == quadruped.N_PARAMS == 24 and quad_e0.robot is quadruped.ROBOT
    with pytest.raises(ValueError, match=r"shape \(N, 24\)"):
        quad_e0(hexapod.tripod()[None])
    ev = sim.make_evaluator("E1", backend="native", episode_s=1.0, robot="quadruped")
    X = quadruped.sample(jax.random.key(1), 6)
    out = ev(X)
    assert isinstance(out, Evaluation) and out.F.shape == (6, 2) and out.F.dtype == np.float64
    F, m = out
    assert np.all(np.isfinite(F)) and all(np.all(np.isfinite(np.asarray(v, np.float64))) for v in m.values())
    np.testing.assert_array_equal(out.f2, F[:, 1])
    np.testing.assert_array_equal(out.fell, m["fell"])
    with pytest.raises(AttributeError, match="no field, objective or metric 'speed'"):
        out.speed


def test_evaluation_is_a_pytree_through_jit():
    ev = jax.jit(lambda x: Evaluation(jnp.stack([x, 2 * x], -1), {"fell": x > 1}))(jnp.arange(3.0))
    assert isinstance(ev, Evaluation) and ev.F.shape == (3, 2)
    np.testing.assert_array_equal(np.asarray(ev.fell), [False, False, True])
    host = ev.to_numpy()
    assert isinstance(host.F, np.ndarray) and host.F.dtype == np.float64


def test_hexapod_numbers_are_unchanged():
    X = hexapod.sample(jax.random.key(0), 8)
    F, m = sim.make_evaluator("E1", backend="native")(X)
    np.testing.assert_allclose(F, HEXAPOD_E1_F, rtol=1e-6)
    np.testing.assert_allclose(m["dx"], HEXAPOD_E1_DX, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(m["body_contact"], HEXAPOD_E1_BODY_CONTACT, atol=1e-6)
    for k, idx in HEXAPOD_E1_FLAGS.items():
        assert np.flatnonzero(m[k]).tolist() == idx, k
    assert robots.get_robot().sample is hexapod.sample


def test_the_quadruped_evolves_through_minimize():
    """The algorithms read the decision vector length from the evaluator: 24 for the quadruped."""
    import trgo_jax

    ev = sim.make_evaluator("E0", backend="native", episode_s=1.0, robot="quadruped")
    res = trgo_jax.minimize(ev, "nsga2", key=jax.random.key(0), generations=2,
                            X0=quadruped.sample(jax.random.key(1), 8))
    assert np.shape(res.X) == (8, 24) and np.shape(res.F) == (8, 2) and np.all(np.isfinite(res.F))
    assert ev.n_evals == 24  # the initial population and 2 generations of 8 offspring
