"""The grid of a study as units of work, and the keys that make every cell reproducible.

A source unit evolves (algorithm, seeds) on the source terrain from a random population and
keeps POP_S; every target cell of that algorithm reuses it. A target unit is (terrain, algorithm,
strategy, seeds). With a jittable backend a unit holds all seeds of a cell (batched with vmap);
otherwise one seed, so that its wall time is its own.

Every key is derived from (seed, unit identity) by ``fold_in`` of stable hashes of the names, and
generation g uses ``fold_in(cell_key, g)``, never the order of execution, so that ``--shard``,
resume and a single uninterrupted run give the same numbers.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

from trgo_jax.study.core.schema import ConfigError, SweepConfig, terrain_name


@dataclass(frozen=True)
class Unit:
    """One piece of work: a source run or a target cell, over one or more seeds."""

    phase: str  # "source" | "target"
    terrain: str
    algorithm: str
    strategy: str  # "random" for source units
    seeds: tuple[int, ...]

    @property
    def uid(self) -> str:
        seeds = "-".join(str(s) for s in self.seeds)
        if self.phase == "source":
            return f"source__{self.algorithm}__s{seeds}"
        return f"{terrain_name(self.terrain)}__{self.algorithm}__{self.strategy}__s{seeds}"

    def cell_id(self, seed: int) -> str:
        """The name of the cell of ``seed`` (its result files' stem)."""
        if self.phase == "source":
            return f"{self.algorithm}__s{seed}"
        return f"{terrain_name(self.terrain)}__{self.algorithm}__{self.strategy}__s{seed}"

    def cell_ids(self) -> list[str]:
        return [self.cell_id(s) for s in self.seeds]


def stable_hash(*names: str) -> int:
    """A 31-bit hash of names that is the same in every process (unlike hash())."""
    return zlib.crc32("|".join(names).encode()) & 0x7FFFFFFF


def cell_key(unit: Unit, seed: int):
    """The key of the cell of ``seed`` in ``unit``: a function of its identity alone."""
    import jax  # here, not at the top: the report reads cells without JAX

    key = jax.random.PRNGKey(seed)
    return jax.random.fold_in(key, stable_hash(unit.phase, terrain_name(unit.terrain), unit.algorithm, unit.strategy))


def expand(cfg: SweepConfig, batch_seeds: bool) -> tuple[list[Unit], list[Unit]]:
    """(source units, target units) of the whole sweep, in a fixed order.

    Target units are ordered by the source they need, so that a contiguous shard mostly needs
    one source run.
    """
    seed_groups = [tuple(cfg.seeds)] if batch_seeds else [(s,) for s in cfg.seeds]
    src_algs = []
    for alg in cfg.algorithms:
        if cfg.source_algorithm(alg) not in src_algs:
            src_algs.append(cfg.source_algorithm(alg))
    sources = [Unit("source", cfg.source.terrain, a, "random", g) for a in src_algs for g in seed_groups]
    targets = [Unit("target", t, alg, st, g)
               for sa in src_algs for g in seed_groups
               for alg in cfg.algorithms if cfg.source_algorithm(alg) == sa
               for t in cfg.targets for st in cfg.strategies]
    return sources, targets


def needs_source(unit: Unit) -> bool:
    """Whether a target unit's initial population is built from the source population (the
    Random strategy's is not: it can run before or beside the source runs)."""
    return unit.phase == "target" and unit.strategy != "random"


def shard(units: list[Unit], k: int, n: int) -> list[Unit]:
    """The k-th of n contiguous blocks (deterministic; block sizes differ by at most one)."""
    lo, hi = (k * len(units)) // n, ((k + 1) * len(units)) // n
    return units[lo:hi]


def parse_seeds(text: str, seeds: tuple[int, ...]) -> tuple[int, ...]:
    """--seeds "3,4": those of the config's `seeds`, in the config's order."""
    allowed = f"a comma-separated subset of the config's seeds {list(seeds)}"
    try:
        chosen = [int(t) for t in text.split(",")]
    except ValueError:
        raise ConfigError(f"--seeds: got {text!r}; allowed: {allowed}") from None
    if not chosen or len(set(chosen)) != len(chosen) or not set(chosen) <= set(seeds):
        raise ConfigError(f"--seeds: got {text!r}; allowed: {allowed}")
    return tuple(s for s in seeds if s in chosen)


def parse_shard(text: str) -> tuple[int, int]:
    try:
        k, n = (int(v) for v in text.split("/"))
    except ValueError:
        raise ConfigError(f"--shard: got {text!r}; allowed: K/N with integers 0 <= K < N") from None
    if not (n >= 1 and 0 <= k < n):
        raise ConfigError(f"--shard: got {text!r}; allowed: K/N with integers 0 <= K < N")
    return k, n
