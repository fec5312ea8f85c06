"""Sphere proxies: a robot's terrain contact carried by spheres, for MJX-JAX's heightfield collider
(the physics option ``collider="proxies"``, :func:`compile_model`).

MJX-JAX collides a geom with a heightfield by testing every prism of a square subgrid of
``ceil(2 rbound / cell) + 1`` cells a side (two prisms a cell), ``rbound`` the geom's bounding
radius, whether or not the geom is near the ground: on the 4.7 cm cells of the named terrains that
is 17 x 17 cells for the hexapod's torso box and 6 x 6 for a tibia. C MuJoCo and MuJoCo Warp
prune prisms by bounding box first. A sphere no wider than a cell costs a 2 x 2 subgrid, like a
foot. So the proxy model lets spheres stand for every colliding capsule and box of the robot:

- a capsule of radius ``r``: spheres of radius ``r`` on its axis, both ends included, at most
  ``capsule_pitch`` apart;
- a box: spheres of radius ``min(box_radius, smallest half-extent)`` tangent to its lowest face
  (the face whose outward normal points most nearly down in its body's frame), on the border of
  that face at most ``box_edge_pitch`` apart and inside it at most ``box_interior_pitch`` apart.
  The top and the upper part of the sides carry none: a walking robot touches the terrain with
  the bottom face and its edges (``benchmarks/results/contact_places-cpu-2core-native.md``).

A sphere at a joint anchor shared by a parent's and a child's capsule (a hinge through the point)
is kept once, on the child, with the larger radius; a proxy inside another colliding sphere of its
body (a foot) is left out. The true geoms keep their mass and stay visible but stop colliding
(``contype = conaffinity = 0``); the proxies have no mass (masses and inertias are unchanged) and
take the contact parameters of the geom they stand for. Geoms of other types (spheres, meshes)
collide as they are.

What it changes: a capsule becomes a row of beads whose surface dips between two spheres (by the
full radius where they do not overlap), a box's bottom edges and corners are rounded by the
sphere radius, and a narrow peak can rise between the bottom face's spheres before it touches
one. C MuJoCo and MuJoCo Warp collide the true geoms (``collider="exact"``) unless asked otherwise.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

_TOL = 1e-6  # m: points closer than this are one point
_SPHERE, _CAPSULE, _BOX = (int(t) for t in (mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_CAPSULE,
                                            mujoco.mjtGeom.mjGEOM_BOX))
_HINGE, _BALL = int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_BALL)


@dataclasses.dataclass(frozen=True)
class ProxyLayout:
    """Where the proxy spheres go (every length in metres, positive): ``capsule_pitch`` along a
    capsule's axis, ``box_radius`` of a box's spheres, ``box_edge_pitch`` along the border of its
    lowest face and ``box_interior_pitch`` inside it (the largest spacings; the spheres divide each
    length evenly)."""

    capsule_pitch: float = 0.08
    box_radius: float = 0.02
    box_edge_pitch: float = 0.1
    box_interior_pitch: float = 0.2

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
                raise ValueError(f"ProxyLayout.{f.name} must be a positive number of metres, got {v!r}")


@dataclasses.dataclass(frozen=True, eq=False)
class Proxy:
    """One proxy sphere: centre ``pos (3,)`` in the frame of body ``body``, ``radius`` m, standing
    for geom ``geom`` (ids of the exact model)."""

    body: int
    pos: np.ndarray
    radius: float
    geom: int


def _mat(quat) -> np.ndarray:
    out = np.zeros(9)
    mujoco.mju_quat2Mat(out, np.asarray(quat, np.float64))
    return out.reshape(3, 3)


def _spaced(half: float, pitch: float) -> np.ndarray:
    """Points from ``-half`` to ``half``, both included, at most ``pitch`` apart."""
    return np.linspace(-half, half, int(np.ceil(2.0 * half / pitch - 1e-9)) + 1) if half > _TOL else np.zeros(1)


def _box_points(half: np.ndarray, rot: np.ndarray, layout: ProxyLayout) -> tuple[np.ndarray, float]:
    """Centres ``(K, 3)`` in the box's frame and the radius of its proxies."""
    r = min(layout.box_radius, float(half.min()))
    normal_z = np.concatenate([-rot[2], rot[2]])  # z (body frame) of the outward normals of -x, -y, -z, +x, +y, +z
    face = int(np.argmin(normal_z))
    axis, sign = face % 3, (-1.0 if face < 3 else 1.0)
    u, v = [k for k in range(3) if k != axis]
    eu, ev = half[u] - r, half[v] - r
    pts = []
    for a in _spaced(eu, layout.box_edge_pitch):  # the border: two rows of u, two columns of v
        pts += [(a, -ev), (a, ev)]
    for b in _spaced(ev, layout.box_edge_pitch)[1:-1]:
        pts += [(-eu, b), (eu, b)]
    for a in _spaced(eu, layout.box_interior_pitch)[1:-1]:
        for b in _spaced(ev, layout.box_interior_pitch)[1:-1]:
            pts.append((a, b))
    out = np.zeros((len(pts), 3))
    out[:, u], out[:, v] = np.array(pts).T
    out[:, axis] = sign * (half[axis] - r)
    return np.unique(np.round(out, 9), axis=0), r


