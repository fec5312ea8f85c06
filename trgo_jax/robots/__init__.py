"""Robots by name: each is a :class:`~trgo_jax.robots.base.Robot` record (model builder, gait
controller, sensor layout, failure probes, gait sampler) in a module of its own.

    from trgo_jax import robots, sim
    robots.robot_names()                      # ('hexapod', 'quadruped')
    ev = sim.make_evaluator("E1", robot="quadruped")
    robots.register_robot("mine", my_robot)   # a Robot built in your own module

``"hexapod"`` (:mod:`trgo_jax.robots.hexapod`, the paper's robot) is the default everywhere.
"""

from __future__ import annotations

from trgo_jax.robots.base import Robot, SensorLayout

DEFAULT_ROBOT = "hexapod"

_REGISTRY: dict[str, Robot] = {}


def register_robot(name: str, robot: Robot, *, replace: bool = False) -> Robot:
    """Make ``robot`` available as ``name`` (to :func:`get_robot`, ``make_evaluator(robot=name)``)."""
    if not isinstance(robot, Robot):
        raise TypeError(f"register_robot: robot must be a trgo_jax.robots.Robot, got {type(robot).__name__}")
    if not (isinstance(name, str) and name):
        raise ValueError(f"register_robot: name must be a non-empty string, got {name!r}")
    if name in _REGISTRY and not replace and _REGISTRY[name] is not robot:
        raise ValueError(f"register_robot: a robot named {name!r} is registered already (pass replace=True)")
    _REGISTRY[name] = robot
    return robot


def get_robot(robot: str | Robot = DEFAULT_ROBOT) -> Robot:
    """The robot registered as ``robot``, or ``robot`` itself if it is a :class:`Robot`."""
    if isinstance(robot, Robot):
        return robot
    if robot not in _REGISTRY:
        raise ValueError(f"unknown robot {robot!r}; allowed: {', '.join(robot_names())} (or a trgo_jax.robots.Robot)")
    return _REGISTRY[robot]


def robot_names() -> tuple[str, ...]:
    """The registered robots' names, in registration order."""
    return tuple(_REGISTRY)


def _register_builtin() -> None:
    from trgo_jax.robots import hexapod, quadruped

    register_robot("hexapod", hexapod.ROBOT)
    register_robot("quadruped", quadruped.ROBOT)


_register_builtin()

__all__ = ["DEFAULT_ROBOT", "Robot", "SensorLayout", "get_robot", "register_robot", "robot_names"]
