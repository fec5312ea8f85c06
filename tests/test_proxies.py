"""Contact proxies (trgo_jax.robots.proxies): spheres that stand for the robot's colliding capsules
and boxes, and the physics option ``collider`` that picks them. Their physics on rocks is checked
on MJX-JAX in tests/test_contact.py."""

import re

import mujoco
import numpy as np
import pytest

from trgo_jax import terrains
from trgo_jax.robots import hexapod, proxies
from trgo_jax.sim import make_evaluator, mjx_jax, pick_collider


def _models(name="E2", **kw):
    ter = terrains.load(name)
    return hexapod.build_model(ter, **kw), hexapod.build_model(ter, collider="proxies", **kw)


def _named(m, kind, i):
    return mujoco.mj_id2name(m, kind, i) or ""


def test_proxies_replace_the_torso_and_leg_segments_and_keep_the_masses():
    exact, prox = _models()
    np.testing.assert_array_equal(prox.body_mass, exact.body_mass)
    np.testing.assert_allclose(prox.body_inertia, exact.body_inertia, atol=1e-12)
    np.testing.assert_allclose(prox.body_ipos, exact.body_ipos, atol=1e-12)
    G = mujoco.mjtObj.mjOBJ_GEOM
    colliding = {_named(prox, G, g) for g in range(prox.ngeom) if prox.geom_contype[g] and prox.geom_bodyid[g]}
    feet = {f"leg{k}_foot" for k in range(1, 7)}
    assert feet <= colliding and all(re.fullmatch(r"\w+_geom_proxy\d+", n) for n in colliding - feet)
    # the true geoms are all still there, and only the feet of them collide
    for g in range(exact.ngeom):
        name = _named(exact, G, g)
        gp = mujoco.mj_name2id(prox, G, name)
        assert gp >= 0 and bool(prox.geom_contype[gp]) == (name in feet)
    sphere = prox.geom_type == int(mujoco.mjtGeom.mjGEOM_SPHERE)
    cell = 2 * terrains.load("E2").half_size / (terrains.GRID - 1)
    radii = prox.geom_size[sphere & (prox.geom_contype > 0), 0]
    assert len(radii) == 67 and radii.max() <= cell / 2  # one 2 x 2 subgrid each in MJX-JAX


def test_build_model_lays_proxies_out_by_the_layout_it_is_given():
    """proxy_layout=None is hexapod.PROXIES; another layout gives its own spheres, with nothing
    global changed."""
    ter = terrains.load("E2")
    dense = proxies.ProxyLayout(capsule_pitch=0.06, box_radius=0.02, box_edge_pitch=0.06, box_interior_pitch=0.12)
    default = hexapod.build_model(ter, collider="proxies")
    given = hexapod.build_model(ter, collider="proxies", proxy_layout=hexapod.PROXIES)
    other = hexapod.build_model(ter, collider="proxies", proxy_layout=dense)
    np.testing.assert_array_equal(given.geom_size, default.geom_size)
    np.testing.assert_array_equal(given.geom_pos, default.geom_pos)
    colliding = lambda m: int(((m.geom_contype > 0) & (m.geom_bodyid > 0)).sum())  # noqa: E731
    assert colliding(default) == 67 < colliding(other)
    assert colliding(hexapod.build_model(ter, collider="proxies")) == 67


def test_each_proxy_lies_inside_its_geom_and_touches_its_surface():
    exact = hexapod.build_model(terrains.load("E0"))
    spheres, replaced = proxies.proxy_spheres(exact, hexapod.PROXIES)
    box, capsule = int(mujoco.mjtGeom.mjGEOM_BOX), int(mujoco.mjtGeom.mjGEOM_CAPSULE)
    assert {int(exact.geom_type[g]) for g in replaced} == {box, capsule} and len(replaced) == 1 + 18
    for p in spheres:
        g = p.geom
        local = exact.geom_pos[g]
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, exact.geom_quat[g])
        q = rot.reshape(3, 3).T @ (p.pos - local)  # centre in the geom's frame
        size = exact.geom_size[g]
        if exact.geom_type[g] == box:
            assert np.all(np.abs(q) <= size - p.radius + 1e-9)  # inside the box ...
            assert np.isclose(q[2], -(size[2] - p.radius))  # ... tangent to its bottom face
        else:
            # on the capsule's axis, at most its radius (a merged joint sphere: the larger one)
            assert np.hypot(q[0], q[1]) < 1e-9 and abs(q[2]) <= size[1] + 1e-9 and p.radius >= size[0]


def test_layout_fields_are_checked_by_name():
    for bad in (0, -0.1, float("nan"), "0.06", True):
        with pytest.raises(ValueError, match="ProxyLayout.capsule_pitch"):
            proxies.ProxyLayout(capsule_pitch=bad)
    with pytest.raises(ValueError, match="collider must be one of"):
        hexapod.build_model(terrains.load("E0"), collider="spheres")


def test_auto_collider_is_proxies_on_mjx_jax_only():
    assert pick_collider("auto", backend="mjx", impl="jax", contact="body") == "proxies"
    assert pick_collider("auto", backend="mjx", impl="warp", contact="body") == "exact"
    assert pick_collider("auto", backend="native", impl="jax", contact="body") == "exact"
    assert pick_collider("auto", backend="mjx", impl="jax", contact="feet") == "exact"
    assert pick_collider("exact", backend="mjx", impl="jax", contact="body") == "exact"
    assert pick_collider("proxies", backend="native", impl="jax", contact="body") == "proxies"
    with pytest.raises(ValueError, match="collider must be one of auto, exact, proxies"):
        pick_collider("spheres")
    ev = make_evaluator("E0", backend="native", episode_s=0.02)
    assert ev.collider == "exact" and ev.model.ngeom == 26
    ev = make_evaluator("E0", backend="mjx", episode_s=0.02)
    assert ev.collider == "proxies" and ev.model.ngeom == 26 + 61
    from mujoco import mjx

    assert mjx.make_data(ev.model, impl="jax")._impl.ncon == mjx_jax.MJX_MAX_CONTACTS


def test_c_mujoco_walks_the_proxy_model_like_the_exact_one():
    """The tripod on the flat ground and on the rocks: the same walk to within a few centimetres
    (the feet carry it; the proxies touch where the torso and shins would)."""
    X = np.asarray(hexapod.tripod())[None]
    for name in ("E0", "E2"):
        F, m = make_evaluator(name, backend="native", episode_s=5.0)(X)
        Fp, mp = make_evaluator(name, backend="native", episode_s=5.0, physics={"collider": "proxies"})(X)
        assert abs(mp["dx"][0] - m["dx"][0]) < 0.05, (name, m["dx"], mp["dx"])
        assert not mp["fell"][0]
