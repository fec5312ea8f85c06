"""Validation of a sweep configuration (trgo_jax.study.core.schema; docs/experiments.md).

Every field is checked before any simulation runs; an error names the field, the value and what
is allowed, so that a typo in a 4-hour sweep fails in a second, not at cell 17.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
from typing import Any

from trgo_jax.study.core.schema import (ALGORITHMS, BACKENDS, DEFAULT_HV_REF, PAPER_STRATEGIES, ConfigError, SourceConfig,
                     SweepConfig, terrain_name)

_TOP_KEYS = {
    "name", "seeds", "backend", "simulation", "source", "targets", "algorithms", "strategies",
    "pop_size", "generations", "benchmark_generation", "checkpoint_every", "hv_ref",
    "algorithm_params", "transfer", "description", "sampling", "robot",
}
_SOURCE_KEYS = {"terrain", "algorithm", "pop_size", "generations", "pop_s"}
# initial_population arguments the sweep itself sets
_TRANSFER_RESERVED = {"strategy", "key", "evaluate", "n", "X_source", "F_source", "n_source", "sample_fn"}


def _algorithm_names() -> tuple[str, ...]:
    """The algorithms a config may name: every one in trgo_jax.moea's registry (``register``
    adds to it), the paper's three first."""
    from trgo_jax import moea

    return ALGORITHMS + tuple(n for n in moea.names() if n not in ALGORITHMS)


def _strategy_names() -> tuple[str, ...]:
    from trgo_jax.transfer import STRATEGIES

    return tuple(STRATEGIES)


def _fail(field_name: str, value: Any, allowed: str) -> None:
    raise ConfigError(f"config field '{field_name}': got {value!r}; allowed: {allowed}")


def _int(raw: dict, key: str, default: int, *, minimum: int, prefix: str = "") -> int:
    value = raw.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int):
        _fail(prefix + key, value, f"an integer >= {minimum}")
    if value < minimum:
        _fail(prefix + key, value, f"an integer >= {minimum}")
    return value


def _choice_list(raw: dict, key: str, default: tuple[str, ...], *, allowed: tuple[str, ...] | None,
                 check=None) -> tuple[str, ...]:
    value = raw.get(key, list(default))
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not value:
        _fail(key, value, "a non-empty list" + (f" of {', '.join(allowed)}" if allowed else ""))
    for item in value:
        if not isinstance(item, str):
            _fail(key, item, "names (strings)")
        if allowed is not None and item not in allowed:
            _fail(key, item, ", ".join(allowed))
        if check is not None:
            check(key, item)
    if len(set(value)) != len(value):
        _fail(key, value, "a list without duplicates")
    return tuple(value)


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
    _fail(field_name, value, allowed + (" (or null for the default)" if "None" in names else ""))


def _check_kwargs(field_name: str, kwargs: Any, fn) -> dict:
    """kwargs must be a mapping of keyword arguments that `fn` accepts, each of the type its
    annotation names."""
    if kwargs is None:
        return {}
    if not isinstance(kwargs, dict):
        _fail(field_name, kwargs, "a mapping of keyword arguments")
    params = inspect.signature(fn).parameters
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return dict(kwargs)
    names = [n for n, p in params.items()
             if p.kind in (inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)]
    for key, value in kwargs.items():
        if key not in names:
            _fail(f"{field_name}.{key}", key, ", ".join(names))
        _check_type(f"{field_name}.{key}", value, params[key].annotation)
    return dict(kwargs)


def _check_physics(physics: Any, robot) -> None:
    """simulation.physics: options of the robot's model (its ``physics_options``), the named ones
    among their allowed values."""
    from trgo_jax.robots import arena
    from trgo_jax.sim.evaluator import COLLIDERS

    if not isinstance(physics, dict):
        _fail("simulation.physics", physics, f"a mapping of {robot.name} physics options: "
              + ", ".join(robot.physics_options))
    for key in physics:
        if key not in robot.physics_options:
            _fail(f"simulation.physics.{key}", key, ", ".join(robot.physics_options))
    choices = {"collider": COLLIDERS, "contact": arena.CONTACTS, "solver": arena.SOLVERS, "cone": arena.CONES}
    for key, allowed in choices.items():
        if key in physics and physics[key] not in allowed:
            _fail(f"simulation.physics.{key}", physics[key], ", ".join(allowed))


