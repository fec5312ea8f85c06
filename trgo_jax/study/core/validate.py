"""Validation of a sweep configuration (trgo_jax.study.core.schema; docs/experiments.md).

Every field is checked before any simulation runs; an error names the field, the value and what
is allowed, so that a typo in a 4-hour sweep fails in a second, not at cell 17.
"""

from __future__ import annotations

import math

from trgo_jax.study.core import library
from trgo_jax.study.core.schema import (ALGORITHMS, BACKENDS, DEFAULT_HV_REF, PAPER_STRATEGIES, ConfigError, SourceConfig,
                                        SweepConfig, fail, terrain_name)

_TOP_KEYS = {
    "name", "seeds", "backend", "simulation", "source", "targets", "algorithms", "strategies",
    "pop_size", "generations", "benchmark_generation", "checkpoint_every", "hv_ref",
    "algorithm_params", "transfer", "description", "sampling", "robot",
}
_SOURCE_KEYS = {"terrain", "algorithm", "pop_size", "generations", "pop_s"}
# initial_population arguments the sweep itself sets
_TRANSFER_RESERVED = {"strategy", "key", "evaluate", "n", "X_source", "F_source", "n_source", "sample_fn"}


def _int(raw: dict, key: str, default: int, *, minimum: int, prefix: str = "") -> int:
    value = raw.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int):
        fail(prefix + key, value, f"an integer >= {minimum}")
    if value < minimum:
        fail(prefix + key, value, f"an integer >= {minimum}")
    return value


