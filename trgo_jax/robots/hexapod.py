"""The 18-DOF hexapod of paper Tables I and II, built in code as MJCF, and its 54-parameter
sinusoidal gait (paper Section III.A): the registered robot ``"hexapod"`` (:data:`ROBOT`).

Legs are numbered 1..6: 1 left front, 2 right front, 3 left middle, 4 right middle, 5 left rear,
6 right rear (+x is forward, +y is left). The hips sit on the torso's long sides at
x = +0.30, 0, -0.30 m.

Each leg is built in a frame whose local +x points outwards from the torso and +z up (a yaw of
+90 deg on the left side, -90 deg on the right: both frames are right-handed, so the right side
is the mirror image of the left). Joint conventions, the same on both sides:

- theta1 (coxa, vertical axis): 0 points the leg straight out. Negative swings the front and
  middle legs forwards and the rear legs backwards, so the initial posture of Table II
  (theta1 = -60 deg for the front and rear legs, 0 for the middle ones) is the usual splayed
  hexapod stance.
- theta2 (femur, horizontal axis): positive lifts the leg.
- theta3 (tibia, horizontal axis): negative folds the tibia down; at theta2 = 30 deg,
  theta3 = -125 deg the tibia points nearly straight down.

Every robot geom collides with the terrain (``contact="body"``, the default): the torso box, the
coxa, femur and tibia capsules and the sphere feet, so that rocks trip the legs and can
high-centre the body; no robot geom collides with another (no self-collision). ``contact="feet"``
keeps only the feet, a lighter model for speed studies and plumbing tests. ``collider="proxies"``
lets spheres (:data:`PROXIES`, :mod:`trgo_jax.robots.proxies`) carry the torso's and the leg
segments' contact in place of the box and capsules, which MJX-JAX's heightfield collider makes
expensive; ``trgo_jax.sim.pick_collider`` chooses it for MJX-JAX. The contact counts are
bounded per backend (MJX-JAX keeps the deepest ``trgo_jax.sim.mjx_jax.MJX_MAX_CONTACTS``, MuJoCo
Warp's buffer holds ``trgo_jax.sim.warp.WARP_CONTACTS_PER_WORLD`` a world; C MuJoCo caps
a heightfield pair at ``mjMAXCONPAIR``). Contact sensors count the robot's contacts and each
foot's (``SENSOR_TOUCH``), from which ``trgo_jax.objectives`` derives how long a non-foot part
touched the terrain.

The terrain heightfield and its placement are the arena's (:mod:`trgo_jax.robots.arena`).

Servos (:data:`SERVOS`, :class:`trgo_jax.robots.arena.Servos`): MuJoCo ``position`` actuators (the
paper's PID) with ``KP`` N m/rad, torque limit ``FORCE_LIMIT`` N m, and joint damping ``DAMPING``
N m s/rad acting as the derivative term.

Gait: joint ``j = 3 * (leg - 1) + k`` (``k = 0`` coxa theta1, ``1`` femur theta2, ``2`` tibia
theta3) follows ``a_j sin(omega t + p_j) + d_j`` clipped to the joint range; a decision vector
``u (54,)`` holds the amplitudes ``u[0:18]``, phases ``u[18:36]`` and offsets ``u[36:54]``
(:mod:`trgo_jax.robots.sinusoid`). The alternating tripod (:func:`tripod`) is the template that
random gaits are drawn around (:func:`sample`).
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

import trgo_jax.robots.arena as arena
from trgo_jax.robots import proxies
from trgo_jax.robots.base import Robot
from trgo_jax.robots.sinusoid import SinusoidalGait

TORSO_SIZE = (0.72, 0.42, 0.10)  # m, Table I
TORSO_MASS = 5.2  # kg
LEG_MASS = 0.9  # kg per leg: coxa 0.3, femur 0.3, tibia 0.25, foot 0.05
COXA_LEN, FEMUR_LEN, TIBIA_LEN = 0.06, 0.12, 0.16  # m
FOOT_RADIUS = 0.022  # m: below half a terrain cell (4.7 cm), so MJX collides each foot with a 2x2 cell subgrid (8 prisms) instead of 3x3 (18)
HIP_X = (0.30, 0.0, -0.30)  # front, middle, rear

SERVOS = arena.Servos(kp=60.0, force_limit=15.0, damping=1.5, armature=0.02)
KP, FORCE_LIMIT, DAMPING, ARMATURE = SERVOS.kp, SERVOS.force_limit, SERVOS.damping, SERVOS.armature

# Contact proxies (collider="proxies"): 6 spheres a leg (hip, coxa-femur joint, femur middle, knee,
# a third and two thirds down the tibia; the foot covers the tibia's end) and 25 under the torso's
# bottom face (22 on its border, 3 inside), 67 spheres with the feet, each within one 2 x 2 cell
# subgrid of MJX-JAX's heightfield collider on 4.7 cm cells. A tibia swept into a rock stops
# within 4 mm of where its capsule does in C MuJoCo (one sphere mid-tibia: 8 mm); denser layouts
# rank gaits no better in C MuJoCo and cost MJX-JAX in proportion to the spheres
# (docs/simulation.md).
PROXIES = proxies.ProxyLayout(capsule_pitch=0.07, box_radius=0.02, box_edge_pitch=0.1, box_interior_pitch=0.2)

TIMESTEP = 0.005  # s
FRICTION = 1.0

# Tilt beyond which the torso counts as rolled over (ROBOT.fall_tilt_deg).
FALL_TILT_DEG = 60.0


# Gait (paper Table II), per joint of one leg (coxa, femur, tibia), degrees.
N_LEGS = 6
_DEG = np.pi / 180.0
JOINT_RANGE_DEG = np.array([[-60.0, 20.0], [-20.0, 40.0], [-140.0, -85.0]])
GAIT = SinusoidalGait.per_leg(JOINT_RANGE_DEG, N_LEGS)
N_JOINTS, N_PARAMS = GAIT.n_joints, GAIT.n_params  # 18, 54
JOINT_LO, JOINT_HI = GAIT.lo, GAIT.hi  # (18,) radians
AMP_MAX = GAIT.amp_max
JOINTS = tuple(f"leg{leg}_{part}" for leg in range(1, N_LEGS + 1) for part in ("coxa", "femur", "tibia"))
"""Joint names in actuator order (leg-major, coxa-femur-tibia)."""

# Initial posture (Table II): theta1 = -60 deg except the middle legs 3 and 4 (0 deg),
# theta2 = 30 deg, theta3 = -125 deg.
INITIAL_POSTURE = np.array(
    [[0.0 if leg in (3, 4) else -60.0, 30.0, -125.0] for leg in range(1, N_LEGS + 1)]
).reshape(-1) * _DEG

# Tripod groups: {front and rear of one side, middle of the other}, half a period apart.
TRIPOD_A = (1, 4, 5)
TRIPOD_B = (2, 3, 6)

decode = GAIT.decode  # (..., 54) -> (amp, phase, offset), each (..., 18) radians
encode = GAIT.encode


def targets(amp, phase, offset, omega: float, t, xp=jnp):
    """``a sin(omega t + p) + d`` clipped to the joint range; ``t`` broadcasts against ``(..., 18)``."""
    return GAIT.joint_targets(amp, phase, offset, omega, t, xp=xp)


def tripod(
    coxa_amp_deg: float = 20.0,
    femur_amp_deg: float = 15.0,
    coxa_mid_deg: float = -25.0,
    coxa_outer_deg: float = -35.0,
    femur_deg: float = 25.0,
    tibia_deg: float = -110.0,
) -> np.ndarray:
    """The alternating-tripod template as a unit-box vector ``(54,)``.

    Group A (legs 1, 4, 5) has phase 0, group B (legs 2, 3, 6) phase pi. The femur lifts while
    ``sin(omega t + group phase) > 0``; the coxa leads it by a quarter period so that the lifted
    foot swings forward (+x) and the planted foot pushes back. The coxa's sign convention (module
    docstring) makes negative theta1 swing the front and middle feet forward and the rear feet
    backward, hence the per-leg coxa phase.
    """
    amp = np.zeros(N_JOINTS)
    phase = np.zeros(N_JOINTS)
    offset = np.zeros(N_JOINTS)
    for leg in range(1, N_LEGS + 1):
        j = 3 * (leg - 1)
        group = 0.0 if leg in TRIPOD_A else np.pi
        # +1 where increasing theta1 moves the foot towards +x (rear legs), -1 otherwise.
        s = 1.0 if leg in (5, 6) else -1.0
        amp[j] = coxa_amp_deg * _DEG
        phase[j] = group - s * np.pi / 2.0
        offset[j] = (coxa_mid_deg if leg in (3, 4) else coxa_outer_deg) * _DEG
        amp[j + 1] = femur_amp_deg * _DEG
        phase[j + 1] = group
        offset[j + 1] = femur_deg * _DEG
        amp[j + 2] = 0.0
        phase[j + 2] = 0.0
        offset[j + 2] = tibia_deg * _DEG
    return encode(amp, phase, offset)


def standing() -> np.ndarray:
    """All amplitudes zero, offsets at the initial posture of Table II: the robot must stand still."""
    return encode(np.zeros(N_JOINTS), np.zeros(N_JOINTS), INITIAL_POSTURE)


def sample(key: jax.Array, n: int, mode: str = "tripod", sigma: float = 0.15) -> np.ndarray:
    """Seeded random gaits ``(n, 54)`` in the unit box.

    ``mode="tripod"`` (or ``"template"``): the tripod template plus isotropic Gaussian noise of
    standard deviation ``sigma`` in unit-box coordinates; amplitudes and offsets are clipped to
    ``[0, 1]``, phases wrap around (they are periodic). ``mode="uniform"``: uniform in the box.
    """
    if mode not in SAMPLE_MODES:
        raise ValueError(f"unknown sampling mode {mode!r}; allowed: {', '.join(map(repr, SAMPLE_MODES))}")
    return GAIT.sample(key, n, tripod(), mode="uniform" if mode == "uniform" else "template", sigma=sigma)


SAMPLE_MODES = ("tripod", "template", "uniform")


def _leg_xml(leg: int, foot_radius: float = FOOT_RADIUS, contact: str = "body") -> str:
    side = "L" if leg % 2 == 1 else "R"
    row = (leg - 1) // 2  # 0 front, 1 middle, 2 rear
    y = TORSO_SIZE[1] / 2.0 * (1.0 if side == "L" else -1.0)
    yaw = 90.0 if side == "L" else -90.0
    # Coxa axis sign: negative theta1 swings the foot forwards for front/middle legs, backwards for
    # rear legs; on the left a positive rotation about +z swings the foot backwards, on the right
    # forwards.
    forward_is_negative = row in (0, 1)
    if side == "L":
        coxa_axis = 1.0 if forward_is_negative else -1.0
    else:
        coxa_axis = -1.0 if forward_is_negative else 1.0
    lo, hi = JOINT_RANGE_DEG[:, 0], JOINT_RANGE_DEG[:, 1]
    n = f"leg{leg}"
    body = 1 if contact == "body" else 0  # contype of the coxa, femur and tibia capsules
    return f"""
    <body name="{n}_hip" pos="{HIP_X[row]} {y} 0" euler="0 0 {yaw}">
      <joint name="{n}_coxa" axis="0 0 {coxa_axis}" range="{lo[0]} {hi[0]}"/>
      <geom name="{n}_coxa_geom" type="capsule" fromto="0 0 0 {COXA_LEN} 0 0" size="0.02" mass="0.3"
            contype="{body}" conaffinity="0" condim="3" friction="{FRICTION} 0.005 0.0001" rgba="0.3 0.3 0.35 1"/>
      <body name="{n}_femur" pos="{COXA_LEN} 0 0">
        <joint name="{n}_femur" axis="0 -1 0" range="{lo[1]} {hi[1]}"/>
        <geom name="{n}_femur_geom" type="capsule" fromto="0 0 0 {FEMUR_LEN} 0 0" size="0.018"
              mass="0.3" contype="{body}" conaffinity="0" condim="3" friction="{FRICTION} 0.005 0.0001"
              rgba="0.8 0.5 0.1 1"/>
        <body name="{n}_tibia" pos="{FEMUR_LEN} 0 0">
          <joint name="{n}_tibia" axis="0 -1 0" range="{lo[2]} {hi[2]}"/>
          <geom name="{n}_tibia_geom" type="capsule" fromto="0 0 0 {TIBIA_LEN} 0 0" size="0.015"
                mass="0.25" contype="{body}" conaffinity="0" condim="3" friction="{FRICTION} 0.005 0.0001"
                rgba="0.8 0.5 0.1 1"/>
          <geom name="{n}_foot" type="sphere" pos="{TIBIA_LEN} 0 0" size="{foot_radius}" mass="0.05"
                contype="1" conaffinity="0" condim="3" friction="{FRICTION} 0.005 0.0001"
                rgba="0.1 0.1 0.1 1"/>
        </body>
      </body>
    </body>"""


def mjcf(half_size: float, grid: int, torso_z: float = 0.3, solver_iterations: int = 100,
         ls_iterations: int = 50, timestep: float = TIMESTEP, solver: str = "Newton",
         cone: str = "pyramidal", joint_limits: bool = True, foot_radius: float = FOOT_RADIUS,
         max_contacts: int | None = None, terrains: int = 1, contact: str = "body") -> str:
    """The MJCF text of the hexapod on a ``grid x grid`` heightfield spanning ``[-half, half]^2``.

    ``max_contacts``: MJX's ``max_contact_points`` (the deepest contacts kept, of the 4 per foot
    MJX's sphere-heightfield collision emits); C MuJoCo ignores it.

    ``terrains`` > 1: the same number of heightfields of this grid, the first in place and the
    others parked out of reach (:mod:`trgo_jax.robots.arena`)."""
    arena.check_options(solver, cone, max_contacts, terrains, contact)
    legs = "".join(_leg_xml(leg, foot_radius, contact) for leg in range(1, N_LEGS + 1))
    return arena.mjcf_document(
        "trgo_hexapod",
        options=arena.options_xml(timestep, solver, cone, solver_iterations, ls_iterations, max_contacts),
        joint_defaults=SERVOS.joint_defaults(limited=joint_limits),
        terrain=arena.terrain_xml(half_size, grid, FRICTION, terrains), torso_z=torso_z,
        torso_geom=arena.torso_box(TORSO_SIZE, TORSO_MASS, contact, FRICTION, "0.2 0.35 0.6 1"),
        legs=legs, actuators=SERVOS.actuators_xml(JOINTS, JOINT_LO, JOINT_HI), home=INITIAL_POSTURE,
        feet=[f"leg{leg}_foot" for leg in range(1, N_LEGS + 1)])


# Sensor layout in sensordata (arena.sensor_layout): accelerometer (3), framequat wxyz (4), torso
# position (3), then contact counts: every robot-terrain contact (1), each foot's (6). Their
# difference counts the contacts of the torso, coxa, femur and tibia geoms (objectives.body_contact).
SENSORS = arena.sensor_layout(N_LEGS)
SENSOR_ACC, SENSOR_QUAT, SENSOR_POS, SENSOR_TOUCH = SENSORS.acc, SENSORS.quat, SENSORS.pos, SENSORS.touch
N_SENSOR = SENSORS.n_sensor  # 17


@functools.lru_cache(maxsize=4)
def standing_height(half_size: float, grid: int, foot_radius: float = FOOT_RADIUS) -> float:
    """Torso height (m above z = 0) at which the initial posture's lowest foot just touches z = 0."""
    return arena.standing_height(mjcf(half_size, grid, torso_z=1.0, foot_radius=foot_radius), INITIAL_POSTURE,
                                 [f"leg{leg}_foot" for leg in range(1, N_LEGS + 1)], foot_radius)


