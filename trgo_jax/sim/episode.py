"""One episode's static settings and its objectives from the IMU samples, for every backend.

A backend simulates gaits and records the robot's sensors at ``SAMPLE_HZ``; :func:`metrics_of`
turns those samples into an :class:`~trgo_jax.objectives.Evaluation`, traced inside MJX's
rollout or jitted on its own for samples simulated on the host (:func:`samples_to_metrics`).
"""

from __future__ import annotations

import dataclasses
import functools

import jax

from trgo_jax import objectives
from trgo_jax.objectives import Evaluation
from trgo_jax.robots import Robot, get_robot

SAMPLE_HZ = 100.0  # IMU sampling rate of the objectives (paper: 100 Hz)


@dataclasses.dataclass(frozen=True)
class Episode:
    """The static settings of one compiled rollout (hashable: a ``jit`` static argument).

    samples: IMU samples per episode (100 Hz); sub: physics steps per sample; omega: gait
    frequency (rad/s); episode_s: T (s); penalty: objectives of a failed gait; target_distance:
    m, or None for the default; robot: whose controller and sensor layout; fall_tilt_deg: tilt
    that counts as rolled over; unroll: loop unrolling (a speed study)."""

    samples: int
    sub: int
    omega: float
    episode_s: float
    penalty: float
    target_distance: float | None
    robot: Robot = dataclasses.field(default_factory=get_robot)
    fall_tilt_deg: float = objectives.FALL_TILT_DEG
    unroll: int = 1

    @property
    def steps(self) -> int:
        """Physics steps of the episode."""
        return self.samples * self.sub


def metrics_of(sens, p0, episode: Episode) -> Evaluation:
    """:class:`~trgo_jax.objectives.Evaluation` of sensor samples ``sens (N, S, n_sensor)`` laid
    out as ``episode.robot.sensors``, torso start ``p0 (3,)`` (traceable)."""
    layout = episode.robot.sensors
    return Evaluation.of(jax.vmap(
        lambda s: objectives.evaluate_samples(
            s[:, layout.pos], s[:, layout.quat], s[:, layout.acc], s[:, layout.touch], p0,
            episode.episode_s, episode.penalty, target_distance=episode.target_distance,
            fall_tilt_deg=episode.fall_tilt_deg)
    )(sens))


def samples_to_metrics(episode: Episode):
    """A jitted ``sens (N, S, n_sensor), p0 (3,) -> Evaluation`` for host-simulated samples."""
    return jax.jit(functools.partial(metrics_of, episode=episode))