def _choice_list(raw: dict, key: str, default: tuple[str, ...], *, allowed: tuple[str, ...] | None,
                 check=None) -> tuple[str, ...]:
    value = raw.get(key, list(default))
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not value:
        fail(key, value, "a non-empty list" + (f" of {', '.join(allowed)}" if allowed else ""))
    for item in value:
        if not isinstance(item, str):
            fail(key, item, "names (strings)")
        if allowed is not None and item not in allowed:
            fail(key, item, ", ".join(allowed))
        if check is not None:
            check(key, item)
    if len(set(value)) != len(value):
        fail(key, value, "a list without duplicates")
    return tuple(value)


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
            fail(key, key, ", ".join(sorted(_TOP_KEYS)))

    name = raw.get("name", "sweep")
    if not isinstance(name, str) or not name or any(c in name for c in "/\\ ") or name.startswith("."):
        fail("name", name, "a non-empty folder name without '/', '\\', spaces or a leading '.'")
    description = raw.get("description", "")
    if not isinstance(description, str):
        fail("description", description, "a string")

    seeds = raw.get("seeds", [0])
    if isinstance(seeds, int) and not isinstance(seeds, bool):
        if seeds < 1:
            fail("seeds", seeds, "a positive count or a list of non-negative integers")
        seeds = list(range(seeds))
    if (not isinstance(seeds, list) or not seeds
            or any(isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in seeds)):
        fail("seeds", seeds, "a positive count or a non-empty list of non-negative integers")
    if len(set(seeds)) != len(seeds):
        fail("seeds", seeds, "a list without duplicates")

    backend = raw.get("backend", "native")
    if backend not in BACKENDS:
        fail("backend", backend, ", ".join(BACKENDS))

    simulation = raw.get("simulation", {"episode_s": 5.0})
    if not isinstance(simulation, dict):
        fail("simulation", simulation, "a mapping of make_evaluator keyword arguments")
    if "episode_s" in simulation:
        ep = simulation["episode_s"]
        if isinstance(ep, bool) or not isinstance(ep, (int, float)) or not ep > 0 or not math.isfinite(ep):
            fail("simulation.episode_s", ep, "a positive number of seconds")
    if "backend" in simulation or "terrain" in simulation:
        fail("simulation", sorted(simulation), "evaluator options other than terrain and backend "
              "(set 'backend' at the top level)")

    rs = raw.get("source", {}) or {}
    if not isinstance(rs, dict):
        fail("source", rs, "a mapping with " + ", ".join(sorted(_SOURCE_KEYS)))
    for key in rs:
        if key not in _SOURCE_KEYS:
            fail(f"source.{key}", key, ", ".join(sorted(_SOURCE_KEYS)))
    src_terrain = rs.get("terrain", "E0")
    if not isinstance(src_terrain, str):
        fail("source.terrain", src_terrain, "a terrain name or path")
    src_alg = rs.get("algorithm", "same")
    if check_modules and src_alg not in ("same",) + library.algorithm_names():
        fail("source.algorithm", src_alg, "same, " + ", ".join(library.algorithm_names()))
    robot = raw.get("robot", "hexapod")
    sampling = raw.get("sampling", "tripod" if robot == "hexapod" else "template")
    for key, value in (("source.algorithm", src_alg), ("robot", robot), ("sampling", sampling)):
        if not (check_modules or isinstance(value, str)):
            fail(key, value, "a name")
    if check_modules:
        library.check_robot(robot, sampling)
    if "robot" in simulation:
        fail("simulation.robot", simulation["robot"], "the top-level field robot instead")
    if check_modules and "physics" in simulation:
        library.check_physics(simulation["physics"], robot)
    source = SourceConfig(
        terrain=src_terrain,
        algorithm=src_alg,
        pop_size=_int(rs, "pop_size", 200, minimum=2, prefix="source."),
        generations=_int(rs, "generations", 100, minimum=0, prefix="source."),
        pop_s=_int(rs, "pop_s", 100, minimum=1, prefix="source."),
    )
    if source.pop_s > source.pop_size:
        fail("source.pop_s", source.pop_s,
              f"an integer <= source.pop_size ({source.pop_size}): POP_S is taken from the source population")

    targets = _choice_list(raw, "targets", ("E1", "E2", "E3"), allowed=None)
    stems = [terrain_name(t) for t in targets]
    if len(set(stems)) != len(stems):  # results are filed under the terrain's name
        fail("targets", targets, "terrains with distinct names (file stems)")
    algorithms = _choice_list(raw, "algorithms", ALGORITHMS, allowed=library.algorithm_names() if check_modules else None)
    strategies = _choice_list(raw, "strategies", PAPER_STRATEGIES, allowed=library.strategy_names() if check_modules else None)

    pop_size = _int(raw, "pop_size", 200, minimum=2)
    if pop_size < source.pop_s:
        fail("pop_size", pop_size,
              f"an integer >= source.pop_s ({source.pop_s}): the target population must hold POP_S")
    generations = _int(raw, "generations", 100, minimum=1)
    bench = _int(raw, "benchmark_generation", min(10, generations), minimum=0)
    if bench > generations:
        fail("benchmark_generation", bench, f"an integer in [0, generations={generations}]")
    ckpt = _int(raw, "checkpoint_every", 5, minimum=1)

    hv_raw = raw.get("hv_ref", {"default": list(DEFAULT_HV_REF)})
    if isinstance(hv_raw, list):
        hv_raw = {"default": hv_raw}
    if not isinstance(hv_raw, dict):
        fail("hv_ref", hv_raw, "a pair [f1_ref, f2_ref] or a mapping terrain -> pair (key 'default' for the rest)")
    hv_ref = {"default": list(DEFAULT_HV_REF)}
    for key, ref in hv_raw.items():
        if (not isinstance(ref, (list, tuple)) or len(ref) != 2
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0 or not math.isfinite(v)
                       for v in ref)):
            fail(f"hv_ref.{key}", ref, "a pair of positive numbers [f1_ref, f2_ref]")
        hv_ref[str(key)] = [float(ref[0]), float(ref[1])]
    for key in hv_ref:
        if key != "default" and key not in {terrain_name(t) for t in targets + (source.terrain,)}:
            fail(f"hv_ref.{key}", key, "'default' or one of the terrains " + ", ".join((source.terrain,) + targets))

    alg_params = raw.get("algorithm_params", {}) or {}
    if not isinstance(alg_params, dict):
        fail("algorithm_params", alg_params, "a mapping algorithm -> keyword arguments")
    for key in alg_params:
        if check_modules and key not in library.algorithm_names():
            fail(f"algorithm_params.{key}", key, ", ".join(library.algorithm_names()))
    transfer = raw.get("transfer", {}) or {}
    if not isinstance(transfer, dict):
        fail("transfer", transfer, "a mapping of initial_population keyword arguments")
    for key in transfer:
        if key in _TRANSFER_RESERVED:
            fail(f"transfer.{key}", key, "initial_population options other than "
                  + ", ".join(sorted(_TRANSFER_RESERVED)) + " (the sweep sets those)")

    cfg = SweepConfig(
        name=name, description=description, seeds=tuple(seeds), backend=backend, sampling=sampling, robot=robot,
        simulation=dict(simulation), source=source, targets=targets, algorithms=algorithms,
        strategies=strategies, pop_size=pop_size, generations=generations,
        benchmark_generation=bench, checkpoint_every=ckpt, hv_ref=hv_ref,
        algorithm_params={k: dict(v or {}) for k, v in alg_params.items()}, transfer=dict(transfer),
    )
    if check_modules:
        library.check_modules(cfg)
    return cfg
