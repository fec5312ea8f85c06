"""``mjx`` backend on MuJoCo Warp (``impl='warp'``): MJX's rollout
(:mod:`~trgo_jax.sim.mjx_rollout`) on Warp's physics, with the same objectives.

MuJoCo Warp sizes its contact buffer over all worlds, so the initial state is made per batch size
(:func:`warp_data`); one device: Warp runs on the default one. Needs ``warp-lang`` (the ``warp``
extra).
"""

from __future__ import annotations

import dataclasses
import importlib.util
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from mujoco import mjx

from trgo_jax.sim.backend import Backend
from trgo_jax.sim.episode import Episode
from trgo_jax.sim.mjx_rollout import Scene, rollout_metrics, sensors_of

# Contact caps. MuJoCo Warp sizes its contact buffer over all worlds (WARP_CONTACTS_PER_WORLD a
# world) and its constraint rows per world (WARP_NJMAX); a heightfield pair yields up to
# mjMAXCONPAIR (50) contacts, as in C MuJoCo, and contacts past the buffer are dropped (Warp
# reports an overflow). What each cap drops is measured by `python -m benchmarks.contacts`
# (benchmarks/results/contacts-*).
WARP_CONTACTS_PER_WORLD = 96
WARP_NJMAX = 4 * WARP_CONTACTS_PER_WORLD + 64  # pyramidal rows of every contact + joint limits
# The most worlds of one Warp program in a pooled sweep (sim.pool.default_max_batch). Warp allocates
# its buffers outside the 75 % of GPU memory JAX preallocates: on an H100 (80 GB) a step of 65,535
# worlds failed to allocate in the convex narrowphase, and the rate saturates near 24,576 worlds
# (benchmarks/results/gpu/h100-tp_warp_batch.md).
WARP_MAX_BATCH = 24576


@dataclasses.dataclass(frozen=True, eq=False)
class WarpScene:
    """What a Warp rollout simulates, for any batch size: the MJX model ``mx`` (``impl='warp'``),
    the host initial state ``data`` (``mujoco.MjData``, made into a batch by :func:`warp_data`),
    the torso's start ``p0 (3,)``, and the robot's ``build_model`` arguments (``terrain``,
    ``build``: its keyword arguments), from which :func:`trgo_jax.sim.stacked.stack_terrains`
    builds one model of several terrains."""

    mx: Any
    data: Any
    p0: jax.Array
    terrain: Any
    build: dict


def require_warp() -> None:
    """A ValueError naming the extra where ``warp-lang`` is not installed."""
    if importlib.util.find_spec("warp") is None:
        raise ValueError("impl='warp' needs warp-lang (pip install -e '.[warp]'); allowed without it: impl='jax'")


def warp_data(m, d, worlds: int):
    """MuJoCo Warp's initial state for a batch of ``worlds``, with the contact caps above."""
    return mjx.put_data(m, d, impl="warp", naconmax=worlds * WARP_CONTACTS_PER_WORLD, njmax=WARP_NJMAX)


def make_backend(terrain, *, episode: Episode, solver: tuple[int, int], timestep: float, physics: dict,
                 chunk: int | None = None) -> Backend:
    """MuJoCo Warp's :class:`~trgo_jax.sim.backend.Backend` of ``episode.robot`` on ``terrain``
    (arguments as :func:`trgo_jax.sim.mjx_jax.make_backend`'s; no contact cap is added to
    ``physics``: Warp's buffer is :data:`WARP_CONTACTS_PER_WORLD` a world)."""
    require_warp()
    robot = episode.robot
    build = dict(solver_iterations=solver[0], ls_iterations=solver[1], timestep=timestep, **physics)
    m = robot.build_model(terrain, **build)
    d = robot.initial_data(m)
    p0 = jnp.asarray(d.sensordata[robot.sensors.pos], jnp.float32)
    ws = WarpScene(mjx.put_model(m, impl="warp"), d, p0, terrain, build)
    scenes: dict[int, Scene] = {}  # the scene of a batch of n worlds, by n

    def scene_for(n: int) -> Scene:
        if n not in scenes:
            scenes[n] = Scene(ws.mx, warp_data(m, d, n), p0)
        return scenes[n]

    def fn(X):
        X = jnp.asarray(X, jnp.float32)
        return rollout_metrics(scene_for(X.shape[0]), X, episode=episode)

    def run(X: np.ndarray):
        step = chunk or X.shape[0]
        parts = [jax.tree.map(np.asarray, fn(np.asarray(X[i:i + step], np.float32)))
                 for i in range(0, X.shape[0], step)]
        return jax.tree.map(lambda *a: np.concatenate(a), *parts)

    def sensors(X: np.ndarray) -> np.ndarray:
        X = jnp.asarray(X, jnp.float32)
        return np.asarray(sensors_of(scene_for(X.shape[0]), X, episode), np.float64)

    return Backend(model=m, episode=episode, run=run, sensors=sensors, fn=fn, scene=ws)
