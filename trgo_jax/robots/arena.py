"""The scene every robot stands in: one terrain heightfield of a fixed placement, and the MJCF
options shared by the robots built in code.

The terrain is one heightfield of a fixed grid and fixed placement for every terrain: the
heightfield geom sits at z = -HFIELD_OFFSET and MuJoCo's normalised data is
``(heights + HFIELD_OFFSET) / HFIELD_Z``, so terrains of heights in
``[-HFIELD_OFFSET, HFIELD_Z - HFIELD_OFFSET]`` metres differ only in ``hfield_data``. That is what
lets MJX switch terrain without recompiling, and it avoids moving a geom after compilation
(ignored by C MuJoCo, which precomputes ``geom_sameframe``; honoured by MJX).

A model may hold several terrains of one grid (``terrains`` > 1: geoms ``terrain``,
``terrain_1``, ...), the first in place and the others parked ``PARK_DEPTH`` below it, out of
reach: a batched simulator that can vary ``geom_pos`` per world but not ``hfield_data`` (MuJoCo
Warp) moves one of them into place per world (:func:`terrain_slots`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import mujoco
import numpy as np

from trgo_jax.robots import proxies
from trgo_jax.robots.base import SensorLayout

HFIELD_Z = 1.6  # m, elevation range of the heightfield
HFIELD_OFFSET = 0.6  # m, how far below z = 0 the heightfield's zero lies
HFIELD_BASE = 0.1  # m, thickness of the heightfield's base box
# How far below its place a heightfield of a multi-terrain model waits (m): beyond the reach of a
# robot on the terrain in place (and of the simulators' bounding volumes).
PARK_DEPTH = 100.0

SOLVERS = ("Newton", "CG")
CONTACTS = ("body", "feet")  # which robot geoms collide with the terrain: all of them, or the feet
CONES = ("pyramidal", "elliptic")
# which geoms carry the robot's terrain contact: the robot's own ("exact"), or spheres standing for
# its capsules and boxes (trgo_jax.robots.proxies), cheap for MJX-JAX's heightfield collider
COLLIDERS = ("exact", "proxies")


def check_options(solver: str, cone: str, max_contacts, terrains, contact: str) -> None:
    """ValueError naming the first option outside its allowed values."""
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


def compile_model(xml: str, collider: str = "exact",
                  layout: proxies.ProxyLayout = proxies.ProxyLayout()) -> mujoco.MjModel:
    """``xml`` compiled with the robot's own geoms colliding (``"exact"``) or with sphere proxies
    laid out by ``layout`` in place of its colliding capsules and boxes (``"proxies"``)."""
    if collider not in COLLIDERS:
        raise ValueError(f"collider must be one of {COLLIDERS}, got {collider!r}")
    if collider == "exact":
        return mujoco.MjModel.from_xml_string(xml)
    return proxies.compile_with_proxies(xml, layout)


def options_xml(timestep: float, solver: str, cone: str, solver_iterations: int, ls_iterations: int,
                max_contacts: int | None) -> str:
    """The ``<option>`` element, and MJX's ``max_contact_points`` (the deepest contacts kept; C
    MuJoCo ignores it) when given."""
    custom = ("" if max_contacts is None else
              f'\n  <custom><numeric name="max_contact_points" data="{max_contacts}"/></custom>')
    return f"""<option timestep="{timestep}" integrator="implicitfast" cone="{cone}" solver="{solver}"
          iterations="{solver_iterations}" ls_iterations="{ls_iterations}"/>{custom}"""


def terrain_xml(half_size: float, grid: int, friction: float, terrains: int = 1) -> tuple[str, str]:
    """``(assets, geoms)``: the MJCF of ``terrains`` heightfields of a ``grid x grid`` field over
    ``[-half, half]^2``, the first in place and the others parked below it."""
    hfield = f'nrow="{grid}" ncol="{grid}" size="{half_size} {half_size} {HFIELD_Z} {HFIELD_BASE}"'
    ground = f'contype="0" conaffinity="1" condim="3" friction="{friction} 0.005 0.0001" rgba="0.45 0.6 0.35 1"'
    parked = range(1, terrains)
    assets = f'<hfield name="terrain" {hfield}/>' + "".join(
        f'\n    <hfield name="terrain_{k}" {hfield}/>' for k in parked)
    geoms = f'<geom name="terrain" type="hfield" hfield="terrain" pos="0 0 {-HFIELD_OFFSET}"\n          {ground}/>' + "".join(
        f'\n    <geom name="terrain_{k}" type="hfield" hfield="terrain_{k}" '
        f'pos="0 0 {-HFIELD_OFFSET - PARK_DEPTH}" {ground}/>' for k in parked)
    return assets, geoms


def sensor_layout(n_feet: int) -> SensorLayout:
    """The ``sensordata`` layout of :func:`mjcf_document`'s sensors: accelerometer (3), framequat
    w x y z (4), torso position (3), then contact counts: every robot-terrain contact (1) and each
    foot's (``n_feet``)."""
    return SensorLayout(acc=slice(0, 3), quat=slice(3, 7), pos=slice(7, 10), touch=slice(10, 11 + n_feet),
                        n_sensor=11 + n_feet)


