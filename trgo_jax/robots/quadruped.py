"""A minimal 8-DOF quadruped, built in code as MJCF: the registered robot ``"quadruped"``
(:data:`ROBOT`), a second robot for the same engine and objectives.

Legs are numbered 1..4: 1 left front, 2 right front, 3 left hind, 4 right hind (+x is forward,
+y is left); the hips sit at the torso's corners, ``(+-HIP_X, +-HIP_Y, 0)``. Each leg has two
hinges about the lateral axis, the same on every leg:

- hip: 0 points the thigh straight down, positive swings the foot forwards (+x);
- knee: 0 keeps the shank in line with the thigh, negative folds the foot backwards (the knee
  points forwards).

Every robot geom collides with the terrain (``contact="body"``, the default): the torso box,
the thigh and shank capsules and the sphere feet; no robot geom collides with another.
``contact="feet"`` keeps only the feet. The terrain heightfield is the arena's
(:mod:`trgo_jax.robots.arena`), the sensors are the hexapod's kinds (IMU accelerometer and
framequat, torso position, contact counts), so :mod:`trgo_jax.objectives` applies unchanged.

Servos: MuJoCo ``position`` actuators with the gain, torque limit and joint damping of
:data:`SERVOS` (:class:`trgo_jax.robots.arena.Servos`).

Gait: joint ``j = 2 * (leg - 1) + k`` (``k = 0`` hip, ``1`` knee) follows
``a_j sin(omega t + p_j) + d_j`` clipped to its range; a decision vector ``u (24,)`` holds the
amplitudes ``u[0:8]``, phases ``u[8:16]`` and offsets ``u[16:24]``
(:mod:`trgo_jax.robots.sinusoid`). The trot (:func:`trot`: diagonal pairs half a period apart)
is the template that random gaits are drawn around (:func:`sample`).
"""

from __future__ import annotations

import functools

import jax
import mujoco
import numpy as np

import trgo_jax.robots.arena as arena
from trgo_jax.robots.base import Robot
from trgo_jax.robots.sinusoid import SinusoidalGait

TORSO_SIZE = (0.50, 0.30, 0.08)  # m
TORSO_MASS = 4.0  # kg
HIP_X, HIP_Y = 0.20, 0.15  # m
THIGH_LEN, SHANK_LEN = 0.16, 0.16  # m
THIGH_MASS, SHANK_MASS, FOOT_MASS = 0.3, 0.25, 0.05  # kg
FOOT_RADIUS = 0.022  # m, below one terrain cell
SERVOS = arena.Servos(kp=40.0, force_limit=12.0, damping=1.0, armature=0.01)
TIMESTEP = 0.005  # s
FRICTION = 1.0
FALL_TILT_DEG = 60.0
START_FOOTPRINT = (0.35, 0.25)  # m, half-extents around the centre that the feet may cover

N_LEGS = 4
_DEG = np.pi / 180.0
JOINT_RANGE_DEG = np.array([[-40.0, 40.0], [-90.0, 0.0]])  # hip, knee
GAIT = SinusoidalGait.per_leg(JOINT_RANGE_DEG, N_LEGS)
N_JOINTS, N_PARAMS = GAIT.n_joints, GAIT.n_params  # 8, 24
JOINT_LO, JOINT_HI = GAIT.lo, GAIT.hi  # (8,) radians
JOINTS = tuple(f"leg{leg}_{part}" for leg in range(1, N_LEGS + 1) for part in ("hip", "knee"))
INITIAL_POSTURE = np.tile([20.0, -40.0], N_LEGS) * _DEG  # foot under the hip
TROT_A = (1, 4)  # diagonal pairs, half a period apart
TROT_B = (2, 3)
SAMPLE_MODES = ("trot", "template", "uniform")

SOLVERS, CONES, CONTACTS = arena.SOLVERS, arena.CONES, arena.CONTACTS


def _leg_xml(leg: int, contact: str) -> str:
    x = HIP_X if leg in (1, 2) else -HIP_X
    y = HIP_Y if leg % 2 == 1 else -HIP_Y
    lo, hi = JOINT_RANGE_DEG[:, 0], JOINT_RANGE_DEG[:, 1]
    n, body = f"leg{leg}", 1 if contact == "body" else 0
    col = f'condim="3" conaffinity="0" friction="{FRICTION} 0.005 0.0001"'
    return f"""
    <body name="{n}_thigh" pos="{x} {y} 0">
      <joint name="{n}_hip" axis="0 -1 0" range="{lo[0]} {hi[0]}"/>
      <geom name="{n}_thigh_geom" type="capsule" fromto="0 0 0 0 0 {-THIGH_LEN}" size="0.02"
            mass="{THIGH_MASS}" contype="{body}" {col} rgba="0.8 0.5 0.1 1"/>
      <body name="{n}_shank" pos="0 0 {-THIGH_LEN}">
        <joint name="{n}_knee" axis="0 -1 0" range="{lo[1]} {hi[1]}"/>
        <geom name="{n}_shank_geom" type="capsule" fromto="0 0 0 0 0 {-SHANK_LEN}" size="0.016"
              mass="{SHANK_MASS}" contype="{body}" {col} rgba="0.8 0.5 0.1 1"/>
        <geom name="{n}_foot" type="sphere" pos="0 0 {-SHANK_LEN}" size="{FOOT_RADIUS}" mass="{FOOT_MASS}"
              contype="1" {col} rgba="0.1 0.1 0.1 1"/>
      </body>
    </body>"""