def build_model(terrain, solver_iterations: int = 100, ls_iterations: int = 50,
                timestep: float = TIMESTEP, solver: str = "Newton", cone: str = "pyramidal",
                joint_limits: bool = True, foot_radius: float = FOOT_RADIUS,
                max_contacts: int | None = None, terrains: int = 1, contact: str = "body",
                collider: str = "exact",
                proxy_layout: proxies.ProxyLayout | None = None) -> mujoco.MjModel:
    """The hexapod on ``terrain`` (a :class:`trgo_jax.terrains.Terrain` or anything with
    ``heights (R, C)`` in metres and ``half_size``), as a compiled ``mujoco.MjModel``.

    The keyframe ``home`` holds the initial posture of Table II with the torso at the centre
    standing on z = 0; :func:`initial_qpos` lifts it above the terrain (:func:`start_ground`).

    ``solver``, ``cone``, ``joint_limits``, ``foot_radius``, ``max_contacts`` (MJX only): physics variants
    for speed studies (the servo's
    ``ctrlrange`` keeps the targets in the joint range either way); defaults are the reference.

    ``terrains`` > 1: room for that many terrains of this grid, ``terrain`` in the first slot
    (:func:`mjcf`; fill the others with :func:`set_slot_heights`).

    ``collider``: ``"exact"`` (the geoms above collide) or ``"proxies"`` (spheres laid out by
    ``proxy_layout``, default :data:`PROXIES`, collide in place of the torso box and the leg
    capsules: :mod:`trgo_jax.robots.proxies`). ``proxy_layout`` is for layout studies and not
    among ``ROBOT.physics_options`` (no config sets it): a study binds it into a robot of its own,
    ``dataclasses.replace(ROBOT, build_model=functools.partial(build_model, proxy_layout=L))``.
    """
    heights, half = arena.terrain_heights(terrain)
    grid = heights.shape[0]
    # The keyframe stands on z = 0 for every terrain; initial_qpos() lifts it above the terrain.
    # (key_qpos is a static field of an MJX model: a terrain-dependent value would recompile.)
    z0 = standing_height(half, grid, foot_radius)
    m = arena.compile_model(
        mjcf(half, grid, torso_z=z0, solver_iterations=solver_iterations, ls_iterations=ls_iterations,
             timestep=timestep, solver=solver, cone=cone, joint_limits=joint_limits,
             foot_radius=foot_radius, max_contacts=max_contacts, terrains=terrains, contact=contact),
        collider, PROXIES if proxy_layout is None else proxy_layout)
    arena.fill_heights(m, heights)
    return m


