"""The sweep configuration's schema: fields, defaults and the validated, resolved config
(``SweepConfig``). The YAML fields, all optional, with their defaults:

    name: demo                       # run folder name under runs/ unless --out is given
    seeds: [0]                       # list of ints, or an int n meaning [0, n)
    backend: native                  # auto | mjx | native (--backend overrides)
    simulation: {episode_s: 2.0}     # keyword arguments of trgo_jax.sim.make_evaluator
    source:
      terrain: E0
      algorithm: same                # same (each target algorithm evolves its own source) | nsga2 | rmmeda | mopso
      pop_size: 200
      generations: 100
      pop_s: 100                     # POP_S = the best pop_s by non-dominated sorting
    sampling: tripod                 # trgo_jax.robots.hexapod.sample mode of every random gait sample
    targets: [E1, E2, E3]
    algorithms: [nsga2, rmmeda, mopso]
    strategies: [random, platdata, trgo]
    pop_size: 200
    generations: 100
    benchmark_generation: 10         # Tr-GO's mean objectives after this many generations = Table III's bar
    checkpoint_every: 5              # generations between atomic checkpoints of a cell
    hv_ref: {default: [25.0, 10.0]}  # hypervolume reference point (f1, f2) per terrain name
    algorithm_params: {nsga2: {}, rmmeda: {}, mopso: {}}   # keyword arguments of trgo_jax.moea.<alg>
    transfer: {}                     # keyword arguments of trgo_jax.transfer.initial_population

The hypervolume reference (25, 10) sits above every valid f1 = 1/Wv (< 1/(0.5 e^{-pi^2/4})
~= 23.6, trgo_jax.objectives) and below the failure penalty (100), so a fallen or reversed gait
contributes exactly zero hypervolume and any walking gait with St < 10 contributes.
trgo_jax.study.core.validate checks a raw mapping against it; trgo_jax.study.core.config reads files.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path

ALGORITHMS = ("nsga2", "rmmeda", "mopso")
PAPER_STRATEGIES = ("random", "platdata", "trgo")
"""The paper's three strategies: the default grid (trgo_jax.transfer.STRATEGIES lists them all)."""
BACKENDS = ("auto", "mjx", "native")
DEFAULT_HV_REF = (25.0, 10.0)


def terrain_name(terrain: str) -> str:
    """The name results are filed under: a terrain name as is (E2_h0.6), a YAML path's stem."""
    if terrain.endswith((".yaml", ".yml")) or "/" in terrain or "\\" in terrain:
        return Path(terrain).stem
    return terrain


class ConfigError(ValueError):
    """A sweep configuration is invalid; the message names the field and the allowed values."""


def fail(field_name: str, value, allowed: str) -> None:
    """Raise the ConfigError of a field: its name, the value it got and what is allowed."""
    raise ConfigError(f"config field '{field_name}': got {value!r}; allowed: {allowed}")


@dataclass(frozen=True)
class SourceConfig:
    terrain: str = "E0"
    algorithm: str = "same"
    pop_size: int = 200
    generations: int = 100
    pop_s: int = 100


@dataclass(frozen=True)
class SweepConfig:
    """The validated, resolved sweep. `to_dict()` is what the run folder records."""

    name: str = "sweep"
    description: str = ""
    seeds: tuple[int, ...] = (0,)
    backend: str = "native"
    sampling: str = "tripod"
    robot: str = "hexapod"
    simulation: dict = field(default_factory=lambda: {"episode_s": 5.0})
    source: SourceConfig = SourceConfig()
    targets: tuple[str, ...] = ("E1", "E2", "E3")
    algorithms: tuple[str, ...] = ALGORITHMS
    strategies: tuple[str, ...] = PAPER_STRATEGIES
    pop_size: int = 200
    generations: int = 100
    benchmark_generation: int = 10
    checkpoint_every: int = 5
    hv_ref: dict = field(default_factory=lambda: {"default": list(DEFAULT_HV_REF)})
    algorithm_params: dict = field(default_factory=dict)
    transfer: dict = field(default_factory=dict)

    def source_algorithm(self, algorithm: str) -> str:
        """The algorithm that evolves the source population used by `algorithm`'s targets."""
        return algorithm if self.source.algorithm == "same" else self.source.algorithm

    def hv_reference(self, terrain: str) -> tuple[float, float]:
        ref = self.hv_ref.get(terrain, self.hv_ref["default"])
        return float(ref[0]), float(ref[1])

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "description": self.description,
            "seeds": list(self.seeds),
            "backend": self.backend,
            "sampling": self.sampling,
            "robot": self.robot,
            "simulation": copy.deepcopy(self.simulation),
            "source": dict(vars(self.source)),
            "targets": list(self.targets),
            "algorithms": list(self.algorithms),
            "strategies": list(self.strategies),
            "pop_size": self.pop_size,
            "generations": self.generations,
            "benchmark_generation": self.benchmark_generation,
            "checkpoint_every": self.checkpoint_every,
            "hv_ref": copy.deepcopy(self.hv_ref),
            "algorithm_params": copy.deepcopy(self.algorithm_params),
            "transfer": copy.deepcopy(self.transfer),
        }

