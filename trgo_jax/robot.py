"""The 18-DOF hexapod (SPEC section 1, paper Tables I and II), built in code as MJCF.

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
keeps only the feet, a lighter model for speed studies and plumbing tests. The contact counts are
bounded per backend (``trgo_jax.sim.mjx_backend``: MJX-JAX keeps the deepest
``MJX_MAX_CONTACTS``, MuJoCo Warp's buffer holds ``WARP_CONTACTS_PER_WORLD`` a world; C MuJoCo caps
a heightfield pair at ``mjMAXCONPAIR``). Contact sensors count the robot's contacts and each
foot's (``SENSOR_TOUCH``), from which ``trgo_jax.objectives`` derives how long a non-foot part
touched the terrain.

The terrain is one heightfield of a fixed grid and fixed placement for every terrain: the
heightfield geom sits at z = -HFIELD_OFFSET and MuJoCo's normalised data is
``(heights + HFIELD_OFFSET) / HFIELD_Z``, so terrains of heights in
``[-HFIELD_OFFSET, HFIELD_Z - HFIELD_OFFSET]`` metres differ only in ``hfield_data``. That is what
lets MJX switch terrain without recompiling, and it avoids moving a geom after compilation
(ignored by C MuJoCo, honoured by MJX; MJX-NOTES.md).

Servos: MuJoCo ``position`` actuators (the paper's PID) with ``KP`` N m/rad, torque limit
``FORCE_LIMIT`` N m, and joint damping ``DAMPING`` N m s/rad acting as the derivative term.
"""

from __future__ import annotations

import functools

import mujoco
import numpy as np

from trgo_jax import gait

TORSO_SIZE = (0.72, 0.42, 0.10)  # m, Table I
TORSO_MASS = 5.2  # kg
LEG_MASS = 0.9  # kg per leg: coxa 0.3, femur 0.3, tibia 0.25, foot 0.05
COXA_LEN, FEMUR_LEN, TIBIA_LEN = 0.06, 0.12, 0.16  # m
FOOT_RADIUS = 0.022  # m: below half a terrain cell (4.7 cm), so MJX collides each foot with a 2x2 cell subgrid (8 prisms) instead of 3x3 (18)
HIP_X = (0.30, 0.0, -0.30)  # front, middle, rear

KP = 60.0  # N m / rad
FORCE_LIMIT = 15.0  # N m
DAMPING = 1.5  # N m s / rad
ARMATURE = 0.02  # kg m^2

TIMESTEP = 0.005  # s
FRICTION = 1.0

HFIELD_Z = 1.6  # m, elevation range of the heightfield
HFIELD_OFFSET = 0.6  # m, how far below z = 0 the heightfield's zero lies
HFIELD_BASE = 0.1  # m, thickness of the heightfield's base box

# How far below its place a heightfield of a multi-terrain model waits (m): beyond the reach of a
# robot on the terrain in place (and of the simulators' bounding volumes).
PARK_DEPTH = 100.0

# Tilt beyond which the torso counts as rolled over (the default of objectives.evaluate_samples).
FALL_TILT_DEG = 60.0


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
    lo, hi = gait.JOINT_RANGE_DEG[:, 0], gait.JOINT_RANGE_DEG[:, 1]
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


def _actuators_xml() -> str:
    rows = []
    for leg in range(1, gait.N_LEGS + 1):
        for k, part in enumerate(("coxa", "femur", "tibia")):
            lo, hi = np.deg2rad(gait.JOINT_RANGE_DEG[k])
            # ctrlrange is taken as given (radians) even under angle="degree" (MJX-NOTES.md).
            rows.append(
                f'<position name="leg{leg}_{part}_servo" joint="leg{leg}_{part}" kp="{KP}" '
                f'ctrlrange="{lo:.6f} {hi:.6f}" forcerange="{-FORCE_LIMIT} {FORCE_LIMIT}"/>'
            )
    return "\n    ".join(rows)


SOLVERS = ("Newton", "CG")
CONTACTS = ("body", "feet")  # which robot geoms collide with the terrain: all of them, or the feet
CONES = ("pyramidal", "elliptic")


