"""trgo_jax.robots.hexapod: the model built in code, its posture, sensors and multi-terrain slots."""

import jax
import mujoco
import numpy as np
import pytest

from trgo_jax import terrain_config, terrains
from trgo_jax.robots import arena, hexapod


@pytest.fixture(scope="module")
def model():
    return hexapod.build_model(terrains.load("E0"))


def _feet(m, d):
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"leg{leg}_foot") for leg in range(1, 7)]
    return np.array([d.geom_xpos[i] for i in ids])


def test_structure_matches_the_spec(model):
    m = model
    assert (m.nq, m.nv, m.nu) == (25, 24, 18)
    assert hexapod.actuator_order_ok(m)
    torso = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")
    assert m.body_mass[torso] == pytest.approx(5.2)
    total = m.body_subtreemass[torso]
    assert total == pytest.approx(5.2 + 6 * 0.9)
    # Joint ranges (Table II) in radians, leg-major.
    np.testing.assert_allclose(m.jnt_range[1:, 0], hexapod.JOINT_LO, atol=1e-9)
    np.testing.assert_allclose(m.jnt_range[1:, 1], hexapod.JOINT_HI, atol=1e-9)
    np.testing.assert_allclose(m.actuator_ctrlrange[:, 0], hexapod.JOINT_LO, atol=1e-6)


def test_every_robot_geom_touches_the_terrain_and_none_another(model):
    m = model
    hf = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "terrain")
    colliding = []
    for g in range(m.ngeom):
        if g == hf:
            continue
        if (m.geom_contype[g] & m.geom_conaffinity[hf]) or (m.geom_contype[hf] & m.geom_conaffinity[g]):
            colliding.append(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g))
        # no self-collision: no robot geom collides with another robot geom
        for h in range(m.ngeom):
            if h != hf and h != g:
                assert not (m.geom_contype[g] & m.geom_conaffinity[h])
    parts = ["coxa_geom", "femur_geom", "tibia_geom", "foot"]
    assert sorted(colliding) == sorted(["torso_geom"] + [f"leg{leg}_{p}" for leg in range(1, 7) for p in parts])
    feet = hexapod.build_model(terrains.load("E0"), contact="feet")
    assert sorted(mujoco.mj_id2name(feet, mujoco.mjtObj.mjOBJ_GEOM, g) for g in range(feet.ngeom)
                  if feet.geom_contype[g]) == sorted(f"leg{leg}_foot" for leg in range(1, 7))
    cell = 2 * terrain_config.HALF_SIZE / (terrains.GRID - 1)
    assert hexapod.FOOT_RADIUS <= cell


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_right_side_mirrors_the_left(model, seed):
    m = model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(seed)
    q = rng.uniform(hexapod.JOINT_LO[:3], hexapod.JOINT_HI[:3], size=(3, 3))  # one posture per leg pair
    for pair, (left, right) in enumerate([(1, 2), (3, 4), (5, 6)]):
        d.qpos[7 + 3 * (left - 1): 10 + 3 * (left - 1)] = q[pair]
        d.qpos[7 + 3 * (right - 1): 10 + 3 * (right - 1)] = q[pair]
    d.qpos[:7] = [0, 0, 1, 1, 0, 0, 0]
    mujoco.mj_kinematics(m, d)
    feet = _feet(m, d)
    for left, right in [(1, 2), (3, 4), (5, 6)]:
        np.testing.assert_allclose(feet[right - 1] * [1, -1, 1], feet[left - 1], atol=1e-9)


def test_joint_sign_conventions(model):
    """theta2 > 0 lifts the foot; negative theta1 swings a front foot forwards, a rear one back."""
    m = model
    d = mujoco.MjData(m)
    d.qpos[:] = hexapod.initial_qpos(m)
    mujoco.mj_kinematics(m, d)
    base = _feet(m, d)
    for leg in range(1, 7):
        d.qpos[:] = hexapod.initial_qpos(m)
        d.qpos[7 + 3 * (leg - 1) + 1] += 0.2
        mujoco.mj_kinematics(m, d)
        assert _feet(m, d)[leg - 1, 2] > base[leg - 1, 2]
    for leg, forward in [(1, True), (2, True), (3, True), (4, True), (5, False), (6, False)]:
        d.qpos[:] = hexapod.initial_qpos(m)
        d.qpos[7 + 3 * (leg - 1)] -= 0.2
        mujoco.mj_kinematics(m, d)
        moved = _feet(m, d)[leg - 1, 0] - base[leg - 1, 0]
        assert (moved > 0) == forward


