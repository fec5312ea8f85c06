"""Several terrains of one grid in one MJX program: :func:`stack_terrains`, the program of
:class:`trgo_jax.sim.pool.EvaluationPool`.

Terrains of one grid, placement and physics differ only in their heightfield and start height,
so gaits of different terrains can run side by side: ``(X (T, R, D), idx (T,)) -> Evaluation
(T, R)``, block ``t`` simulated on terrain ``idx[t]``. The terrains are arguments of the
compiled program, not constants, so pools over other terrains of the same grid reuse it.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from typing import Any, Sequence

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import NamedSharding, PartitionSpec as P
from mujoco import mjx

from trgo_jax.robots import arena
from trgo_jax.sim.backend import Backend, Stacked
from trgo_jax.sim.episode import Episode
from trgo_jax.sim.mjx_jax import device_mesh
from trgo_jax.sim.mjx_rollout import Scene, rollout_metrics
from trgo_jax.sim.warp import WarpScene, warp_data


def stack_terrains(backends: Sequence[Backend]) -> Stacked:
    """One program for the MJX backends of several terrains of one grid (see the module).

    MJX-JAX: the terrains' models may differ in ``hfield_data`` only (same grid, placement and
    physics: checked), so the model is vmapped over the terrain axis with every other field
    shared; the gait axis ``R`` is sharded over all local devices (``R`` must be a multiple of
    their count). MuJoCo Warp cannot vary ``hfield_data`` over worlds, but it can vary
    ``geom_pos``: one model holds every terrain as its own heightfield (the robot's
    ``build_model`` with ``terrains``), and each world moves its terrain's heightfield into place
    and parks the others far below (:func:`trgo_jax.robots.arena.terrain_slots`)."""
    kinds = {type(b.scene) for b in backends}
    if len(kinds) > 1 or any(b.episode != backends[0].episode for b in backends):
        raise ValueError("stack_terrains: the terrains' models differ in impl or episode settings")
    if kinds == {WarpScene}:
        return _stack_warp(backends)
    if kinds != {Scene}:
        raise ValueError("stack_terrains: MJX backends only (impl 'jax' or 'warp')")
    return _stack_jax(backends)


# ---- MJX-JAX
@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class StackedScenes:
    """Scenes of ``T`` terrains: the shared MJX model ``mx`` (any one terrain's heightfield), the
    heightfields ``hfield (T, nhfielddata)``, the initial states ``d0`` (leading axis ``T``) and
    the torso's starts ``p0 (T, 3)``."""

    mx: Any
    hfield: jax.Array
    d0: Any
    p0: jax.Array


def _stack_jax(backends: Sequence[Backend]) -> Stacked:
    mx0 = backends[0].scene.mx
    leaves0, tree0 = jax.tree_util.tree_flatten_with_path(mx0)
    for b in backends[1:]:
        leaves, tree = jax.tree_util.tree_flatten_with_path(b.scene.mx)
        if tree != tree0:
            raise ValueError("stack_terrains: the terrains' models differ in structure or episode settings")
        for (path, a), (_, c) in zip(leaves0, leaves):
            if jax.tree_util.keystr(path) != ".hfield_data" and not (
                    np.shape(a) == np.shape(c) and np.array_equal(np.asarray(a), np.asarray(c))):
                raise ValueError(f"stack_terrains: models differ in {jax.tree_util.keystr(path)} (only "
                                 "the heightfield may differ: same grid, placement and physics)")
    stacked = jax.tree.map(lambda *a: jnp.stack(a), *[b.scene for b in backends])
    mesh = device_mesh()
    scenes = jax.device_put(StackedScenes(mx0, stacked.mx.hfield_data, stacked.d0, stacked.p0),
                            NamedSharding(mesh, P()))  # replicated
    episode = backends[0].episode

    def compile(X, idx):
        X, idx = jnp.asarray(X, jnp.float32), jnp.asarray(idx, jnp.int32)
        # the replicated scenes keep their sharding; the gaits and indices are placed by the program
        spec = jax.tree.map(lambda a: _struct(a, a.sharding), scenes), _struct(X), _struct(idx)
        leaves, tree = jax.tree.flatten(spec)
        misses = _program.cache_info().misses
        t0 = time.perf_counter()
        exe = _program(episode, tree, tuple(leaves))
        spent = time.perf_counter() - t0 if _program.cache_info().misses > misses else 0.0
        return (lambda X, idx: exe(scenes, jnp.asarray(X, jnp.float32), jnp.asarray(idx, jnp.int32))), spent

    return Stacked(compile=compile, n_devices=mesh.devices.size)


def _struct(a, sharding=None) -> jax.ShapeDtypeStruct:
    return jax.ShapeDtypeStruct(a.shape, a.dtype, sharding=sharding, weak_type=jax.typeof(a).weak_type)


@functools.lru_cache(maxsize=None)
def _program(episode: Episode, tree, leaves: tuple):
    """The compiled :func:`_stacked_rollout` for arguments of the shapes, dtypes and shardings
    ``tree.unflatten(leaves)`` (a pure function of them: shared by every pool of the same
    physics and shapes)."""
    return _stacked_rollout.lower(*jax.tree.unflatten(tree, leaves), episode=episode).compile()


@functools.partial(jax.jit, static_argnames=("episode",))
def _stacked_rollout(scenes: StackedScenes, X, idx, *, episode: Episode):
    X = jax.lax.with_sharding_constraint(jnp.asarray(X, jnp.float32), NamedSharding(device_mesh(), P(None, "pop")))
    take = lambda a: jnp.take(a, idx, axis=0)

    def one(terrain, x):
        hf_t, d0_t, p0_t = terrain
        return rollout_metrics(Scene(scenes.mx.replace(hfield_data=hf_t), d0_t, p0_t), x, episode=episode)

    return jax.vmap(one)((take(scenes.hfield), jax.tree.map(take, scenes.d0), take(scenes.p0)), X)


# ---- MuJoCo Warp
@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class WarpSlots:
    """One Warp model holding ``T`` terrains (``mx``), its initial state for a batch (``d0``),
    and per terrain slot: the geoms' positions ``geom_pos (T, ngeom, 3)`` and world positions
    ``geom_xpos (T, ngeom, 3)`` that put its heightfield in place, the robot's start ``qpos (T,
    nq)`` and the torso's start ``p0 (T, 3)``."""

    mx: Any
    d0: Any
    geom_pos: jax.Array
    geom_xpos: jax.Array
    qpos: jax.Array
    p0: jax.Array


def _stack_warp(backends: Sequence[Backend]) -> Stacked:
    terrain, build = backends[0].scene.terrain, backends[0].scene.build
    models = [b.model for b in backends]
    if any(b.scene.build != build for b in backends) or any(
            (mm.hfield_nrow[0], mm.hfield_ncol[0]) != (models[0].hfield_nrow[0], models[0].hfield_ncol[0])
            or not np.array_equal(mm.hfield_size, models[0].hfield_size) for mm in models):
        raise ValueError("stack_terrains: the terrains' models differ in grid, placement or physics")
    episode = backends[0].episode
    robot = episode.robot
    m = robot.build_model(terrain, terrains=len(backends), **build)
    for k, mm in enumerate(models):
        arena.set_slot_heights(m, k, mm.hfield_data)
    d = robot.initial_data(m)
    pos = arena.terrain_slots(m)
    xpos = np.repeat(d.geom_xpos[None], len(backends), axis=0)  # world geoms: geom_xpos = geom_pos
    static = np.asarray(m.geom_bodyid) == 0
    xpos[:, static] = pos[:, static]
    p0 = np.stack([np.asarray(b.scene.p0) for b in backends])
    base = WarpSlots(mjx.put_model(m, impl="warp"), None, jnp.asarray(pos, jnp.float32),
                     jnp.asarray(xpos, jnp.float32),
                     jnp.asarray(np.stack([robot.initial_qpos(mm) for mm in models]), jnp.float32),
                     jnp.asarray(p0, jnp.float32))
    slots: dict[int, WarpSlots] = {}  # Warp's state is sized per batch: by worlds
    programs: dict[tuple, Any] = {}

    def compile(X, idx):
        worlds = int(X.shape[0] * X.shape[1])
        if worlds not in slots:
            slots[worlds] = dataclasses.replace(base, d0=warp_data(m, d, worlds))
        sl = slots[worlds]
        shape = (tuple(X.shape), tuple(np.shape(idx)))
        spent = 0.0
        if shape not in programs:
            t0 = time.perf_counter()
            programs[shape] = _warp_rollout.lower(
                sl, jax.ShapeDtypeStruct(X.shape, jnp.float32), jax.ShapeDtypeStruct(np.shape(idx), jnp.int32),
                episode=episode).compile()
            spent = time.perf_counter() - t0
        exe = programs[shape]
        return (lambda X, idx: exe(sl, jnp.asarray(X, jnp.float32), jnp.asarray(idx, jnp.int32))), spent

    return Stacked(compile=compile, n_devices=1)


@functools.partial(jax.jit, static_argnames=("episode",))
def _warp_rollout(slots: WarpSlots, X, idx, *, episode: Episode):
    """The Warp pool's program: block ``t`` of ``X`` on terrain slot ``idx[t]``."""
    take = lambda a: jnp.take(a, idx, axis=0)

    def one(slot, x):
        gp, gx, q, p = slot
        # MuJoCo Warp places the world body's (static) geoms once, in put_data, and keeps their
        # geom_xpos; geom_pos is set too, for an implementation that would place them every step
        return rollout_metrics(Scene(slots.mx.replace(geom_pos=gp), slots.d0.replace(qpos=q, geom_xpos=gx), p), x,
                               episode=episode)

    return jax.vmap(one)((take(slots.geom_pos), take(slots.geom_xpos), take(slots.qpos), take(slots.p0)), X)