@dataclasses.dataclass(frozen=True)
class Servos:
    """A robot's joint servos: MuJoCo ``position`` actuators (the paper's PID) of gain ``kp``
    N m/rad and torque limit ``force_limit`` N m, with joint ``damping`` N m s/rad acting as the
    derivative term and ``armature`` kg m^2."""

    kp: float
    force_limit: float
    damping: float
    armature: float

    def joint_defaults(self, limited: bool | None = None) -> str:
        """The ``<joint>`` defaults; ``limited``, when given, switches the joint ranges on or off."""
        text = f'damping="{self.damping}" armature="{self.armature}"'
        return text if limited is None else text + f' limited="{"true" if limited else "false"}"'

    def actuators_xml(self, joints: Sequence[str], lo: np.ndarray, hi: np.ndarray) -> str:
        """One servo ``<joint>_servo`` per joint name, its targets limited to ``[lo, hi] (J,)``."""
        # ctrlrange is taken as given (radians) even under angle="degree".
        return "\n    ".join(
            f'<position name="{j}_servo" joint="{j}" kp="{self.kp}" ctrlrange="{a:.6f} {b:.6f}" '
            f'forcerange="{-self.force_limit} {self.force_limit}"/>' for j, a, b in zip(joints, lo, hi))


def torso_box(size: tuple[float, float, float], mass: float, contact: str, friction: float, rgba: str) -> str:
    """The torso's box geom ``torso_geom`` (full extents ``size`` m), colliding with the terrain
    unless ``contact`` is ``"feet"``."""
    sx, sy, sz = (s / 2.0 for s in size)
    return f"""<geom name="torso_geom" type="box" size="{sx} {sy} {sz}" mass="{mass}"
            contype="{1 if contact == 'body' else 0}" conaffinity="0" condim="3"
            friction="{friction} 0.005 0.0001" rgba="{rgba}"/>"""


def mjcf_document(model: str, *, options: str, joint_defaults: str, terrain: tuple[str, str], torso_z: float,
                  torso_geom: str, legs: str, actuators: str, home: np.ndarray, feet: list[str]) -> str:
    """The MJCF of a robot on the arena: a free torso at ``(0, 0, torso_z)`` carrying the IMU
    site ``imu``, its ``torso_geom`` and ``legs``; ``actuators``; keyframe ``home`` (the hinge
    angles ``home`` after the free joint); and the sensors of :func:`sensor_layout` (``feet``: the
    foot geoms' names). ``terrain``: :func:`terrain_xml`'s ``(assets, geoms)``."""
    assets, ground = terrain
    touch = "\n    ".join(f'<contact name="touch_foot{k}" geom1="{g}" data="found" num="1"/>'
                          for k, g in enumerate(feet, start=1))
    return f"""
<mujoco model="{model}">
  <compiler angle="degree" autolimits="true"/>
  {options}
  <default>
    <joint {joint_defaults}/>
  </default>
  <asset>
    {assets}
  </asset>
  <worldbody>
    <light pos="0 0 4" dir="0 0 -1" directional="true"/>
    {ground}
    <body name="torso" pos="0 0 {torso_z}">
      <freejoint name="root"/>
      {torso_geom}
      <site name="imu" pos="0 0 0"/>{legs}
    </body>
  </worldbody>
  <actuator>
    {actuators}
  </actuator>
  <keyframe>
    <key name="home" qpos="0 0 {torso_z} 1 0 0 0 {' '.join(f'{q:.9f}' for q in home)}"/>
  </keyframe>
  <sensor>
    <accelerometer name="imu_acc" site="imu"/>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <framepos name="torso_pos" objtype="site" objname="imu"/>
    <contact name="touch_robot" data="found" num="1"/>
    {touch}
  </sensor>
</mujoco>
"""