def mjcf(half_size: float, grid: int, torso_z: float = 0.3, solver_iterations: int = 100,
         ls_iterations: int = 50, timestep: float = TIMESTEP, solver: str = "Newton",
         cone: str = "pyramidal", joint_limits: bool = True, foot_radius: float = FOOT_RADIUS,
         max_contacts: int | None = None, terrains: int = 1, contact: str = "body") -> str:
    """The MJCF text of the hexapod on a ``grid x grid`` heightfield spanning ``[-half, half]^2``.

    ``max_contacts``: MJX's ``max_contact_points`` (the deepest contacts kept, of the 4 per foot
    MJX's sphere-heightfield collision emits); C MuJoCo ignores it.

    ``terrains`` > 1: the same number of heightfields of this grid (geoms ``terrain``,
    ``terrain_1``, ...), the first in place and the others parked ``PARK_DEPTH`` below it, out of
    reach: a batched simulator that can vary ``geom_pos`` per world but not ``hfield_data``
    (MuJoCo Warp) moves one of them into place per world (:func:`terrain_slots`)."""
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
    if cone not in CONES:
        raise ValueError(f"cone must be one of {CONES}, got {cone!r}")
    if max_contacts is not None and not (isinstance(max_contacts, int) and max_contacts >= 1):
        raise ValueError(f"max_contacts must be a positive integer or None, got {max_contacts!r}")
    if not (isinstance(terrains, int) and terrains >= 1):
        raise ValueError(f"terrains must be a positive integer, got {terrains!r}")
    if contact not in CONTACTS:
        raise ValueError(f"contact must be one of {CONTACTS}, got {contact!r}")
    custom = ("" if max_contacts is None else
              f'\n  <custom><numeric name="max_contact_points" data="{max_contacts}"/></custom>')
    legs = "".join(_leg_xml(leg, foot_radius, contact) for leg in range(1, gait.N_LEGS + 1))
    sx, sy, sz = (s / 2.0 for s in TORSO_SIZE)
    hfield = f'nrow="{grid}" ncol="{grid}" size="{half_size} {half_size} {HFIELD_Z} {HFIELD_BASE}"'
    ground = f'contype="0" conaffinity="1" condim="3" friction="{FRICTION} 0.005 0.0001" rgba="0.45 0.6 0.35 1"'
    parked = range(1, terrains)
    more_assets = "".join(f'\n    <hfield name="terrain_{k}" {hfield}/>' for k in parked)
    more_geoms = "".join(f'\n    <geom name="terrain_{k}" type="hfield" hfield="terrain_{k}" '
                         f'pos="0 0 {-HFIELD_OFFSET - PARK_DEPTH}" {ground}/>' for k in parked)
    feet_sensors = "\n    ".join(f'<contact name="touch_foot{leg}" geom1="leg{leg}_foot" data="found" num="1"/>'
                                  for leg in range(1, gait.N_LEGS + 1))
    return f"""
<mujoco model="trgo_hexapod">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="{timestep}" integrator="implicitfast" cone="{cone}" solver="{solver}"
          iterations="{solver_iterations}" ls_iterations="{ls_iterations}"/>{custom}
  <default>
    <joint damping="{DAMPING}" armature="{ARMATURE}" limited="{'true' if joint_limits else 'false'}"/>
  </default>
  <asset>
    <hfield name="terrain" {hfield}/>{more_assets}
  </asset>
  <worldbody>
    <light pos="0 0 4" dir="0 0 -1" directional="true"/>
    <geom name="terrain" type="hfield" hfield="terrain" pos="0 0 {-HFIELD_OFFSET}"
          {ground}/>{more_geoms}
    <body name="torso" pos="0 0 {torso_z}">
      <freejoint name="root"/>
      <geom name="torso_geom" type="box" size="{sx} {sy} {sz}" mass="{TORSO_MASS}"
            contype="{1 if contact == 'body' else 0}" conaffinity="0" condim="3"
            friction="{FRICTION} 0.005 0.0001" rgba="0.2 0.35 0.6 1"/>
      <site name="imu" pos="0 0 0"/>{legs}
    </body>
  </worldbody>
  <actuator>
    {_actuators_xml()}
  </actuator>
  <keyframe>
    <key name="home" qpos="0 0 {torso_z} 1 0 0 0 {' '.join(f'{q:.9f}' for q in gait.INITIAL_POSTURE)}"/>
  </keyframe>
  <sensor>
    <accelerometer name="imu_acc" site="imu"/>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <framepos name="torso_pos" objtype="site" objname="imu"/>
    <contact name="touch_robot" data="found" num="1"/>
    {feet_sensors}
  </sensor>
</mujoco>
"""


