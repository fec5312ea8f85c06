"""Whole-body contact on the real model, per backend: a torso dropped onto a rock rests on it, a
leg swept into a rock is stopped, a robot upside down has fallen, and contact counts stay within
their caps (MJX-JAX's on a scene with more active contacts than its cap). (The Warp backend's
counterpart runs where MuJoCo Warp and a GPU are: ``test_warp_whole_body_contact``.)"""

import functools

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from mujoco import mjx
from mujoco import rollout as mj_rollout

from trgo_jax import objectives, terrains
from trgo_jax.robots import hexapod
from trgo_jax.sim import make_evaluator, mjx_jax, mjx_rollout, native, warp

HALF = 1.0  # m: a 2 m field, 1.6 cm cells, so that a rock can be a narrow column
EPISODE = 0.6  # s
ROCK_TOP = 0.16  # m, above the torso's bottom when standing (0.073 m)
COLUMN = 0.02  # m, radius of the column a tibia is swept into


def _grid():
    return np.linspace(-HALF, HALF, terrains.GRID)


def _column(x, y, r, h):
    g = _grid()
    heights = np.zeros((terrains.GRID, terrains.GRID))
    heights[np.hypot(g[None, :] - x, g[:, None] - y) <= r] = h
    return terrains.from_array(heights, half_size=HALF, name="column")


def _tibia_point(theta1_deg: float, frac: float) -> np.ndarray:
    """World point ``frac`` of the way down leg 1's tibia, coxa at ``theta1_deg``, tibia stretched
    (-85 deg) so that it slopes outwards and passes above ground its foot does not reach."""
    m = hexapod.build_model(terrains.from_array(np.zeros((terrains.GRID,) * 2), half_size=HALF))
    d = hexapod.initial_data(m)
    d.qpos[7], d.qpos[9] = np.deg2rad(theta1_deg), np.deg2rad(-85.0)
    mujoco.mj_kinematics(m, d)
    b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "leg1_tibia")
    return d.xpos[b] + d.xmat[b].reshape(3, 3) @ np.array([frac * hexapod.TIBIA_LEN, 0.0, 0.0])


def _sweep_gait() -> np.ndarray:
    """Standing, except leg 1: coxa from -60 deg to +20 deg in the first half period (0.5 s),
    tibia held at -85 deg."""
    amp, phase, offset = (np.array(v, np.float64) for v in hexapod.decode(hexapod.standing()))
    lo, hi = np.deg2rad(hexapod.JOINT_RANGE_DEG[0])
    amp[0], offset[0], phase[0] = (hi - lo) / 2, (hi + lo) / 2, 1.5 * np.pi  # sin starts at -1
    offset[2] = np.deg2rad(-85.0)
    return np.asarray(hexapod.encode(amp, phase, offset))


def _states(m):
    """Initial states: standing, dropped 2 cm above a rock under the torso, upside down."""
    base = hexapod.initial_data(m)
    stand = base.qpos.copy()
    drop = stand.copy()
    drop[2] = ROCK_TOP + hexapod.TORSO_SIZE[2] / 2 + 0.02
    flip = stand.copy()
    flip[2] = 0.3
    flip[3:7] = (0.0, 1.0, 0.0, 0.0)  # rolled by 180 deg
    return {"stand": stand, "drop": drop, "flip": flip}


def _scenarios():
    """(terrain, initial state, gait) per scenario; the sweep also runs without its column."""
    c = _tibia_point(-20.0, 0.4)
    flat = terrains.from_array(np.zeros((terrains.GRID,) * 2), half_size=HALF, name="flat")
    return {
        "drop": (_column(0.0, 0.0, 0.12, ROCK_TOP), "drop", hexapod.standing()),
        "sweep": (_column(c[0], c[1], COLUMN, ROCK_TOP), "stand", _sweep_gait()),
        "sweep_free": (flat, "stand", _sweep_gait()),
        "flip": (flat, "flip", hexapod.standing()),
    }


def _run_native(contact="body"):
    """Sensor samples and final coxa angle of leg 1 per scenario, C MuJoCo."""
    out = {}
    for name, (ter, state, x) in _scenarios().items():
        m = hexapod.build_model(ter, contact=contact)
        d = mujoco.MjData(m)
        d.qpos[:] = _states(m)[state]
        mujoco.mj_forward(m, d)
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        s0 = np.empty(mujoco.mj_stateSize(m, spec))
        mujoco.mj_getState(m, d, s0, spec)
        steps = int(round(EPISODE / m.opt.timestep))
        ctrl = native.controls(x[None], omega=2 * np.pi, steps=steps, dt=m.opt.timestep)
        with mj_rollout.Rollout(nthread=1) as pool:
            st, sd = pool.rollout(m, mujoco.MjData(m), s0[None], ctrl, nstep=steps)
        coxa = st[0, :, 1 + 7]  # state = (time, qpos, ...); qpos[7] is leg 1's coxa
        out[name] = sd[0, 1::2], np.max(coxa), int(d.ncon)
    return out