def test_initial_posture_stands_on_flat_ground(model):
    m = model
    d = hexapod.initial_data(m)
    feet = _feet(m, d)
    np.testing.assert_allclose(feet[:, 2] - hexapod.FOOT_RADIUS, 0.002, atol=1e-6)
    d.ctrl[:] = hexapod.INITIAL_POSTURE
    for _ in range(400):  # 2 s holding the posture
        mujoco.mj_step(m, d)
    assert abs(d.qpos[0]) < 1e-3 and abs(d.qpos[1]) < 1e-3
    assert 0.1 < d.qpos[2] < 0.14
    assert d.ncon >= 6


def _walk(m, q0, u, steps=100):
    """C MuJoCo rollout of gait ``u`` from ``q0``: final qpos."""
    amp, phase, offset = (np.asarray(a) for a in hexapod.decode(u))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    d.qpos[:] = q0
    mujoco.mj_forward(m, d)
    for i in range(steps):
        d.ctrl[:] = np.asarray(hexapod.targets(amp, phase, offset, 2 * np.pi, i * m.opt.timestep))
        mujoco.mj_step(m, d)
    return d.qpos.copy()


def test_multi_terrain_model_walks_each_slot_like_its_own_model():
    """A model with room for several terrains (MuJoCo Warp's pool) holds each slot's terrain; with
    a slot's geom positions (terrain_slots) the robot walks exactly as on that terrain's own model,
    and the parked heightfields sit out of reach below.

    C MuJoCo prunes geom pairs of multi-geom bodies with a bounding-volume hierarchy of each body
    built at compile time, so a static geom moved by editing ``geom_pos`` is seen only with that
    midphase off (here, in both models); MuJoCo Warp collides with each world's geom poses."""
    ts = [terrains.load(n) for n in ("E1", "E2", "E0")]
    own = [hexapod.build_model(t) for t in ts]
    m = hexapod.build_model(ts[0], terrains=3)
    for mm in own + [m]:
        mm.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_MIDPHASE
    assert (m.nhfield, m.ngeom) == (3, own[0].ngeom + 2) and hexapod.build_model(ts[0]).nhfield == 1
    for k, mk in enumerate(own):
        arena.set_slot_heights(m, k, mk.hfield_data)
    np.testing.assert_array_equal(arena.model_heights(m), arena.model_heights(own[0]))
    slots = arena.terrain_slots(m)
    hf = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, n) for n in ("terrain", "terrain_1", "terrain_2")]
    assert slots.shape == (3, m.ngeom, 3)
    for k in range(3):
        z = slots[k, hf, 2]
        assert z[k] == -arena.HFIELD_OFFSET and np.all(np.delete(z, k) == -arena.HFIELD_OFFSET - arena.PARK_DEPTH)
    u = np.asarray(hexapod.sample(jax.random.PRNGKey(3), 1, mode="tripod"))[0]
    for k, mk in enumerate(own):
        m.geom_pos[:] = slots[k]
        np.testing.assert_array_equal(_walk(m, hexapod.initial_qpos(mk), u), _walk(mk, hexapod.initial_qpos(mk), u))
    m.geom_pos[:] = slots[0]  # E2's start on E1's slot: another walk, so the comparison can fail
    assert not np.array_equal(_walk(m, hexapod.initial_qpos(own[1]), u), _walk(own[1], hexapod.initial_qpos(own[1]), u))
    with pytest.raises(ValueError, match="slot must be in"):
        arena.set_slot_heights(m, 3, own[0].hfield_data)
    with pytest.raises(ValueError, match="terrains must be a positive integer"):
        hexapod.build_model(ts[0], terrains=0)
