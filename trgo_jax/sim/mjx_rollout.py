"""MJX's rollout, ``vmap(scan(step))`` over the population, for both of MJX's implementations
(MJX-JAX, :mod:`~trgo_jax.sim.mjx_jax`, and MuJoCo Warp, :mod:`~trgo_jax.sim.warp`).

The sinusoidal controller runs inside the scan, so an evaluation is one pure function of the
gaits ``X``. The scene (MJX model with its heightfield, initial state: :class:`Scene`) is an
*argument* of the compiled rollout, not a constant, so switching terrain (same grid, same
placement: :mod:`trgo_jax.robots.arena`) reuses the compiled program.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import jax
import jax.numpy as jnp
from mujoco import mjx

from trgo_jax.robots import DEFAULT_ROBOT, Robot, get_robot
from trgo_jax.sim.episode import Episode, metrics_of


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Scene:
    """What a rollout simulates, as a pytree of device arrays: the MJX model ``mx`` (its
    ``hfield_data`` holds the terrain), the initial state ``d0`` and the torso's start ``p0 (3,)``.

    Terrains of one grid differ only in ``mx.hfield_data`` and ``d0``/``p0`` (the start height),
    so scenes of several terrains stack along a leading axis
    (:func:`trgo_jax.sim.stacked.stack_terrains`)."""

    mx: Any
    d0: Any
    p0: jax.Array


@functools.partial(jax.jit, static_argnames=("episode",))
def rollout_metrics(scene: Scene, X, *, episode: Episode):
    """Evaluation of gaits ``X (N, D)``: one compiled program for every terrain of the grid."""
    sens = rollout_sensors(scene.mx, scene.d0, X, samples=episode.samples, sub=episode.sub,
                           omega=episode.omega, unroll=episode.unroll, robot=episode.robot)
    return metrics_of(sens, scene.p0, episode)


@functools.partial(jax.jit, static_argnames=("samples", "sub", "omega", "unroll", "robot"))
def rollout_sensors_jit(mx, d0, X, *, samples, sub, omega, unroll=1, robot: str | Robot = DEFAULT_ROBOT):
    return rollout_sensors(mx, d0, X, samples=samples, sub=sub, omega=omega, unroll=unroll, robot=robot)


def rollout_sensors(mx, d0, X, *, samples, sub, omega, unroll=1, robot: str | Robot = DEFAULT_ROBOT):
    """Sensor samples ``(N, samples, n_sensor)`` at 100 Hz of ``robot``'s gaits ``X (N, D)``
    (traceable; vmapped over ``X``).

    ``unroll`` > 1 (a speed study): the substeps of a sample are unrolled and the scan over
    samples is unrolled ``unroll`` times; the physics is the same."""
    dt = mx.opt.timestep
    targets = get_robot(robot).targets

    def one(u):
        def sample(d, s):
            def substep(i, d):
                t = (s * sub + i) * dt
                d = d.replace(ctrl=targets(u, t, omega))
                return mjx.step(mx, d)

            d = jax.lax.fori_loop(0, sub, substep, d, unroll=unroll > 1)
            return d, d.sensordata

        _, sens = jax.lax.scan(sample, d0, jnp.arange(samples), unroll=unroll)
        return sens

    return jax.vmap(one)(X)


def sensors_of(scene: Scene, X, episode: Episode):
    """:func:`rollout_sensors_jit` of ``scene`` with ``episode``'s settings: ``(N, samples,
    n_sensor)``."""
    return rollout_sensors_jit(scene.mx, scene.d0, X, samples=episode.samples, sub=episode.sub,
                               omega=episode.omega, unroll=episode.unroll, robot=episode.robot)
