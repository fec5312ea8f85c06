"""``mjx`` backend on MJX-JAX (``impl='jax'``): ``jit(vmap(scan(step)))`` over the population
(:mod:`~trgo_jax.sim.mjx_rollout`), sharded over all local devices.

The whole evaluation is one pure function of ``X`` (``Backend.fn``) that composes with an
algorithm's ask/tell into one compiled generation. The population axis is sharded over the
process's devices (``jax.sharding``), padded to a multiple of the device count; the model and
the initial state are replicated on every device.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec as P
from mujoco import mjx

from trgo_jax.sim.backend import Backend
from trgo_jax.sim.episode import Episode
from trgo_jax.sim.mjx_rollout import Scene, rollout_metrics, sensors_of

# Every robot geom collides with the terrain (contact "body"; the hexapod with MJX-JAX's default
# collider: sphere proxies, sim.pick_collider). MJX-JAX emits 4 contact slots per heightfield pair
# and keeps the MJX_MAX_CONTACTS deepest (`max_contact_points`): at most 14 with the proxies and 20
# with the exact geoms were active on E2 (docs/simulation.md). What the cap drops is measured by
# `python -m benchmarks.contacts` (benchmarks/results/contacts-*).
MJX_MAX_CONTACTS = 24
# The most gaits of one pooled program (sim.pool.default_max_batch): MJX-JAX's buffers are JAX's
# own, and 65,536 worlds fit an H100
JAX_MAX_BATCH = 65536


def device_mesh() -> Mesh:
    """This process's devices (after ``jax.distributed.initialize`` each process has its own)."""
    return Mesh(np.array(jax.local_devices()), ("pop",))


def make_backend(terrain, *, episode: Episode, solver: tuple[int, int], timestep: float, physics: dict,
                 chunk: int | None = None) -> Backend:
    """MJX-JAX's :class:`~trgo_jax.sim.backend.Backend` of ``episode.robot`` on ``terrain``:
    ``solver`` (iterations, line-search iterations), ``timestep`` (s), ``physics`` (the robot's
    ``build_model`` options; whole-body contact is capped at ``MJX_MAX_CONTACTS`` unless
    ``max_contacts`` is given), ``chunk`` (gaits per call of ``run``, default all)."""
    robot = episode.robot
    physics = dict(physics)
    if physics.get("contact", "body") == "body":
        physics.setdefault("max_contacts", MJX_MAX_CONTACTS)
    m = robot.build_model(terrain, solver_iterations=solver[0], ls_iterations=solver[1], timestep=timestep,
                          **physics)
    d = robot.initial_data(m)
    p0 = jnp.asarray(d.sensordata[robot.sensors.pos], jnp.float32)
    mesh = device_mesh()
    ndev = mesh.devices.size
    sharding = NamedSharding(mesh, P("pop"))
    # committed arrays, so the second call does not recompile (a fresh uncommitted array would)
    scene = jax.device_put(Scene(mjx.put_model(m, impl="jax"), mjx.put_data(m, d, impl="jax"), p0),
                           NamedSharding(mesh, P()))

    def fn(X):
        """Pure JAX ``X (N, D) -> Evaluation`` (usable inside jit/scan)."""
        return rollout_metrics(scene, jnp.asarray(X, jnp.float32), episode=episode)

    def run(X: np.ndarray):
        n = X.shape[0]
        step = chunk or n
        parts = []
        for i in range(0, n, step):
            xb = np.asarray(X[i:i + step], np.float32)
            pad = (-xb.shape[0]) % ndev
            if pad:
                xb = np.concatenate([xb, np.repeat(xb[-1:], pad, axis=0)])
            xb = jax.device_put(xb, sharding) if ndev > 1 else jnp.asarray(xb)
            out = rollout_metrics(scene, xb, episode=episode)
            parts.append(jax.tree.map(lambda a: np.asarray(a)[: xb.shape[0] - pad], out))
        return jax.tree.map(lambda *a: np.concatenate(a), *parts)

    def sensors(X: np.ndarray) -> np.ndarray:
        """Sensor samples ``(N, samples, n_sensor)`` at 100 Hz."""
        return np.asarray(sensors_of(scene, jnp.asarray(X, jnp.float32), episode), np.float64)

    return Backend(model=m, episode=episode, run=run, sensors=sensors, fn=fn, scene=scene)
