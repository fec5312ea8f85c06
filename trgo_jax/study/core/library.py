"""The checks of a sweep configuration that need the library (trgo_jax.study.core.validate's
``check_modules``): the names its registries hold (algorithms, strategies, robots and their
sampling modes, physics options), terrains that load, and keyword arguments that
``make_evaluator``, ``initial_population`` and the algorithms accept, each of its annotated type.
Everything it imports, it imports when it checks: reading a config imports none of it.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
from typing import Any

from trgo_jax.study.core.schema import ALGORITHMS, ConfigError, SweepConfig, fail


def algorithm_names() -> tuple[str, ...]:
    """The algorithms a config may name: every one in trgo_jax.moea's registry (``register``
    adds to it), the paper's three first."""
    from trgo_jax import moea

    return ALGORITHMS + tuple(n for n in moea.names() if n not in ALGORITHMS)


def strategy_names() -> tuple[str, ...]:
    """The initial-population strategies a config may name (trgo_jax.transfer's registry)."""
    from trgo_jax.transfer import STRATEGIES

    return tuple(STRATEGIES)


def _check_terrain(key: str, name: str) -> None:
    """A terrain is a name under terrains/ or a path to a terrain YAML; it must load."""
    from trgo_jax import terrains

    try:
        terrains.load(name)
    except (ValueError, FileNotFoundError, OSError, KeyError) as err:
        try:
            names = ", ".join(terrains.available())
        except Exception:  # noqa: BLE001 - the listing is only a hint in the message
            names = "see terrains/"
        raise ConfigError(f"config field '{key}': terrain {name!r} cannot be loaded ({err}); "
                          f"allowed: {names}, or a path to a terrain YAML") from None


_TYPE_NAMES = {"int": "an integer", "float": "a number", "str": "a string", "bool": "true or false",
               "dict": "a mapping"}


def _is_type(value: Any, name: str) -> bool:
    if name == "int":
        return isinstance(value, int) and not isinstance(value, bool)
    if name == "float":
        return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    return isinstance(value, {"str": str, "bool": bool, "dict": dict}[name])


def _check_type(field_name: str, value: Any, annotation: Any) -> None:
    """`value` must have the simple type of `annotation` ("int", "float | None", "dict", ...; the
    annotation of a keyword argument or a dataclass field), so that no later comparison meets a
    string where it wants a number. Other annotations are not checked."""
    text = annotation if isinstance(annotation, str) else getattr(annotation, "__name__", str(annotation))
    names = [t.strip() for t in text.split("|")]
    if not all(t in _TYPE_NAMES or t == "None" for t in names) or names == ["None"]:
        return
    if (value is None and "None" in names) or any(_is_type(value, t) for t in names if t != "None"):
        return
    allowed = " or ".join(_TYPE_NAMES[t] for t in names if t != "None")
    fail(field_name, value, allowed + (" (or null for the default)" if "None" in names else ""))


def _check_kwargs(field_name: str, kwargs: Any, fn) -> dict:
    """kwargs must be a mapping of keyword arguments that `fn` accepts, each of the type its
    annotation names."""
    if kwargs is None:
        return {}
    if not isinstance(kwargs, dict):
        fail(field_name, kwargs, "a mapping of keyword arguments")
    params = inspect.signature(fn).parameters
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return dict(kwargs)
    names = [n for n, p in params.items()
             if p.kind in (inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)]
    for key, value in kwargs.items():
        if key not in names:
            fail(f"{field_name}.{key}", key, ", ".join(names))
        _check_type(f"{field_name}.{key}", value, params[key].annotation)
    return dict(kwargs)


def check_robot(robot: str, sampling: str) -> None:
    """``robot``: a registered robot (trgo_jax.robots); ``sampling``: one of its sampling modes."""
    from trgo_jax import robots

    if robot not in robots.robot_names():
        fail("robot", robot, ", ".join(robots.robot_names()))
    modes = robots.get_robot(robot).sample_modes
    if sampling not in modes:
        fail("sampling", sampling, ", ".join(modes))