# MJX-JAX's colliders: sphere proxies (its default) and the exact geoms (a compile of minutes here)
MJX_COLLIDERS = ["proxies", pytest.param("exact", marks=pytest.mark.slow)]


@functools.lru_cache(maxsize=2)
def _run_mjx(collider="proxies"):
    """The same scenarios on MJX-JAX, one compiled rollout for all (terrain and initial state
    are arguments)."""
    out = {}
    for name, (ter, state, x) in _scenarios().items():
        ev = make_evaluator(ter, backend="mjx", episode_s=EPISODE, physics={"collider": collider})
        d = mujoco.MjData(ev.model)
        d.qpos[:] = _states(ev.model)[state]
        mujoco.mj_forward(ev.model, d)
        d0 = jax.device_put(mjx.put_data(ev.model, d, impl="jax"))
        sens = mjx_rollout.rollout_sensors_jit(
            ev.simulator.scene.mx, d0, jnp.asarray(x[None], jnp.float32),
            samples=ev.episode.samples, sub=ev.episode.sub, omega=ev.omega)
        out[name] = np.asarray(sens[0], np.float64), None, None
    return out


def _metrics(sens):
    s = jnp.asarray(sens, jnp.float32)
    return objectives.evaluate_samples(s[:, hexapod.SENSOR_POS], s[:, hexapod.SENSOR_QUAT],
                                       s[:, hexapod.SENSOR_ACC], s[:, hexapod.SENSOR_TOUCH], s[0, hexapod.SENSOR_POS],
                                       EPISODE)


@pytest.fixture(scope="module")
def native_runs():
    return _run_native("body"), _run_native("feet")


def _check_physics(runs, backend):
    sens, _, _ = runs["drop"]
    z = sens[-1, hexapod.SENSOR_POS][2]
    top = ROCK_TOP + hexapod.TORSO_SIZE[2] / 2
    assert top - 0.01 < z < top + 0.01, (backend, z)  # resting on the rock, not through it
    assert not bool(_metrics(sens).fell)
    assert float(_metrics(sens).body_contact) > 0.5
    # upside down: fallen (rolled over) at once
    assert bool(_metrics(runs["flip"][0]).fell)
    assert not bool(_metrics(runs["sweep_free"][0]).fell)
    # the swept tibia touched the column; in free air it touches nothing
    assert float(_metrics(runs["sweep"][0]).body_contact) > 0.05
    assert float(_metrics(runs["sweep_free"][0]).body_contact) == 0.0


def test_native_whole_body_contact(native_runs):
    body, feet = native_runs
    _check_physics(body, "native")
    # the leg is stopped by the column: its coxa ends at least 10 deg short of the free swing
    # (+20 deg), though the servo pushes the whole robot round (the column stands at -20 deg) ...
    free = body["sweep_free"][1]
    assert free > np.deg2rad(19.0)
    assert body["sweep"][1] < free - np.deg2rad(10.0), np.rad2deg(body["sweep"][1])
    # ... and swings through where nothing collides but the feet
    assert feet["sweep"][1] > free - np.deg2rad(1.0), np.rad2deg(feet["sweep"][1])
    # feet only: the torso falls through the rock
    assert feet["drop"][0][-1, hexapod.SENSOR_POS][2] < ROCK_TOP


def test_native_contact_counts_stay_within_mujocos_cap(native_runs):
    body, _ = native_runs
    cap = 25 * mujoco.mjMAXCONPAIR  # robot geoms x C MuJoCo's contacts per heightfield pair
    for sens, _, _ in body.values():
        assert np.all(sens[:, hexapod.SENSOR_TOUCH][:, 0] <= cap)


@pytest.mark.parametrize("collider", MJX_COLLIDERS)
def test_mjx_whole_body_contact(collider):
    runs = _run_mjx(collider)
    _check_physics(runs, "mjx")
    # the stopped leg moves the torso as in C MuJoCo (short-horizon parity of the sweep)
    native_sweep = _run_native("body")["sweep"][0]
    err = np.abs(runs["sweep"][0][:, hexapod.SENSOR_POS] - native_sweep[:, hexapod.SENSOR_POS]).max()
    assert err < 0.01, err