START_FOOTPRINT = (0.6, 0.6)  # m, half-extents around the centre that the feet may cover


def start_ground(heights: np.ndarray, half: float) -> float:
    """Highest terrain point under the robot's footprint at the start (m)."""
    return arena.start_ground(heights, half, START_FOOTPRINT)


def initial_qpos(m: mujoco.MjModel) -> np.ndarray:
    """The initial generalised position: keyframe ``home`` (torso at the centre, Table II joint
    angles) lifted by :func:`start_ground` of the model's terrain.

    """
    return arena.lifted_keyframe(m, START_FOOTPRINT)


def initial_data(m: mujoco.MjModel) -> mujoco.MjData:
    """``MjData`` at :func:`initial_qpos`, forward kinematics done."""
    return ROBOT.initial_data(m)


def actuator_order_ok(m: mujoco.MjModel) -> bool:
    """Actuator ``i`` drives joint ``i`` of the gait layout (leg-major, coxa-femur-tibia)."""
    for i in range(m.nu):
        leg, k = divmod(i, 3)
        name = f"leg{leg + 1}_{('coxa', 'femur', 'tibia')[k]}"
        if m.actuator_trnid[i, 0] != mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name):
            return False
    return True


ROBOT = Robot(
    name="hexapod", n_params=N_PARAMS, n_actuators=N_JOINTS, build_model=build_model, targets=GAIT.targets,
    initial_qpos=initial_qpos, sensors=SENSORS, sample=sample, template=tripod, standing=standing,
    fall_tilt_deg=FALL_TILT_DEG, timestep=TIMESTEP,
    physics_options=("solver", "cone", "joint_limits", "foot_radius", "max_contacts", "contact", "collider"),
    sample_modes=SAMPLE_MODES,
)