def check_physics(physics: Any, robot_name: str) -> None:
    """simulation.physics: options of the robot's model (its ``physics_options``), the named ones
    among their allowed values."""
    from trgo_jax.robots import arena, get_robot
    from trgo_jax.sim.evaluator import COLLIDERS

    robot = get_robot(robot_name)
    if not isinstance(physics, dict):
        fail("simulation.physics", physics, f"a mapping of {robot.name} physics options: "
              + ", ".join(robot.physics_options))
    for key in physics:
        if key not in robot.physics_options:
            fail(f"simulation.physics.{key}", key, ", ".join(robot.physics_options))
    choices = {"collider": COLLIDERS, "contact": arena.CONTACTS, "solver": arena.SOLVERS, "cone": arena.CONES}
    for key, allowed in choices.items():
        if key in physics and physics[key] not in allowed:
            fail(f"simulation.physics.{key}", physics[key], ", ".join(allowed))


def check_modules(cfg: SweepConfig) -> None:
    """The checks of a resolved config that need the library: terrains load, keyword arguments
    are accepted, the inner solver's and each strategy's settings are valid."""
    from trgo_jax import moea, sim, transfer

    for name in (cfg.source.terrain,) + cfg.targets:
        _check_terrain("source.terrain" if name == cfg.source.terrain else "targets", name)
    _check_kwargs("simulation", cfg.simulation, sim.make_evaluator)
    _check_kwargs("transfer", cfg.transfer, transfer.initial_population)
    if "trgo" in cfg.strategies:  # the config's own inner-solver settings, as trgo runs them
        from trgo_jax.transfer import inner

        solver = cfg.transfer.get("solver", "es")
        if solver not in inner.SOLVERS:
            fail("transfer.solver", solver, ", ".join(inner.SOLVERS))
        try:
            inner.make_config(solver, cfg.transfer.get("solver_options"))
        except (TypeError, ValueError) as err:
            raise ConfigError(f"config field 'transfer.solver_options': {err}") from None
        nt = cfg.transfer.get("n_target_samples")
        if nt is not None and (isinstance(nt, bool) or not isinstance(nt, int) or nt < 1):
            fail("transfer.n_target_samples", nt, "a positive integer (default: pop_size - pop_s)")
        if nt is None and cfg.pop_size - cfg.source.pop_s < 1:
            fail("pop_size", cfg.pop_size, f"an integer > source.pop_s ({cfg.source.pop_s}) for strategy trgo, "
                  "which samples pop_size - pop_s target gaits (or set transfer.n_target_samples)")
        dim = cfg.transfer.get("dim", 20)
        # TCA needs dim < m + kept target samples; kept >= 1 is all that is known before the run
        if isinstance(dim, bool) or not isinstance(dim, int) or not 1 <= dim <= cfg.source.pop_s:
            fail("transfer.dim", dim, f"an integer in [1, source.pop_s = {cfg.source.pop_s}] "
                  "(TCA's latent dimension, default 20: set it for small POP_S)")
    for name in cfg.strategies:  # each strategy's own settings over the config's, simulated nowhere
        if transfer.REGISTRY[name].base in ("trgo", "best_of_k"):
            try:
                transfer.simulation_budget(name, cfg.pop_size, cfg.source.pop_s, **cfg.transfer)
            except (TypeError, ValueError) as err:
                raise ConfigError(f"config field 'transfer' (strategy {name}): {err}") from None
    used = set(cfg.algorithms) | {cfg.source_algorithm(a) for a in cfg.algorithms}
    for alg in sorted(used):
        params = cfg.algorithm_params.get(alg, {})
        if not isinstance(params, dict):
            fail(f"algorithm_params.{alg}", params, "a mapping of keyword arguments")
        defaults = getattr(moea.get(alg), "config", None)
        if dataclasses.is_dataclass(defaults):
            types = {f.name: f.type for f in dataclasses.fields(defaults)}
            for key, value in params.items():
                if key in types:
                    _check_type(f"algorithm_params.{alg}.{key}", value, types[key])
        try:
            moea.get(alg, **params)
        except (TypeError, ValueError) as err:
            raise ConfigError(f"config field 'algorithm_params.{alg}': {err}") from None