def _fallen_qpos(m, pitch_deg: float = 1.0, depth: float = 0.02) -> np.ndarray:
    """The robot fallen flat onto the ground at its start: legs raised (femur 40 deg, tibia -85
    deg), nose down by ``pitch_deg``, lowered until C MuJoCo's deepest contact is ``depth`` (m)
    deep, so that the torso's contacts lie at different depths."""
    q = hexapod.initial_qpos(m)
    q[8::3], q[9::3] = np.deg2rad(40.0), np.deg2rad(-85.0)
    half = np.deg2rad(pitch_deg) / 2
    q[3:7] = (np.cos(half), 0.0, np.sin(half), 0.0)
    d = mujoco.MjData(m)
    lo, hi = q[2] - 0.5, q[2]
    for _ in range(40):
        q[2] = (lo + hi) / 2
        d.qpos[:] = q
        mujoco.mj_forward(m, d)
        lo, hi = (q[2], hi) if d.ncon and d.contact.dist[:d.ncon].min() < -depth else (lo, q[2])
    q[2] = hi
    return q


@functools.lru_cache(maxsize=1)
def _collide():
    """One MJX-JAX collision pass (kinematics, then the collision driver), compiled per model."""
    return jax.jit(lambda mx, d: mjx.collision(mx, mjx.kinematics(mx, d)))


def _contacts(m, qpos):
    """``(dist (C,), geom (C, 2), pos (C, 3))`` of MJX-JAX's contact slots of ``m`` at ``qpos``."""
    d = mjx.make_data(m, impl="jax").replace(qpos=jnp.asarray(qpos, jnp.float32))
    c = _collide()(mjx.put_model(m, impl="jax"), d)._impl.contact
    return np.asarray(c.dist), np.asarray(c.geom), np.asarray(c.pos)


def test_mjx_contacts_never_exceed_the_cap():
    """On the rock field's start, a fallen robot has more active contacts (dist < 0) than
    MJX_MAX_CONTACTS; the mjx evaluator's model (the collider a study runs on MJX-JAX, the cap
    the backend sets) keeps the cap's count of them, and they are the deepest."""
    ev = make_evaluator("E2", backend="mjx", episode_s=EPISODE)
    assert ev.impl == "jax" and ev.collider == "proxies"
    cap = mjx_jax.MJX_MAX_CONTACTS
    uncapped = hexapod.build_model(terrains.load("E2"), collider=ev.collider)  # 4 slots a sphere
    q = _fallen_qpos(uncapped)
    full_dist, full_geom, full_pos = _contacts(uncapped, q)
    assert int((full_dist < 0).sum()) > cap + 8, int((full_dist < 0).sum())
    dist, geom, pos = _contacts(ev.model, q)
    assert dist.shape == (cap,) and int((dist < 0).sum()) == cap
    np.testing.assert_allclose(np.sort(dist), np.sort(full_dist)[:cap], atol=1e-6)
    assert len(np.unique(np.round(dist, 4))) > 4  # depths differ: "the deepest" is a real choice
    for g, p, z in zip(geom, pos, dist):  # each kept contact is one of the uncapped ones
        same = np.all(full_geom == g, axis=1) & np.all(np.abs(full_pos - p) < 1e-6, axis=1)
        assert np.any(same & (np.abs(full_dist - z) < 1e-6)), (g, p, z)


def test_warp_whole_body_contact():
    """MuJoCo Warp: the same scenarios through the evaluator's batched state (skipped where
    warp-lang is not installed)."""
    pytest.importorskip("warp")
    out = {}
    for name, (ter, state, x) in _scenarios().items():
        ev = make_evaluator(ter, backend="mjx", episode_s=EPISODE, impl="warp")
        d = mujoco.MjData(ev.model)
        d.qpos[:] = _states(ev.model)[state]
        mujoco.mj_forward(ev.model, d)
        d0 = warp.warp_data(ev.model, d, 1)
        sens = mjx_rollout.rollout_sensors_jit(
            ev.simulator.scene.mx, d0, jnp.asarray(x[None], jnp.float32),
            samples=ev.episode.samples, sub=ev.episode.sub, omega=ev.omega)
        out[name] = np.asarray(sens[0], np.float64), None, None
    _check_physics(out, "warp")
    for sens, _, _ in out.values():
        assert np.all(sens[:, hexapod.SENSOR_TOUCH][:, 0] <= warp.WARP_CONTACTS_PER_WORLD)