# Sensor layout in sensordata: accelerometer (3), framequat wxyz (4), torso position (3), then
# contact counts: every robot-terrain contact (1), each foot's (6). Their difference counts the
# contacts of the torso, coxa, femur and tibia geoms (objectives.body_contact).
SENSOR_ACC = slice(0, 3)
SENSOR_QUAT = slice(3, 7)
SENSOR_POS = slice(7, 10)
SENSOR_TOUCH = slice(10, 17)
N_SENSOR = 17


@functools.lru_cache(maxsize=4)
def standing_height(half_size: float, grid: int, foot_radius: float = FOOT_RADIUS) -> float:
    """Torso height (m above z = 0) at which the initial posture's lowest foot just touches z = 0."""
    m = mujoco.MjModel.from_xml_string(mjcf(half_size, grid, torso_z=1.0, foot_radius=foot_radius))
    d = mujoco.MjData(m)
    d.qpos[7:] = gait.INITIAL_POSTURE
    mujoco.mj_kinematics(m, d)
    feet = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"leg{leg}_foot") for leg in range(1, 7)]
    lowest = min(d.geom_xpos[g][2] for g in feet) - foot_radius
    return 1.0 - lowest + 0.002


def build_model(terrain, solver_iterations: int = 100, ls_iterations: int = 50,
                timestep: float = TIMESTEP, solver: str = "Newton", cone: str = "pyramidal",
                joint_limits: bool = True, foot_radius: float = FOOT_RADIUS,
                max_contacts: int | None = None, terrains: int = 1, contact: str = "body") -> mujoco.MjModel:
    """The hexapod on ``terrain`` (a :class:`trgo_jax.terrains.Terrain` or anything with
    ``heights (R, C)`` in metres and ``half_size``), as a compiled ``mujoco.MjModel``.

    The keyframe ``home`` holds the initial posture of Table II with the torso at the centre
    standing on z = 0; :func:`initial_qpos` lifts it above the terrain (:func:`start_ground`).

    ``solver``, ``cone``, ``joint_limits``, ``foot_radius``, ``max_contacts`` (MJX only): physics variants
    for speed studies (the servo's
    ``ctrlrange`` keeps the targets in the joint range either way); defaults are the reference.

    ``terrains`` > 1: room for that many terrains of this grid, ``terrain`` in the first slot
    (:func:`mjcf`; fill the others with :func:`set_slot_heights`).
    """
    heights = np.asarray(terrain.heights, dtype=np.float64)
    if heights.ndim != 2 or heights.shape[0] != heights.shape[1]:
        raise ValueError(f"terrain heights must be a square 2-D grid, got shape {heights.shape}")
    lo, hi = -HFIELD_OFFSET, HFIELD_Z - HFIELD_OFFSET
    if not np.all(np.isfinite(heights)) or heights.min() < lo or heights.max() > hi:
        raise ValueError(f"terrain heights must be finite and within [{lo}, {hi}] m")
    grid = heights.shape[0]
    half = float(terrain.half_size)
    # The keyframe stands on z = 0 for every terrain; initial_qpos() lifts it above the terrain.
    # (key_qpos is a static field of an MJX model: a terrain-dependent value would recompile.)
    z0 = standing_height(half, grid, foot_radius)
    m = mujoco.MjModel.from_xml_string(
        mjcf(half, grid, torso_z=z0, solver_iterations=solver_iterations, ls_iterations=ls_iterations,
             timestep=timestep, solver=solver, cone=cone, joint_limits=joint_limits,
             foot_radius=foot_radius, max_contacts=max_contacts, terrains=terrains, contact=contact)
    )
    # Normalised elevation, row r at y = -half + r * cell (MuJoCo's hfield layout).
    n = grid * grid
    m.hfield_data[:n] = ((heights + HFIELD_OFFSET) / HFIELD_Z).astype(np.float32).ravel()
    for k in range(1, terrains):  # until filled, every slot holds the first terrain
        m.hfield_data[k * n:(k + 1) * n] = m.hfield_data[:n]
    return m