def validate(raw: dict, *, check_modules: bool = True) -> SweepConfig:
    """Validate a raw YAML mapping and resolve defaults. Raises ConfigError.

    With `check_modules` (the default), names are looked up in the library's registries
    (algorithms, strategies, robots and their sampling modes, physics options), terrains are
    loaded, algorithm parameters are passed to the algorithm constructors and simulation/transfer
    keywords are checked against the signatures of `make_evaluator` and `initial_population`, so
    that nothing fails after the compute has started. Without, the mapping is checked against
    the schema alone and nothing imports JAX: a report reads the config its sweep recorded.
    """
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ConfigError(f"config must be a mapping of fields, got {type(raw).__name__}")
    for key in raw:
        if key not in _TOP_KEYS:
            _fail(key, key, ", ".join(sorted(_TOP_KEYS)))

    name = raw.get("name", "sweep")
    if not isinstance(name, str) or not name or any(c in name for c in "/\\ ") or name.startswith("."):
        _fail("name", name, "a non-empty folder name without '/', '\\', spaces or a leading '.'")
    description = raw.get("description", "")
    if not isinstance(description, str):
        _fail("description", description, "a string")

    seeds = raw.get("seeds", [0])
    if isinstance(seeds, int) and not isinstance(seeds, bool):
        if seeds < 1:
            _fail("seeds", seeds, "a positive count or a list of non-negative integers")
        seeds = list(range(seeds))
    if (not isinstance(seeds, list) or not seeds
            or any(isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in seeds)):
        _fail("seeds", seeds, "a positive count or a non-empty list of non-negative integers")
    if len(set(seeds)) != len(seeds):
        _fail("seeds", seeds, "a list without duplicates")

    backend = raw.get("backend", "native")
    if backend not in BACKENDS:
        _fail("backend", backend, ", ".join(BACKENDS))

    simulation = raw.get("simulation", {"episode_s": 5.0})
    if not isinstance(simulation, dict):
        _fail("simulation", simulation, "a mapping of make_evaluator keyword arguments")
    if "episode_s" in simulation:
        ep = simulation["episode_s"]
        if isinstance(ep, bool) or not isinstance(ep, (int, float)) or not ep > 0 or not math.isfinite(ep):
            _fail("simulation.episode_s", ep, "a positive number of seconds")
    if "backend" in simulation or "terrain" in simulation:
        _fail("simulation", sorted(simulation), "evaluator options other than terrain and backend "
              "(set 'backend' at the top level)")

    rs = raw.get("source", {}) or {}
    if not isinstance(rs, dict):
        _fail("source", rs, "a mapping with " + ", ".join(sorted(_SOURCE_KEYS)))
    for key in rs:
        if key not in _SOURCE_KEYS:
            _fail(f"source.{key}", key, ", ".join(sorted(_SOURCE_KEYS)))
    src_terrain = rs.get("terrain", "E0")
    if not isinstance(src_terrain, str):
        _fail("source.terrain", src_terrain, "a terrain name or path")
    src_alg = rs.get("algorithm", "same")
    if check_modules and src_alg not in ("same",) + _algorithm_names():
        _fail("source.algorithm", src_alg, "same, " + ", ".join(_algorithm_names()))
    robot = raw.get("robot", "hexapod")
    sampling = raw.get("sampling", "tripod" if robot == "hexapod" else "template")
    for key, value in (("source.algorithm", src_alg), ("robot", robot), ("sampling", sampling)):
        if not (check_modules or isinstance(value, str)):
            _fail(key, value, "a name")
    if check_modules:
        from trgo_jax import robots

        if robot not in robots.robot_names():
            _fail("robot", robot, ", ".join(robots.robot_names()))
        modes = robots.get_robot(robot).sample_modes
        if sampling not in modes:
            _fail("sampling", sampling, ", ".join(modes))
    if "robot" in simulation:
        _fail("simulation.robot", simulation["robot"], "the top-level field robot instead")
    if check_modules and "physics" in simulation:
        _check_physics(simulation["physics"], robots.get_robot(robot))
    source = SourceConfig(
        terrain=src_terrain,
        algorithm=src_alg,
        pop_size=_int(rs, "pop_size", 200, minimum=2, prefix="source."),
        generations=_int(rs, "generations", 100, minimum=0, prefix="source."),
        pop_s=_int(rs, "pop_s", 100, minimum=1, prefix="source."),
    )
    if source.pop_s > source.pop_size:
        _fail("source.pop_s", source.pop_s,
              f"an integer <= source.pop_size ({source.pop_size}): POP_S is taken from the source population")

    targets = _choice_list(raw, "targets", ("E1", "E2", "E3"), allowed=None)
    stems = [terrain_name(t) for t in targets]
    if len(set(stems)) != len(stems):  # results are filed under the terrain's name
        _fail("targets", targets, "terrains with distinct names (file stems)")
    algorithms = _choice_list(raw, "algorithms", ALGORITHMS, allowed=_algorithm_names() if check_modules else None)
    strategies = _choice_list(raw, "strategies", PAPER_STRATEGIES, allowed=_strategy_names() if check_modules else None)

    pop_size = _int(raw, "pop_size", 200, minimum=2)
    if pop_size < source.pop_s:
        _fail("pop_size", pop_size,
              f"an integer >= source.pop_s ({source.pop_s}): the target population must hold POP_S")
    generations = _int(raw, "generations", 100, minimum=1)
    bench = _int(raw, "benchmark_generation", min(10, generations), minimum=0)
    if bench > generations:
        _fail("benchmark_generation", bench, f"an integer in [0, generations={generations}]")
    ckpt = _int(raw, "checkpoint_every", 5, minimum=1)

    hv_raw = raw.get("hv_ref", {"default": list(DEFAULT_HV_REF)})
    if isinstance(hv_raw, list):
        hv_raw = {"default": hv_raw}
    if not isinstance(hv_raw, dict):
        _fail("hv_ref", hv_raw, "a pair [f1_ref, f2_ref] or a mapping terrain -> pair (key 'default' for the rest)")
    hv_ref = {"default": list(DEFAULT_HV_REF)}
    for key, ref in hv_raw.items():
        if (not isinstance(ref, (list, tuple)) or len(ref) != 2
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0 or not math.isfinite(v)
                       for v in ref)):
            _fail(f"hv_ref.{key}", ref, "a pair of positive numbers [f1_ref, f2_ref]")
        hv_ref[str(key)] = [float(ref[0]), float(ref[1])]
    for key in hv_ref:
        if key != "default" and key not in {terrain_name(t) for t in targets + (source.terrain,)}:
            _fail(f"hv_ref.{key}", key, "'default' or one of the terrains " + ", ".join((source.terrain,) + targets))

    alg_params = raw.get("algorithm_params", {}) or {}
    if not isinstance(alg_params, dict):
        _fail("algorithm_params", alg_params, "a mapping algorithm -> keyword arguments")
    for key in alg_params:
        if check_modules and key not in _algorithm_names():
            _fail(f"algorithm_params.{key}", key, ", ".join(_algorithm_names()))
    transfer = raw.get("transfer", {}) or {}
    if not isinstance(transfer, dict):
        _fail("transfer", transfer, "a mapping of initial_population keyword arguments")
    for key in transfer:
        if key in _TRANSFER_RESERVED:
            _fail(f"transfer.{key}", key, "initial_population options other than "
                  + ", ".join(sorted(_TRANSFER_RESERVED)) + " (the sweep sets those)")

    cfg = SweepConfig(
        name=name, description=description, seeds=tuple(seeds), backend=backend, sampling=sampling, robot=robot,
        simulation=dict(simulation), source=source, targets=targets, algorithms=algorithms,
        strategies=strategies, pop_size=pop_size, generations=generations,
        benchmark_generation=bench, checkpoint_every=ckpt, hv_ref=hv_ref,
        algorithm_params={k: dict(v or {}) for k, v in alg_params.items()}, transfer=dict(transfer),
    )
    if check_modules:
        _check_modules(cfg)
    return cfg