def terrain_heights(terrain) -> tuple[np.ndarray, float]:
    """``(heights (G, G) m, half_size m)`` of a terrain, checked against the heightfield's range."""
    heights = np.asarray(terrain.heights, dtype=np.float64)
    if heights.ndim != 2 or heights.shape[0] != heights.shape[1]:
        raise ValueError(f"terrain heights must be a square 2-D grid, got shape {heights.shape}")
    lo, hi = -HFIELD_OFFSET, HFIELD_Z - HFIELD_OFFSET
    if not np.all(np.isfinite(heights)) or heights.min() < lo or heights.max() > hi:
        raise ValueError(f"terrain heights must be finite and within [{lo}, {hi}] m")
    return heights, float(terrain.half_size)


def fill_heights(m: mujoco.MjModel, heights: np.ndarray) -> None:
    """Write ``heights (G, G)`` into every heightfield of ``m`` (row r at y = -half + r * cell,
    MuJoCo's layout); until filled otherwise, every slot holds the same terrain."""
    n = heights.size
    m.hfield_data[:n] = ((heights + HFIELD_OFFSET) / HFIELD_Z).astype(np.float32).ravel()
    for k in range(1, m.nhfield):
        m.hfield_data[k * n:(k + 1) * n] = m.hfield_data[:n]


def set_slot_heights(m: mujoco.MjModel, slot: int, hfield_data: np.ndarray) -> None:
    """Put a terrain (the ``hfield_data`` of a one-terrain model of the same grid) into ``slot``
    of a multi-terrain model."""
    n = int(m.hfield_nrow[0] * m.hfield_ncol[0])
    if not 0 <= slot < m.nhfield or np.size(hfield_data) != n:
        raise ValueError(f"slot must be in [0, {m.nhfield}) and the data of {n} points, "
                         f"got slot {slot} and {np.size(hfield_data)} points")
    m.hfield_data[slot * n:(slot + 1) * n] = np.ravel(hfield_data)


def terrain_slots(m: mujoco.MjModel) -> np.ndarray:
    """``geom_pos`` of a multi-terrain model with each slot's terrain in place:
    ``(nhfield, ngeom, 3)``, row ``k`` has heightfield ``k`` at the terrain's place and every other
    heightfield parked below it."""
    geoms = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "terrain" if k == 0 else f"terrain_{k}")
             for k in range(m.nhfield)]
    pos = np.repeat(np.asarray(m.geom_pos)[None], m.nhfield, axis=0)
    for k in range(m.nhfield):
        for j, g in enumerate(geoms):
            pos[k, g] = (0.0, 0.0, -HFIELD_OFFSET - (0.0 if j == k else PARK_DEPTH))
    return pos


def model_heights(m: mujoco.MjModel) -> np.ndarray:
    """The terrain heights (m, world z) held in a model (its first slot, for a multi-terrain
    model)."""
    nrow, ncol = int(m.hfield_nrow[0]), int(m.hfield_ncol[0])
    return m.hfield_data[:nrow * ncol].reshape(nrow, ncol).astype(np.float64) * HFIELD_Z - HFIELD_OFFSET


def start_ground(heights: np.ndarray, half: float, footprint: tuple[float, float]) -> float:
    """Highest terrain point under a robot's footprint (half-extents in x and y, m) at the
    centre (m).

    The robot is dropped from there, so that on a slope no foot starts inside the terrain (a
    sphere started deep inside a heightfield prism stays stuck); on flat ground this is 0.
    """
    g = heights.shape[0]
    coords = np.linspace(-half, half, g)
    rows = np.abs(coords) <= footprint[1]
    cols = np.abs(coords) <= footprint[0]
    return float(heights[np.ix_(rows, cols)].max())


def lifted_keyframe(m: mujoco.MjModel, footprint: tuple[float, float]) -> np.ndarray:
    """Keyframe 0 (the robot standing on z = 0 at the centre) lifted by :func:`start_ground` of
    the model's terrain.

    (Not ``qpos0``: for hinges that is the reference angle, so changing it would move the zero.)
    The keyframe stands on z = 0 for every terrain because ``key_qpos`` is a static field of an
    MJX model: a terrain-dependent value would recompile."""
    q = np.array(m.key_qpos[0])
    q[2] += start_ground(model_heights(m), float(m.hfield_size[0, 0]), footprint)
    return q


def standing_height(xml_at_1m: str, joints: np.ndarray, feet: list[str], foot_radius: float) -> float:
    """Torso height (m above z = 0) at which the posture ``joints`` (the hinge angles after the
    free joint) of the model ``xml_at_1m`` (torso at z = 1 m) has its lowest foot 2 mm above
    z = 0."""
    m = mujoco.MjModel.from_xml_string(xml_at_1m)
    d = mujoco.MjData(m)
    d.qpos[7:] = joints
    mujoco.mj_kinematics(m, d)
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f) for f in feet]
    lowest = min(d.geom_xpos[g][2] for g in ids) - foot_radius
    return 1.0 - lowest + 0.002