def _on_joints(m: mujoco.MjModel, body: int, pos: np.ndarray) -> bool:
    """Whether ``pos`` (body frame) stays put relative to the parent for every joint of ``body``."""
    if not m.body_jntnum[body]:
        return False
    for j in range(m.body_jntadr[body], m.body_jntadr[body] + m.body_jntnum[body]):
        d = pos - m.jnt_pos[j]
        if m.jnt_type[j] == _HINGE:
            if np.linalg.norm(np.cross(d, m.jnt_axis[j])) > _TOL:
                return False
        elif m.jnt_type[j] != _BALL or np.linalg.norm(d) > _TOL:
            return False
    return True


def _in_parent_frame(m: mujoco.MjModel, body: int, pos: np.ndarray) -> np.ndarray:
    return m.body_pos[body] + _mat(m.body_quat[body]) @ pos


def proxy_spheres(m: mujoco.MjModel, layout: ProxyLayout = ProxyLayout()) -> tuple[list[Proxy], list[int]]:
    """``(proxies, geoms they replace)`` for the colliding capsules and boxes of ``m``'s bodies
    (the world's geoms, the terrain, are left alone)."""
    colliding = [g for g in range(m.ngeom)
                 if m.geom_bodyid[g] != 0 and (m.geom_contype[g] or m.geom_conaffinity[g])]
    replaced = [g for g in colliding if m.geom_type[g] in (_CAPSULE, _BOX)]
    spheres = [(int(m.geom_bodyid[g]), m.geom_pos[g], float(m.geom_size[g, 0])) for g in colliding
               if m.geom_type[g] == _SPHERE]
    out: list[Proxy] = []
    for g in replaced:
        body, rot, centre = int(m.geom_bodyid[g]), _mat(m.geom_quat[g]), m.geom_pos[g]
        if m.geom_type[g] == _CAPSULE:
            r = float(m.geom_size[g, 0])
            local = np.stack([np.array([0.0, 0.0, s]) for s in _spaced(float(m.geom_size[g, 1]), layout.capsule_pitch)])
        else:
            local, r = _box_points(np.asarray(m.geom_size[g], np.float64), rot, layout)
        for c in centre + local @ rot.T:
            if any(b == body and np.linalg.norm(c - p) + r <= rs + _TOL for b, p, rs in spheres):
                continue  # inside a colliding sphere of the same body
            out.append(Proxy(body, c, r, g))
    return _merge_joint_anchors(m, out), replaced


def _merge_joint_anchors(m: mujoco.MjModel, proxies: list[Proxy]) -> list[Proxy]:
    """One sphere per joint anchor that a parent's and a child's proxy share, on the child, with
    the larger radius."""
    proxies, dropped = list(proxies), set()
    for i, child in enumerate(proxies):
        if i in dropped or not _on_joints(m, child.body, child.pos):
            continue
        parent, at = int(m.body_parentid[child.body]), _in_parent_frame(m, child.body, child.pos)
        for j, p in enumerate(proxies):
            if j != i and j not in dropped and p.body == parent and np.linalg.norm(p.pos - at) <= _TOL:
                dropped.add(j)
                proxies[i] = child = dataclasses.replace(child, radius=max(child.radius, p.radius))
    return [p for k, p in enumerate(proxies) if k not in dropped]


def compile_with_proxies(xml: str, layout: ProxyLayout = ProxyLayout()) -> mujoco.MjModel:
    """``xml`` compiled with :func:`proxy_spheres` carrying its robot's terrain contact. The
    replaced geoms and their bodies must be named."""
    spec = mujoco.MjSpec.from_string(xml)
    m = spec.compile()
    proxies, replaced = proxy_spheres(m, layout)
    name = lambda kind, i: mujoco.mj_id2name(m, kind, i)
    for g in replaced:
        if not name(mujoco.mjtObj.mjOBJ_GEOM, g) or not name(mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g]):
            raise ValueError(f"contact proxies: geom {g} and its body need names to be replaced")
    count: dict[int, int] = {}
    for p in proxies:
        g, k = p.geom, count.get(p.geom, 0)
        count[g] = k + 1
        spec.body(name(mujoco.mjtObj.mjOBJ_BODY, p.body)).add_geom(
            name=f"{name(mujoco.mjtObj.mjOBJ_GEOM, g)}_proxy{k}", type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[p.radius, 0.0, 0.0], pos=p.pos, mass=0.0, contype=int(m.geom_contype[g]),
            conaffinity=int(m.geom_conaffinity[g]), condim=int(m.geom_condim[g]), priority=int(m.geom_priority[g]),
            friction=m.geom_friction[g], solref=m.geom_solref[g], solimp=m.geom_solimp[g],
            solmix=float(m.geom_solmix[g]), margin=float(m.geom_margin[g]), gap=float(m.geom_gap[g]),
            group=3, rgba=[0.9, 0.2, 0.2, 0.4])
    for g in replaced:
        geom = spec.geom(name(mujoco.mjtObj.mjOBJ_GEOM, g))
        geom.contype, geom.conaffinity = 0, 0
    return spec.compile()