def _check_modules(cfg: SweepConfig) -> None:
    """Checks that need the library: terrains load, keyword arguments are accepted."""
    from trgo_jax import moea, sim, transfer

    for name in (cfg.source.terrain,) + cfg.targets:
        _check_terrain("source.terrain" if name == cfg.source.terrain else "targets", name)
    _check_kwargs("simulation", cfg.simulation, sim.make_evaluator)
    _check_kwargs("transfer", cfg.transfer, transfer.initial_population)
    if "trgo" in cfg.strategies:  # the config's own inner-solver settings, as trgo runs them
        from trgo_jax.transfer import inner

        solver = cfg.transfer.get("solver", "es")
        if solver not in inner.SOLVERS:
            _fail("transfer.solver", solver, ", ".join(inner.SOLVERS))
        try:
            inner.make_config(solver, cfg.transfer.get("solver_options"))
        except (TypeError, ValueError) as err:
            raise ConfigError(f"config field 'transfer.solver_options': {err}") from None
        nt = cfg.transfer.get("n_target_samples")
        if nt is not None and (isinstance(nt, bool) or not isinstance(nt, int) or nt < 1):
            _fail("transfer.n_target_samples", nt, "a positive integer (default: pop_size - pop_s)")
        if nt is None and cfg.pop_size - cfg.source.pop_s < 1:
            _fail("pop_size", cfg.pop_size, f"an integer > source.pop_s ({cfg.source.pop_s}) for strategy trgo, "
                  "which samples pop_size - pop_s target gaits (or set transfer.n_target_samples)")
        dim = cfg.transfer.get("dim", 20)
        # TCA needs dim < m + kept target samples; kept >= 1 is all that is known before the run
        if isinstance(dim, bool) or not isinstance(dim, int) or not 1 <= dim <= cfg.source.pop_s:
            _fail("transfer.dim", dim, f"an integer in [1, source.pop_s = {cfg.source.pop_s}] "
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
            _fail(f"algorithm_params.{alg}", params, "a mapping of keyword arguments")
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

