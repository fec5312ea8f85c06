"""What the simulators and objectives need to know about a robot: the :class:`Robot` record.

A robot is data plus pure functions, like an environment of MuJoCo Playground's registry: how to
build its MuJoCo model on a terrain, how a decision vector becomes servo targets, where it
starts, where its sensors sit in ``sensordata``, and how random gaits are drawn. The backends
(:mod:`trgo_jax.sim`) and the objectives (:mod:`trgo_jax.objectives`) read nothing else, so a
new robot is one module that builds such a record and registers it
(:func:`trgo_jax.robots.register_robot`).
"""

from __future__ import annotations

import dataclasses
from typing import Callable

import mujoco
import numpy as np


@dataclasses.dataclass(frozen=True)
class SensorLayout:
    """Where the objectives' inputs sit in a model's ``sensordata`` (``n_sensor`` values a step).

    ``acc``: accelerometer (3) of the torso's IMU site, m/s^2 in the IMU frame; ``quat``: its
    framequat (4, w x y z); ``pos``: its framepos (3, m, world); ``touch``: contact counts, first
    every robot-terrain contact, then one per foot, so that their difference counts the contacts
    of the other parts (``trgo_jax.objectives``' ``body_contact``)."""

    acc: slice
    quat: slice
    pos: slice
    touch: slice
    n_sensor: int

    def __post_init__(self):
        sizes = {"acc": 3, "quat": 4, "pos": 3}
        for name, size in sizes.items():
            s = getattr(self, name)
            if not isinstance(s, slice) or s.stop - s.start != size:
                raise ValueError(f"sensor layout: {name} must be a slice of {size} values, got {s!r}")
        if not isinstance(self.touch, slice) or self.touch.stop - self.touch.start < 2:
            raise ValueError(f"sensor layout: touch must be a slice of the robot's count and one per foot, "
                             f"got {self.touch!r}")
        if max(getattr(self, n).stop for n in ("acc", "quat", "pos", "touch")) > self.n_sensor:
            raise ValueError(f"sensor layout: slices reach past n_sensor = {self.n_sensor}")


@dataclasses.dataclass(frozen=True, eq=False)
class Robot:
    """A robot the engine can evaluate gaits of (hashed by identity: a ``jit`` static argument).

    - ``name``: its registry name.
    - ``n_params``: decision vector length ``D``; decision vectors live in ``[0, 1]^D``.
    - ``n_actuators``: servo targets per step (the model's ``nu``, in actuator order).
    - ``build_model(terrain, *, solver_iterations, ls_iterations, timestep, terrains=1,
      max_contacts=None, **physics) -> mujoco.MjModel``: the robot on a terrain (anything with
      ``heights (G, G)`` m and ``half_size``), heightfield placed as :mod:`trgo_jax.robots.arena`
      places it; keyframe 0 stands on z = 0.
    - ``targets(X (..., D), t (...), omega, xp) -> (..., n_actuators)``: servo targets of gaits
      ``X`` at times ``t`` (s, broadcasting against ``X``'s leading axes) for a gait frequency
      ``omega`` (rad/s); ``xp`` is numpy (controls computed in advance) or jax.numpy (inside a
      compiled rollout).
    - ``initial_qpos(m) -> (nq,)``: the start state on the model's terrain.
    - ``sensors``: the :class:`SensorLayout` of ``sensordata``.
    - ``sample(key, n, mode="template", sigma=...) -> (n, D)``: seeded random gaits, around the
      template (``"template"``) or uniform in the box (``"uniform"``), plus the robot's own names
      in ``sample_modes``.
    - ``template() -> (D,)``: a gait that walks forward (+x) on flat ground; ``standing() -> (D,)``:
      one that holds the initial posture.
    - ``fall_tilt_deg``: torso tilt counted as rolled over; ``timestep``: default physics step (s);
      ``physics_options``: the ``build_model`` keyword arguments a user may set.
    """

    name: str
    n_params: int
    n_actuators: int
    build_model: Callable[..., mujoco.MjModel]
    targets: Callable
    initial_qpos: Callable[[mujoco.MjModel], np.ndarray]
    sensors: SensorLayout
    sample: Callable[..., np.ndarray]
    template: Callable[[], np.ndarray]
    standing: Callable[[], np.ndarray]
    fall_tilt_deg: float = 60.0
    timestep: float = 0.005
    physics_options: tuple[str, ...] = ()
    sample_modes: tuple[str, ...] = ("template", "uniform")

    def __post_init__(self):
        if not (isinstance(self.name, str) and self.name):
            raise ValueError(f"robot name must be a non-empty string, got {self.name!r}")
        for field in ("n_params", "n_actuators"):
            v = getattr(self, field)
            if not (isinstance(v, int) and v >= 1):
                raise ValueError(f"robot {self.name!r}: {field} must be a positive integer, got {v!r}")
        for field in ("build_model", "targets", "initial_qpos", "sample", "template", "standing"):
            if not callable(getattr(self, field)):
                raise ValueError(f"robot {self.name!r}: {field} must be callable")
        if not isinstance(self.sensors, SensorLayout):
            raise ValueError(f"robot {self.name!r}: sensors must be a SensorLayout, got {type(self.sensors).__name__}")
        if not 0.0 < self.fall_tilt_deg < 180.0:
            raise ValueError(f"robot {self.name!r}: fall_tilt_deg must be in (0, 180), got {self.fall_tilt_deg}")

    def initial_data(self, m: mujoco.MjModel) -> mujoco.MjData:
        """``MjData`` at :attr:`initial_qpos`, forward kinematics done (sensors read)."""
        d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, 0)
        d.qpos[:] = self.initial_qpos(m)
        mujoco.mj_forward(m, d)
        return d