def mjcf(half_size: float, grid: int, torso_z: float = 0.35, solver_iterations: int = 100,
         ls_iterations: int = 50, timestep: float = TIMESTEP, solver: str = "Newton",
         cone: str = "pyramidal", max_contacts: int | None = None, terrains: int = 1,
         contact: str = "body") -> str:
    """The MJCF text of the quadruped on a ``grid x grid`` heightfield over ``[-half, half]^2``."""
    arena.check_options(solver, cone, max_contacts, terrains, contact)
    assets, ground = arena.terrain_xml(half_size, grid, FRICTION, terrains)
    legs = "".join(_leg_xml(leg, contact) for leg in range(1, N_LEGS + 1))
    return arena.mjcf_document(
        "trgo_quadruped",
        options=arena.options_xml(timestep, solver, cone, solver_iterations, ls_iterations, max_contacts),
        joint_defaults=SERVOS.joint_defaults(), terrain=(assets, ground), torso_z=torso_z,
        torso_geom=arena.torso_box(TORSO_SIZE, TORSO_MASS, contact, FRICTION, "0.6 0.3 0.2 1"),
        legs=legs, actuators=SERVOS.actuators_xml(JOINTS, JOINT_LO, JOINT_HI), home=INITIAL_POSTURE, feet=[f"leg{leg}_foot" for leg in range(1, N_LEGS + 1)])


# sensordata: accelerometer (3), framequat (4), torso position (3), contacts: all (1), each foot (4)
SENSORS = arena.sensor_layout(N_LEGS)


@functools.lru_cache(maxsize=4)
def standing_height(half_size: float, grid: int) -> float:
    """Torso height (m above z = 0) at which the initial posture's lowest foot is 2 mm above z = 0."""
    return arena.standing_height(mjcf(half_size, grid, torso_z=1.0), INITIAL_POSTURE,
                                 [f"leg{leg}_foot" for leg in range(1, N_LEGS + 1)], FOOT_RADIUS)


def build_model(terrain, solver_iterations: int = 100, ls_iterations: int = 50, timestep: float = TIMESTEP,
                solver: str = "Newton", cone: str = "pyramidal", max_contacts: int | None = None,
                terrains: int = 1, contact: str = "body", collider: str = "exact") -> mujoco.MjModel:
    """The quadruped on ``terrain`` (anything with ``heights (G, G)`` m and ``half_size``), as a
    compiled ``mujoco.MjModel``; keyframe ``home`` stands on z = 0 (:func:`initial_qpos` lifts it).
    ``collider="proxies"``: spheres collide in place of the torso box and the leg capsules
    (:mod:`trgo_jax.robots.proxies`, its default layout)."""
    heights, half = arena.terrain_heights(terrain)
    z0 = standing_height(half, heights.shape[0])
    m = arena.compile_model(
        mjcf(half, heights.shape[0], torso_z=z0, solver_iterations=solver_iterations, ls_iterations=ls_iterations,
             timestep=timestep, solver=solver, cone=cone, max_contacts=max_contacts, terrains=terrains,
             contact=contact), collider)
    arena.fill_heights(m, heights)
    return m


def initial_qpos(m: mujoco.MjModel) -> np.ndarray:
    """Keyframe ``home`` lifted above the terrain under the robot's footprint."""
    return arena.lifted_keyframe(m, START_FOOTPRINT)


def trot(hip_amp_deg: float = 10.0, knee_amp_deg: float = 5.0, hip_deg: float = 20.0,
         knee_deg: float = -40.0) -> np.ndarray:
    """The trot template as a unit-box vector ``(24,)``: legs 1 and 4 at phase 0, 2 and 3 at pi.

    The hip swings the foot forwards while ``cos(omega t + group phase) > 0``; the knee lags the
    hip by a quarter period, so it folds (lifting the foot) during that forward swing and
    stretches while the planted foot pushes back."""
    amp, phase, offset = np.zeros(N_JOINTS), np.zeros(N_JOINTS), np.zeros(N_JOINTS)
    for leg in range(1, N_LEGS + 1):
        j = 2 * (leg - 1)
        group = 0.0 if leg in TROT_A else np.pi
        amp[j], phase[j], offset[j] = hip_amp_deg * _DEG, group, hip_deg * _DEG
        amp[j + 1], phase[j + 1], offset[j + 1] = knee_amp_deg * _DEG, group - np.pi / 2.0, knee_deg * _DEG
    return GAIT.encode(amp, phase, offset)


def standing() -> np.ndarray:
    """All amplitudes zero, offsets at the initial posture: the robot must stand still."""
    return GAIT.encode(np.zeros(N_JOINTS), np.zeros(N_JOINTS), INITIAL_POSTURE)


def sample(key: jax.Array, n: int, mode: str = "trot", sigma: float = 0.15) -> np.ndarray:
    """Seeded random gaits ``(n, 24)``: the trot plus Gaussian noise of standard deviation
    ``sigma`` in unit-box coordinates (``"trot"`` or ``"template"``; phases wrap), or uniform in
    the box (``"uniform"``)."""
    if mode not in SAMPLE_MODES:
        raise ValueError(f"unknown sampling mode {mode!r}; allowed: {', '.join(map(repr, SAMPLE_MODES))}")
    return GAIT.sample(key, n, trot(), mode="uniform" if mode == "uniform" else "template", sigma=sigma)


ROBOT = Robot(
    name="quadruped", n_params=N_PARAMS, n_actuators=N_JOINTS, build_model=build_model, targets=GAIT.targets,
    initial_qpos=initial_qpos, sensors=SENSORS, sample=sample, template=trot, standing=standing,
    fall_tilt_deg=FALL_TILT_DEG, timestep=TIMESTEP, physics_options=("solver", "cone", "max_contacts", "contact", "collider"),
    sample_modes=SAMPLE_MODES,
)