def set_slot_heights(m: mujoco.MjModel, slot: int, hfield_data: np.ndarray) -> None:
    """Put a terrain (the ``hfield_data`` of a one-terrain model of the same grid) into ``slot``
    of a multi-terrain model."""
    n = int(m.hfield_nrow[0] * m.hfield_ncol[0])
    if not 0 <= slot < m.nhfield or np.size(hfield_data) != n:
        raise ValueError(f"slot must be in [0, {m.nhfield}) and the data of {n} points, "
                         f"got slot {slot} and {np.size(hfield_data)} points")
    m.hfield_data[slot * n:(slot + 1) * n] = np.ravel(hfield_data)


def terrain_slots(m: mujoco.MjModel) -> np.ndarray:
    """``geom_pos`` of a multi-terrain model (:func:`mjcf`) with each slot's terrain in place:
    ``(nhfield, ngeom, 3)``, row ``k`` has heightfield ``k`` at the terrain's place and every other
    heightfield parked below it."""
    geoms = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "terrain" if k == 0 else f"terrain_{k}")
             for k in range(m.nhfield)]
    pos = np.repeat(np.asarray(m.geom_pos)[None], m.nhfield, axis=0)
    for k in range(m.nhfield):
        for j, g in enumerate(geoms):
            pos[k, g] = (0.0, 0.0, -HFIELD_OFFSET - (0.0 if j == k else PARK_DEPTH))
    return pos


START_FOOTPRINT = (0.6, 0.6)  # m, half-extents around the centre that the feet may cover


def start_ground(heights: np.ndarray, half: float) -> float:
    """Highest terrain point under the robot's footprint at the start (m).

    The robot is dropped from there, so that on a slope no foot starts inside the terrain (a
    sphere started deep inside a heightfield prism stays stuck); on flat ground this is 0.
    """
    g = heights.shape[0]
    coords = np.linspace(-half, half, g)
    rows = np.abs(coords) <= START_FOOTPRINT[1]
    cols = np.abs(coords) <= START_FOOTPRINT[0]
    return float(heights[np.ix_(rows, cols)].max())


def model_heights(m: mujoco.MjModel) -> np.ndarray:
    """The terrain heights (m, world z) held in a model built by :func:`build_model` (its first
    slot, for a multi-terrain model)."""
    nrow, ncol = int(m.hfield_nrow[0]), int(m.hfield_ncol[0])
    return m.hfield_data[:nrow * ncol].reshape(nrow, ncol).astype(np.float64) * HFIELD_Z - HFIELD_OFFSET


def initial_qpos(m: mujoco.MjModel) -> np.ndarray:
    """The initial generalised position: keyframe ``home`` (torso at the centre, Table II joint
    angles) lifted by :func:`start_ground` of the model's terrain.

    (Not ``qpos0``: for hinges that is the reference angle, so changing it would move the zero.)
    """
    q = np.array(m.key_qpos[0])
    q[2] += start_ground(model_heights(m), float(m.hfield_size[0, 0]))
    return q


def initial_data(m: mujoco.MjModel) -> mujoco.MjData:
    """``MjData`` at :func:`initial_qpos`, forward kinematics done."""
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    d.qpos[:] = initial_qpos(m)
    mujoco.mj_forward(m, d)
    return d


def actuator_order_ok(m: mujoco.MjModel) -> bool:
    """Actuator ``i`` drives joint ``i`` of the gait layout (leg-major, coxa-femur-tibia)."""
    for i in range(m.nu):
        leg, k = divmod(i, 3)
        name = f"leg{leg + 1}_{('coxa', 'femur', 'tibia')[k]}"
        if m.actuator_trnid[i, 0] != mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name):
            return False
    return True
