"""Run a Tr-GO study: terrains x algorithms x initial-population strategies x seeds (docs/experiments.md).

    python -m experiments.sweep                                  # built-in demo (configs/demo.yaml)
    python -m experiments.sweep --config experiments/configs/paper.yaml --backend mjx
    python -m experiments.sweep --config quick --shard 0/2 &     # two processes share one run folder
    python -m experiments.sweep --config quick --shard 1/2
    python -m experiments.sweep --config quick --seeds 1         # one seed of it (a study grows by seeds)

Work is split into *units*. A source unit evolves (algorithm, seeds) on the source terrain from
a random population and keeps POP_S, the best `pop_s` by non-dominated rank and crowding
distance; it runs once and every target cell of that algorithm reuses its file. A target unit
is (terrain, algorithm, strategy, seeds): the strategy builds the initial population
(trgo_jax.transfer.initial_population, every simulation it spends charged to it), then the
algorithm runs `generations` generations. With a jittable backend (mjx) a unit holds all seeds
of a cell, batched with vmap, and one generation (ask -> evaluate -> tell) is one compiled
program; with the native backend the evaluation is a host call between jitted ask and tell and
a unit holds one seed, so that its wall time is its own.

Reproducibility: every key is derived from (seed, unit identity) by `fold_in` of stable hashes
of the names, generation g uses fold_in(cell_key, g), never the order of execution, so that
--shard, resume and a single uninterrupted run give the same numbers. A unit checkpoints its
full state (algorithm pytree, counters, per-generation metrics) every `checkpoint_every`
generations, written to a temporary file and renamed (atomic), its SHA-256 recorded; finished
cells are skipped. Before it computes, a sweep verifies every file of its folder and moves one
that fails into quarantine/, to be computed again (trgo_jax.study.integrity); it locks the
folder against a second sweep (trgo_jax.study.lock). Interrupting (SIGINT, e.g. Ctrl-C, or
SIGTERM, from the first line on) stops gracefully: every running unit finishes its generation,
checkpoints it and returns, and the sweep exits with status 130 without a report; the same
command resumes with nothing lost. A second signal exits at once (back to the last checkpoint).
docs/reliability.md lists the faults a run folder survives.

Costs: `evals` counts every simulated episode (initial population included: random samples,
re-evaluating POP_S on the target, TCA target samples and the inner solver of Tr-GIGP), `wall_s`
the seconds spent in the strategy and in ask/evaluate/tell, excluding JIT compilation of the
generation step (compiled ahead of time), metric logging and checkpoint I/O. On resume the wall
time of the lost generations after the last checkpoint is not charged.
"""

from __future__ import annotations

from trgo_jax.study import stop

if __name__ == "__main__":
    stop.install()  # before JAX starts: a signal while it starts would be lost (trgo_jax.study.stop)

import argparse
import dataclasses
import json
import math
import os
import shutil
import sys
import threading
import time
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import yaml

from experiments import config as config_mod
from experiments.config import ConfigError, SweepConfig, terrain_name
from trgo_jax.study import integrity
from trgo_jax.study.lock import RunFolderLocked, RunLock, holders
from trgo_jax import robots
from trgo_jax.objectives import BOOL_METRICS

HISTORY_KEYS = ("gen", "evals", "wall_s", "f1_mean", "f2_mean", "f1_min", "f2_min", "hv",
                "success_rate", "offspring_success_rate", "front_size", "F")  # F: (N, 2) population objectives
METRIC_KEYS = ("wv", "fs", "dtheta", "dx", "dy", "displacement", "fell", "reversed", "reached", "success", "stuck",
               "body_contact")
CKPT_VERSION = 1


# --------------------------------------------------------------------------- units and keys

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

    def cell_ids(self) -> list[str]:
        return [cell_id(self.phase, self.terrain, self.algorithm, self.strategy, s) for s in self.seeds]


def cell_id(phase: str, terrain: str, algorithm: str, strategy: str, seed: int) -> str:
    if phase == "source":
        return f"{algorithm}__s{seed}"
    return f"{terrain_name(terrain)}__{algorithm}__{strategy}__s{seed}"


def stable_hash(*names: str) -> int:
    """A 31-bit hash of names that is the same in every process (unlike hash())."""
    return zlib.crc32("|".join(names).encode()) & 0x7FFFFFFF


def cell_key(seed: int, phase: str, terrain: str, algorithm: str, strategy: str):
    key = jax.random.PRNGKey(seed)
    return jax.random.fold_in(key, stable_hash(phase, terrain_name(terrain), algorithm, strategy))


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


def code_version() -> str:
    """The git commit of the code that computes (+dirty if trgo_jax/, terrains/ or experiments/
    have uncommitted changes; or $TRGO_CODE_VERSION), recorded in every cell: a run folder resumed or grown across
    code changes then shows mixed versions in its report."""
    import subprocess

    if os.environ.get("TRGO_CODE_VERSION"):  # a copy of the code without its git history
        return os.environ["TRGO_CODE_VERSION"]
    root = Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--", "trgo_jax", "terrains",
                                "experiments"], capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


# --------------------------------------------------------------------------- graceful stop

class Stopped(Exception):
    """Raised by a unit that checkpointed and returned early because a stop was requested."""


STOP_MESSAGE = ("stopping after the current generation of every running unit (each checkpoints; the same "
                "command resumes; a unit still computing its initial population, Tr-GIGP's say, finishes that "
                "first)")


def machine_name() -> str:
    """Where cells are computed: the CPU (native physics runs there) and JAX's accelerator, if any."""
    from benchmarks.machine import cpu_model

    name = f"{cpu_model()} ({os.cpu_count()} cores)"
    devs = [d for d in jax.devices() if d.platform != "cpu"]
    return name + (f", {devs[0].device_kind} x{len(devs)}" if devs else "")


def say(msg: str) -> None:
    """A line on stderr that does not break the progress bar."""
    from tqdm import tqdm

    tqdm.write(msg, file=sys.stderr)


# --------------------------------------------------------------------------- files

class RunFolder:
    """Layout of a run folder.

    config.yaml            the resolved config (a restart with another config is refused)
    source/ALG__sSEED.npz  source run: final population, history, POP_S (X_s, F_s)
    cells/ID.npz, ID.json  one target cell: final population X, F and its metrics (pop_*), the
                         per-generation history (hist_*, hist_F: (G + 1, N, 2) objectives)
    checkpoints/UID.npz    the latest checkpoint of an unfinished unit
    SHA256SUMS             in the folder and in source/, cells/, checkpoints/: the SHA-256 of
                         every file written there (trgo_jax.study.integrity)
    quarantine/            files that failed verification, moved aside (their units recompute)
    locks/HOST__PID.json   one per running sweep (trgo_jax.study.lock)
    summary.csv, report.md, plots/*.png
    external_cells.txt     optional: target cell ids, one a line, finished and kept in another copy
                         of this run folder; they count as finished here (a study split between
                         machines that do not exchange every result)

    A result counts as finished when its .npz and .json are verified: :meth:`repair` checks every
    file before a sweep computes, and moves any that fails into quarantine/.
    """

    EXTERNAL = "external_cells.txt"
    CONFIG = "config.yaml"

    def __init__(self, root: Path):
        self.root = Path(root)
        self.source = self.root / "source"
        self.cells = self.root / "cells"
        self.checkpoints = self.root / "checkpoints"
        self.plots = self.root / "plots"

    def repair(self) -> list[Path]:
        """Verify the folder's results and checkpoints; quarantine (and name) each that fails.
        Returns the paths moved."""
        return integrity.repair(self.root, [self.source, self.cells, self.checkpoints], ("*.npz", "*.json"), say)

    def compact(self) -> None:
        for folder in (self.root, self.source, self.cells, self.checkpoints):
            integrity.compact(folder)

    def external_cells(self) -> set[str]:
        path = self.root / self.EXTERNAL
        return set(path.read_text().split()) if path.exists() else set()

    def create(self) -> None:
        for d in (self.root, self.source, self.cells, self.checkpoints, self.plots):
            d.mkdir(parents=True, exist_ok=True)

    def result_path(self, phase: str, cid: str) -> Path:
        return (self.source if phase == "source" else self.cells) / f"{cid}.npz"

    def checkpoint_path(self, unit: Unit) -> Path:
        return self.checkpoints / f"{unit.uid}.npz"

    def done(self, unit: Unit) -> bool:
        """Every cell of the unit has its result files, .npz and .json (or, for target cells, is
        listed in external_cells.txt; source runs are always needed here, by the targets).
        Files are verified once, by :meth:`repair`, before the sweep computes."""
        external = self.external_cells() if unit.phase != "source" else set()
        return all(c in external or (self.result_path(unit.phase, c).exists()
                                      and self.result_path(unit.phase, c).with_suffix(".json").exists())
                   for c in unit.cell_ids())


def check_writable(root: Path) -> None:
    """Fail before any compute if the run folder cannot be created or written."""
    try:
        root.mkdir(parents=True, exist_ok=True)
        probe = root / f".write-probe-{os.getpid()}"
        probe.write_text("ok")
        probe.unlink()
    except OSError as err:
        raise ConfigError(f"output folder {str(root)!r} is not writable: {err.strerror or err}") from None


GRID_FIELDS = ("targets", "algorithms", "strategies", "seeds")


def recorded_config(run: RunFolder) -> tuple[dict | None, str | None]:
    """(the config recorded in the folder, or None; why it cannot be read, or None). Read only."""
    path = run.root / RunFolder.CONFIG
    if not path.exists():
        return None, None
    problem = integrity.verify(path, record=False)
    if problem is None:
        old = yaml.safe_load(path.read_text())
        if isinstance(old, dict):
            return old, None
        problem = f"is not a mapping of config fields (a {type(old).__name__})"
    return None, problem


def config_must_be_written(run: RunFolder, cfg: SweepConfig) -> bool:
    """Whether the folder's config.yaml must be (re)written for `cfg`. Raises ConfigError when
    the folder holds another config's results. Read only.

    A config that only adds to the grid (more targets, algorithms, strategies or seeds, every
    other field equal) may reuse the folder: finished cells keep their numbers, because keys
    depend on a cell's identity only, and the recorded config becomes the larger one.
    """
    old, _ = recorded_config(run)
    resolved = cfg.to_dict()
    if old is not None and "robot" not in old:  # recorded before configs named their robot
        old = {**old, "robot": "hexapod"}
    if old is None or old == resolved:
        return old is None
    diff = sorted(k for k in set(old) | set(resolved) if old.get(k) != resolved.get(k))
    grows = all(k in GRID_FIELDS + ("name", "description") for k in diff) and all(
        isinstance(old.get(k, []), list) and set(map(str, old.get(k, []))) <= set(map(str, resolved[k]))
        for k in GRID_FIELDS)
    if not grows:
        raise ConfigError(
            f"run folder {str(run.root)!r} holds results of another config (fields differ: "
            f"{', '.join(diff)}); pass --fresh to discard them or --out for another folder")
    return True


def prepare_run_folder(run: RunFolder, cfg: SweepConfig, fresh: bool) -> None:
    """Record the resolved config; refuse to mix two configs in one folder
    (:func:`config_must_be_written`). --fresh first deletes every earlier result.

    A config.yaml that cannot be read is named, moved into quarantine/ and replaced by this
    run's: the results kept beside it are still verified file by file, and their physics is
    checked against this run's (check_same_simulation).
    """
    check_writable(run.root)
    path = run.root / RunFolder.CONFIG
    if fresh:
        for d in (run.source, run.cells, run.checkpoints, run.plots, run.root / integrity.QUARANTINE):
            if d.exists():
                shutil.rmtree(d)
        for f in ("summary.csv", "report.md", RunFolder.EXTERNAL, RunFolder.CONFIG, integrity.SUMS):
            (run.root / f).unlink(missing_ok=True)
    write = config_must_be_written(run, cfg)
    _, problem = recorded_config(run)
    if problem is not None:
        dest = integrity.quarantine(path, run.root)
        say(f"{RunFolder.CONFIG} {problem}; moved to {dest.relative_to(run.root)} and replaced by this "
            "run's config (the results beside it are verified one by one)")
    run.create()
    if write:
        integrity.write_text(path, yaml.safe_dump(cfg.to_dict(), sort_keys=False))


# --------------------------------------------------------------------------- evaluation

def simulation_of(ev) -> dict:
    """What a cell records of its physics: backend, MJX implementation and solver."""
    return {"backend": str(ev.backend), "solver": ":".join(str(v) for v in getattr(ev, "solver", ())),
            "impl": str(getattr(ev, "impl", "jax")), "robot": ev.robot.name}


def recorded_simulations(run: RunFolder) -> dict[tuple, str]:
    """(backend, impl, solver) of the verified results and checkpoints in a run folder, each with
    one file that has it. Cells and checkpoints from before these were recorded say nothing; files
    that fail verification are left out (the sweep quarantines them). Read only."""
    seen: dict[tuple, str] = {}
    for folder in (run.source, run.cells):
        for path in sorted(folder.glob("*.json")):
            if integrity.verify(path, record=False) is not None:
                continue
            info = json.loads(path.read_text())
            if isinstance(info, dict) and "backend" in info and "solver" in info:
                seen.setdefault((info["backend"], info.get("impl", "jax"), info["solver"]), path.name)
    for path in sorted(run.checkpoints.glob("*.npz")):
        if integrity.verify(path, record=False) is not None:
            continue
        try:
            with np.load(path) as z:
                segments = json.loads(str(z["meta"])).get("segments") or []
        except (ValueError, KeyError, AttributeError):
            continue
        for seg in segments:
            if "backend" in seg:
                seen.setdefault((seg["backend"], seg["impl"], seg["solver"]), path.name)
    return seen


def check_same_simulation(run: RunFolder, sim: dict) -> None:
    """Refuse to resume a run folder with other physics than its results were computed with:
    their objectives differ (a study does not mix MJX-JAX and Warp, or two solvers)."""
    now = (sim["backend"], sim["impl"], sim["solver"])
    other = {k: f for k, f in recorded_simulations(run).items() if k != now}
    if other:
        (b, i, s), name = next(iter(sorted(other.items())))
        raise ConfigError(
            f"run folder {str(run.root)!r} holds results simulated with backend {b}, impl {i}, solver {s} "
            f"({name}); this run would simulate with backend {now[0]}, impl {now[1]}, solver {now[2]}. "
            "Resume it where the same physics applies (--backend, simulation.impl and the solver in the "
            "config; impl 'auto' picks warp only on an NVIDIA GPU with warp-lang installed), or pass "
            "--fresh or another --out")


class CountingEvaluator:
    """Wraps an evaluator so that every simulated row passed through it is counted."""

    def __init__(self, ev):
        self.ev = ev
        self.count = 0

    def __call__(self, X):
        X = np.asarray(X)
        self.count += int(X.shape[0])
        return self.ev(X)

    @property
    def fn(self):
        """The pure JAX evaluation as docs/ARCHITECTURE.md states it: X -> (F, metrics)."""
        fn = getattr(self.ev, "fn", None)
        return None if fn is None else (lambda X: split_output(fn(X)))

    def __getattr__(self, name):  # terrain, penalty, backend, jittable, ...
        return getattr(self.ev, name)


def split_output(out) -> tuple[Any, dict]:
    """(F (..., 2), metrics dict) from an evaluator's pure function output: either that pair
    or an objectives.Metrics record with f1, f2 fields."""
    if hasattr(out, "_asdict"):
        d = out._asdict()
        return jnp.stack([d.pop("f1"), d.pop("f2")], axis=-1), d
    F, m = out
    return F, dict(m)


def _metrics_np(metrics: dict, n: int) -> dict[str, np.ndarray]:
    out = {}
    for k in METRIC_KEYS:
        v = np.asarray(metrics[k]).reshape(n) if k in metrics else np.full(n, np.nan)
        out[k] = v.astype(bool) if k in BOOL_METRICS else v.astype(np.float64)
    return out


def lookup_rows(pop_X: np.ndarray, pool_X: np.ndarray, pool_m: dict) -> dict:
    """Metrics of population rows, found by exact row equality in the pool they were chosen
    from (the previous population and the offspring): selection copies rows bit for bit."""
    index = {row.tobytes(): i for i, row in enumerate(pool_X)}
    idx = np.array([index.get(row.tobytes(), -1) for row in pop_X], dtype=np.int64)
    out = {}
    for k, v in pool_m.items():
        picked = v[np.maximum(idx, 0)].copy()
        if (idx < 0).any():
            picked[idx < 0] = False if picked.dtype == bool else np.nan
        out[k] = picked
    return out


def population_view(alg):
    """state -> (X, F, valid): the population the framework reads, with a validity mask.

    MOPSO's population is its repository, whose unused slots repeat the valid members (slot i
    holds valid member i mod n_valid, so the first n_valid rows are the members); statistics
    are taken over valid rows only. Other algorithms: every row is valid.
    """

    def view(state):
        X, F = alg.population(state)
        if hasattr(alg, "archive"):
            n_valid = jnp.maximum(jnp.sum(alg.archive(state)[2]), 1)
            return X, F, jnp.arange(X.shape[0]) < n_valid
        return X, F, jnp.ones(X.shape[0], bool)

    return view


# --------------------------------------------------------------------------- the engine

@dataclass
class UnitState:
    """Host-side progress of a unit, checkpointed next to the algorithm pytree."""

    gen: int
    hist: list[dict]            # per seed: HISTORY_KEYS -> list over generations
    pop_metrics: list[dict]     # per seed: METRIC_KEYS -> (N,) aligned with population rows
    init_evals: list[int]
    init_wall_s: list[float]
    # provenance: which code on which machine computed generations (from, to]; the initial
    # population is generation 0, so the first segment starts at -1. A checkpoint written before
    # segments were recorded resumes with one segment whose code and machine are None
    segments: list[dict] = field(default_factory=list)


def _nonempty(segments: list[dict]) -> list[dict]:
    """The segments that computed something (a resume that stops at once computes nothing)."""
    return [s for s in segments if s["to"] > s["from"]]


class Engine:
    """Evaluators, compiled generation steps and the generation loop of one process."""

    def __init__(self, cfg: SweepConfig, run: RunFolder, backend: str, progress=None, sink=None):
        self.cfg = cfg
        self.run = run
        self.backend = backend
        self.progress = progress
        self.sink = sink
        self._evaluators: dict[str, Any] = {}
        self._compiled: dict[tuple, Any] = {}
        self._lock = threading.Lock()
        self.pool = None  # an EvaluationPool when units run concurrently (mjx)
        self.code_version = code_version()
        self.machine = machine_name()

    # ---- pieces
    def evaluator(self, terrain: str):
        """The terrain's evaluator; while a pool runs, the pooled one."""
        return self.pool.evaluator(terrain) if self.pool is not None else self._own_evaluator(terrain)

    def _own_evaluator(self, terrain: str):
        from trgo_jax import sim

        if terrain not in self._evaluators:
            self._evaluators[terrain] = sim.make_evaluator(terrain, backend=self.backend, robot=self.cfg.robot,
                                                           **self.cfg.simulation)
        return self._evaluators[terrain]

    def start_pool(self, terrains, max_batch: int | None) -> None:
        """Run units concurrently: their simulations are batched across units and terrains."""
        from trgo_jax.sim.pool import EvaluationPool

        evs = {t: self._own_evaluator(t) for t in terrains}
        self.pool = EvaluationPool(evs, max_batch=max_batch)

    def _excess(self) -> float:
        """Seconds this thread waited on pooled simulations beyond its share (see sim.pool)."""
        return 0.0 if self.pool is None else self.pool.excess_s()

    def algorithm(self, name: str, generations: int):
        """The configured algorithm; one whose config has a `generations` schedule (MOPSO's
        mutation) gets the run's length unless the config sets it."""
        from trgo_jax import moea

        params = dict(self.cfg.algorithm_params.get(name, {}))
        alg = getattr(moea, name)(**params)
        fields = {f.name for f in dataclasses.fields(alg.config)} if dataclasses.is_dataclass(
            getattr(alg, "config", None)) else set()
        if "generations" in fields and "generations" not in params:
            alg = getattr(moea, name)(**params, generations=generations)
        return alg

    def jittable(self) -> bool:
        """Batch the seeds of a cell and compile whole generations (the evaluator is pure JAX)."""
        return bool(getattr(self._own_evaluator(self.cfg.source.terrain), "jittable", False))

    def sample(self, key, n: int) -> np.ndarray:
        return robots.get_robot(self.cfg.robot).sample(key, n, mode=self.cfg.sampling)

    # ---- initial populations
    def initial(self, unit: Unit, seed: int, key) -> tuple[np.ndarray, np.ndarray, dict, int, float]:
        """(X, F, metrics, evals, wall_s) of one seed's initial population, every simulation counted."""
        ev = CountingEvaluator(self.evaluator(unit.terrain))  # built before the clock starts
        t0, e0 = time.perf_counter(), self._excess()
        if unit.phase == "source":
            X = self.sample(key, self.cfg.source.pop_size)
            F, m = ev(X)
            n_evals = ev.count
        else:
            from trgo_jax import transfer

            Xs = Fs = None
            if needs_source(unit):
                src_cell = cell_id("source", self.cfg.source.terrain, self.cfg.source_algorithm(unit.algorithm),
                                   "random", seed)
                with np.load(self.run.result_path("source", src_cell)) as z:
                    Xs, Fs = z["pop_s_X"], z["pop_s_F"]
            ip = transfer.initial_population(
                unit.strategy, key, ev, self.cfg.pop_size, X_source=Xs, F_source=Fs,
                n_source=self.cfg.source.pop_s, sample_fn=self.sample, **self.cfg.transfer)
            X, F, m = ip.X, ip.F, ip.metrics
            # the wrapper sees host calls; simulations inside compiled code are reported by the strategy
            n_evals = max(ev.count, int(ip.n_evals))
        wall = time.perf_counter() - t0 - (self._excess() - e0)
        X = np.asarray(X)
        return X, np.asarray(F), _metrics_np(m, X.shape[0]), int(n_evals), wall

    # ---- compiled generation step
    def step_fns(self, unit: Unit, alg, states, keys):
        """Ahead-of-time compiled (step, population); compile time is never charged.

        jittable: step(keys, states) -> (states, X, F, metrics), the whole generation.
        host: step = (ask, tell) around a host evaluation.
        """
        jit_eval = self.jittable() and self.pool is None
        sig = (alg, unit.terrain if jit_eval else "", len(unit.seeds),  # alg: frozen config, hashable
               tuple((tuple(l.shape), str(l.dtype)) for l in jax.tree_util.tree_leaves(states)))
        with self._lock:  # units of a pool share compiled steps
            if sig not in self._compiled:
                self._compiled[sig] = self._compile_step(unit, alg, states, keys, jit_eval)
            return self._compiled[sig]

    def _compile_step(self, unit: Unit, alg, states, keys, jit_eval: bool):
        ask, tell = jax.vmap(alg.ask), jax.vmap(alg.tell)
        pop = jax.jit(jax.vmap(population_view(alg))).lower(states).compile()
        if jit_eval:
            fn = self.evaluator(unit.terrain).fn

            def generation(keys, states):
                X, states = ask(keys, states)
                F, m = split_output(fn(X.reshape((-1, X.shape[-1]))))
                F = F.reshape(X.shape[:2] + (F.shape[-1],)).astype(X.dtype)
                states = tell(states, X, F)
                return states, X, F, {k: v.reshape(X.shape[:2]) for k, v in m.items()}

            fns = ("jit", jax.jit(generation).lower(keys, states).compile(), pop)
        else:
            Xs, st = jax.eval_shape(ask, keys, states)
            Fs = jax.ShapeDtypeStruct(Xs.shape[:2] + (2,), Xs.dtype)
            fns = ("host", (jax.jit(ask).lower(keys, states).compile(),
                            jax.jit(tell).lower(st, Xs, Fs).compile()), pop)
        return fns

    # ---- one unit
    def run_unit(self, unit: Unit) -> None:
        run, cfg = self.run, self.cfg
        if run.done(unit):
            return
        G = cfg.source.generations if unit.phase == "source" else cfg.generations
        alg = self.algorithm(unit.algorithm, G)
        N = cfg.source.pop_size if unit.phase == "source" else cfg.pop_size
        S = len(unit.seeds)
        ref = cfg.hv_reference(terrain_name(unit.terrain))
        keys = jnp.stack([cell_key(s, unit.phase, unit.terrain, unit.algorithm, unit.strategy)
                          for s in unit.seeds])

        ck = run.checkpoint_path(unit)
        t_unit = time.perf_counter()
        restored = self._load_checkpoint(ck, unit, alg, N) if ck.exists() else None
        if restored is None:
            init_keys = [jax.random.fold_in(k, stable_hash("init")) for k in keys]
            if self.pool is not None:  # the seeds' initial populations are batched together too
                inits = self.pool.map(lambda i: self.initial(unit, unit.seeds[i], init_keys[i]), range(S),
                                      [f"{unit.uid}/{s}" for s in unit.seeds])
            else:
                inits = [self.initial(unit, s, init_keys[i]) for i, s in enumerate(unit.seeds)]
            Xi = jnp.asarray(np.stack([x[0] for x in inits]), jnp.float32)
            Fi = jnp.asarray(np.stack([x[1] for x in inits]), jnp.float32)
            states = jax.jit(jax.vmap(alg.init))(keys, Xi, Fi)
            us = UnitState(0, [{k: [] for k in HISTORY_KEYS} for _ in unit.seeds], [],
                           [x[3] for x in inits], [x[4] for x in inits], [self._segment(-1, 0)])
            popX, popF, valid = (np.asarray(a) for a in jax.vmap(population_view(alg))(states))
            for i in range(S):
                us.pop_metrics.append(lookup_rows(popX[i], np.asarray(Xi[i]), inits[i][2]))
                self._record(us.hist[i], 0, us.init_evals[i], us.init_wall_s[i], popF[i], valid[i],
                             us.pop_metrics[i], inits[i][2]["success"], ref)
            self._save_checkpoint(ck, unit, states, us)
            if max(us.init_evals) > N:  # a transfer strategy's: worth a line in long logs
                say(f"{unit.uid}: initial population ready, {sum(us.init_evals):,} simulations "
                    f"({time.perf_counter() - t_unit:.0f} s)")
            if stop.requested():  # the initial population (Tr-GIGP's inner solver, say) is kept
                raise Stopped(unit.uid)
        else:
            states, us = restored
            us.segments.append(self._segment(us.gen, us.gen))
            say(f"resumed {unit.uid} at generation {us.gen}")
        if self.sink is not None:
            self._stream(self._log_sink, unit, states, alg, us, True)

        kind, step, pop = self.step_fns(unit, alg, states, keys)
        if self.progress is not None:
            self.progress.set_postfix_str(unit.uid, refresh=False)
            self.progress.update(us.gen)
        ev = self.evaluator(unit.terrain)
        for g in range(us.gen + 1, G + 1):
            gkeys = jax.vmap(lambda k: jax.random.fold_in(k, g))(keys)
            prevX = np.asarray(pop(states)[0])
            t0, e0 = time.perf_counter(), self._excess()
            if kind == "jit":
                states, Xn, Fn, mn = step(gkeys, states)
                jax.block_until_ready(states)
            else:
                ask, tell = step
                Xn, asked = ask(gkeys, states)
                Xflat = np.asarray(Xn).reshape(-1, Xn.shape[-1])
                Fflat, mn = ev(np.clip(Xflat, 0.0, 1.0))
                Fn = jnp.asarray(np.asarray(Fflat).reshape(Xn.shape[:2] + (-1,)), Xn.dtype)
                states = tell(asked, Xn, Fn)
                jax.block_until_ready(states)
            # seeds batched together share the time; pooled units pay their share of a batch
            wall = (time.perf_counter() - t0 - (self._excess() - e0)) / S
            Xn = np.asarray(Xn)
            n_new = Xn.shape[1]
            popX, popF, valid = (np.asarray(a) for a in pop(states))
            for i in range(S):
                m_new = _metrics_np({k: np.asarray(v).reshape(S, n_new)[i] for k, v in mn.items()}, n_new)
                pool_m = {k: np.concatenate([us.pop_metrics[i][k], m_new[k]]) for k in METRIC_KEYS}
                us.pop_metrics[i] = lookup_rows(popX[i], np.concatenate([prevX[i], Xn[i]]), pool_m)
                h = us.hist[i]
                self._record(h, g, h["evals"][-1] + n_new, h["wall_s"][-1] + wall, popF[i], valid[i],
                             us.pop_metrics[i], m_new["success"], ref)
            us.gen = g
            us.segments[-1]["to"] = g
            if self.sink is not None:
                self._stream(self._log_sink, unit, states, alg, us)
            if self.progress is not None:
                self.progress.update(1)
            halt = g < G and stop.requested()  # read once: a signal between two reads would skip the save
            if halt or (g < G and g % cfg.checkpoint_every == 0):
                self._save_checkpoint(ck, unit, states, us)
            if halt:
                raise Stopped(unit.uid)
        self._write_results(unit, states, pop, us)
        ck.unlink(missing_ok=True)
        if self.sink is not None:
            self._stream(self._log_best_gaits, unit)

    def _stream(self, log, *args) -> None:
        """Call a sink logger; a sink that fails is named once and dropped: the results never
        depend on the viewer."""
        try:
            log(*args)
        except Exception as err:  # noqa: BLE001 - whatever the viewer does, the sweep goes on
            sink, self.sink = self.sink, None
            if sink is not None:
                say(f"--rerun: logging failed ({type(err).__name__}: {err}); the sweep goes on without it")
                sink.close()

    @staticmethod
    def _record(h: dict, gen: int, evals: int, wall: float, F_all: np.ndarray, valid: np.ndarray,
                pm: dict, offspring_success: np.ndarray, ref) -> None:
        """Append generation `gen`'s statistics, over the valid population rows."""
        from trgo_jax import moea

        F_all = np.asarray(F_all, np.float64)
        F = F_all[valid]
        pm = {k: v[valid] for k, v in pm.items()}
        h["gen"].append(gen)
        h["evals"].append(int(evals))
        h["wall_s"].append(float(wall))
        h["f1_mean"].append(float(F[:, 0].mean()))
        h["f2_mean"].append(float(F[:, 1].mean()))
        h["f1_min"].append(float(F[:, 0].min()))
        h["f2_min"].append(float(F[:, 1].min()))
        h["hv"].append(float(moea.hypervolume(F, np.asarray(ref))))
        h["success_rate"].append(float(np.mean(pm["success"])))
        h["offspring_success_rate"].append(float(np.mean(offspring_success)))
        h["front_size"].append(int(np.sum(np.asarray(moea.non_dominated_rank(F)) == 0)))
        # float32: the objectives come from float32 populations, so nothing is lost
        h["F"].append(np.where(valid[:, None], F_all, np.nan).astype(np.float32))

    def _segment(self, start: int, end: int) -> dict:
        return {"from": start, "to": end, "code": self.code_version, "machine": self.machine,
                **self.simulation()}

    def simulation(self) -> dict:
        """The physics this process simulates with (the source terrain's evaluator; every
        evaluator is built from the same options): backend, MJX implementation, solver."""
        return simulation_of(self._own_evaluator(self.cfg.source.terrain))

    # ---- checkpoints
    def _save_checkpoint(self, path: Path, unit: Unit, states, us: UnitState) -> None:
        leaves = jax.tree_util.tree_leaves(states)
        arrays = {f"leaf_{i}": np.asarray(l) for i, l in enumerate(leaves)}
        for k in HISTORY_KEYS:
            arrays[f"hist_{k}"] = np.array([h[k] for h in us.hist])
        for k in METRIC_KEYS:
            arrays[f"pop_{k}"] = np.stack([pm[k] for pm in us.pop_metrics])
        arrays["init_evals"] = np.array(us.init_evals)
        arrays["init_wall_s"] = np.array(us.init_wall_s)
        arrays["meta"] = np.array(json.dumps({"version": CKPT_VERSION, "uid": unit.uid, "gen": us.gen,
                                              "n_leaves": len(leaves), "segments": _nonempty(us.segments)}))
        integrity.savez(path, arrays)

    def _load_checkpoint(self, path: Path, unit: Unit, alg, N: int):
        """(states, UnitState) from a checkpoint, or None if it belongs to something else (then
        it is quarantined, named, and the unit starts over)."""
        S = len(unit.seeds)
        with np.load(path) as z:
            meta = json.loads(str(z["meta"]))
            # the pytree structure comes from tracing init on shapes only (no compute)
            template = jax.eval_shape(jax.vmap(alg.init), jax.ShapeDtypeStruct((S, 2), jnp.uint32),
                                      jax.ShapeDtypeStruct((S, N, robots.get_robot(self.cfg.robot).n_params), jnp.float32),
                                      jax.ShapeDtypeStruct((S, N, 2), jnp.float32))
            tleaves, treedef = jax.tree_util.tree_flatten(template)
            if (meta.get("version") != CKPT_VERSION or meta.get("uid") != unit.uid
                    or meta.get("n_leaves") != len(tleaves)):
                z.close()
                dest = integrity.quarantine(path, self.run.root)
                say(f"{path.relative_to(self.run.root)} is a checkpoint of another unit, version or algorithm "
                    f"state; moved to {dest.relative_to(self.run.root)}, and {unit.uid} starts over")
                return None
            leaves = [jnp.asarray(z[f"leaf_{i}"], dtype=t.dtype) for i, t in enumerate(tleaves)]
            us = UnitState(
                gen=int(meta["gen"]),
                hist=[{k: list(z[f"hist_{k}"][i]) if k == "F" else z[f"hist_{k}"][i].tolist() for k in HISTORY_KEYS}
                      for i in range(S)],
                pop_metrics=[{k: z[f"pop_{k}"][i] for k in METRIC_KEYS} for i in range(S)],
                init_evals=z["init_evals"].tolist(), init_wall_s=z["init_wall_s"].tolist(),
                segments=meta.get("segments") or [{"from": -1, "to": int(meta["gen"]), "code": None, "machine": None}])
        return jax.tree_util.tree_unflatten(treedef, leaves), us

    # ---- results
    def _write_results(self, unit: Unit, states, pop, us: UnitState) -> None:
        from experiments import report as report_mod
        from trgo_jax.moea.operators import survival_rank_crowding

        popX, popF, valid = (np.asarray(a) for a in pop(states))
        ev = self.evaluator(unit.terrain)
        for i, seed in enumerate(unit.seeds):
            cid = cell_id(unit.phase, unit.terrain, unit.algorithm, unit.strategy, seed)
            v = valid[i]
            arrays = {"X": popX[i][v], "F": popF[i][v]}
            arrays.update({f"hist_{k}": np.asarray(us.hist[i][k]) for k in HISTORY_KEYS})
            arrays.update({f"pop_{k}": us.pop_metrics[i][k][v] for k in METRIC_KEYS})
            info = {"cell": cid, "phase": unit.phase, "terrain": terrain_name(unit.terrain),
                    "algorithm": unit.algorithm, "strategy": unit.strategy, "seed": seed,
                    "init_evals": int(us.init_evals[i]), "init_wall_s": float(us.init_wall_s[i]),
                    **simulation_of(ev),
                    "penalty": float(getattr(ev, "penalty", 100.0)), "code": self.code_version,
                    "machine": self.machine, "segments": _nonempty(us.segments),
                    "hv_ref": list(self.cfg.hv_reference(terrain_name(unit.terrain)))}
            if unit.phase == "source":
                k = min(self.cfg.source.pop_s, int(v.sum()))
                idx = np.asarray(survival_rank_crowding(arrays["F"], k)[0])
                arrays["pop_s_X"], arrays["pop_s_F"] = arrays["X"][idx], arrays["F"][idx]
            arrays["info"] = np.array(json.dumps(info))
            path = self.run.result_path(unit.phase, cid)
            # the JSON alone can rebuild the report (report.load_cells): histories and the final
            # population's objectives and metrics (a committed results folder keeps no .npz)
            final = report_mod.final_to_json(arrays["F"], {k: arrays[f"pop_{k}"] for k in report_mod.FINAL_METRICS})
            summary = dict(info, history={k: us.hist[i][k] for k in HISTORY_KEYS if k != "F"}, final=final)
            integrity.write_text(path.with_suffix(".json"), json.dumps(summary, indent=1))
            integrity.savez(path, arrays)  # last: with the JSON, it marks the cell finished

    def _log_best_gaits(self, unit: Unit) -> None:
        """Stream each finished cell's best gait (torso line strip and pose over simulated time),
        re-simulated once in C MuJoCo from the written result file (off the generation loop)."""
        from experiments import replay
        from trgo_jax import terrains

        ter = terrains.load(unit.terrain)
        for seed in unit.seeds:
            cid = cell_id(unit.phase, unit.terrain, unit.algorithm, unit.strategy, seed)
            cell = replay.read_cell(self.run.result_path(unit.phase, cid))
            best = replay.best_index(cell)
            if best is not None:
                pos, quat, dt = replay.gait_trajectory(ter, cell.arrays["X"][best], robot=self.cfg.robot,
                                                       **self.cfg.simulation)
                self.sink.log_trajectory(cell.path, pos, quat, dt)

    def _log_sink(self, unit: Unit, states, alg, us: UnitState, terrain: bool = False) -> None:
        """Stream the generation just finished to Rerun (host data only, outside the timing)."""

        from trgo_jax import moea, terrains
        from trgo_jax.viz.rerun_sink import cell_path

        _, popF, valid = (np.asarray(a) for a in jax.vmap(population_view(alg))(states))
        name = terrain_name(unit.terrain)
        ref = self.cfg.hv_reference(name)
        for i, seed in enumerate(unit.seeds):
            path = cell_path(name, unit.algorithm, "source" if unit.phase == "source" else unit.strategy, seed)
            if terrain:
                self.sink.log_terrain(path, terrains.load(unit.terrain))
            F = popF[i][valid[i]]
            rank0 = np.asarray(moea.non_dominated_rank(F)) == 0
            self.sink.log_generation(path, us.gen, F, rank0,
                                     {k: v[-1] for k, v in us.hist[i].items() if k not in ("gen", "F")}, ref=ref)


# --------------------------------------------------------------------------- CLI

def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m experiments.sweep", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", default=None,
                   help="YAML config, or the name of one in experiments/configs/ (default: demo)")
    p.add_argument("--out", default=None, help="run folder (default: runs/<config name>)")
    p.add_argument("--shard", default="0/1", help="K/N: run the K-th of N deterministic blocks of cells (0-based)")
    p.add_argument("--seeds", default=None,
                   help="run only these of the config's seeds (comma-separated, e.g. 3,4); the run folder keeps "
                        "the whole config and its report every finished cell, so a study can grow by seeds "
                        "across calls (mjx batches a unit's seeds: the config's all would rerun the finished)")
    p.add_argument("--backend", default=None, choices=config_mod.BACKENDS, help="override the config's backend")
    p.add_argument("--rerun", default="off",
                   help="stream to Rerun: off | spawn | save:PATH | connect:URL (default off)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--resume", dest="fresh", action="store_false", default=False,
                   help="skip finished cells, resume unfinished ones from their checkpoint (default)")
    g.add_argument("--fresh", dest="fresh", action="store_true",
                   help="discard earlier results in the run folder and start over")
    p.add_argument("--report-only", action="store_true",
                   help="only rebuild summary, plots and report (of --out's own config unless --config is given)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--time-limit", type=float, default=None, metavar="SECONDS",
                   help="stop gracefully after this long (every running unit checkpoints; exit status 3); "
                        "the same command resumes")
    p.add_argument("--sequential", action="store_true",
                   help="mjx: run units one after another, each generation one compiled program "
                        "(default: units run concurrently and their simulations are batched)")
    p.add_argument("--max-batch", type=int, default=None,
                   help="mjx: most gaits simulated in one program (default 65536 on MJX-JAX, "
                        "24576 on MuJoCo Warp, whose buffers lie outside JAX's memory)")
    return p


def _check_rerun(mode: str) -> str:
    if mode == "off":
        return mode
    from trgo_jax.viz.rerun_sink import parse_mode

    try:
        parse_mode(mode)
    except ValueError as err:
        raise ConfigError(f"--rerun: {err}") from None
    return mode


def run_concurrently(units: list[Unit], fn, pool) -> None:
    """fn(unit) for every unit, each in a thread registered with the pool (all counted before
    the first batch runs); re-raises the first exception that fn let through (fn handles a
    unit's own failure)."""
    pool.map(fn, units, [u.uid for u in units])


STOPPED = "<stopped>"  # the key in run_sweep's result when a stop was requested


def check_evaluators(engine: Engine) -> None:
    """Build every terrain's evaluator (still before any episode): invalid simulation options
    raise ConfigError naming the field."""
    cfg = engine.cfg
    try:
        for name in (cfg.source.terrain,) + cfg.targets:
            engine.evaluator(name)
    except (TypeError, ValueError) as err:
        raise ConfigError(f"config field 'simulation': {err}") from None


def open_sink(mode: str):
    """The Rerun sink for --rerun MODE, or None (said in one line) where no viewer can open:
    the sweep's results and report never wait on the viewer."""
    from trgo_jax.viz.rerun_sink import RerunSink, ViewerUnavailable

    try:
        sink = RerunSink().open(mode)
    except ViewerUnavailable as err:
        say(f"--rerun {mode}: {err}; the sweep goes on without a viewer")
        return None
    sink.send_blueprint()
    return sink


def run_sweep(engine: Engine, k: int, n: int, rerun_mode: str = "off", progress: bool = True,
              concurrent: bool = True, max_batch: int | None = None) -> dict[str, str]:
    """Run shard k of n of the engine's config into its run folder (checked and prepared:
    see main). Returns {unit id: error} of failed units (empty: all done; the key STOPPED when a
    stop was requested, trgo_jax.study.stop).

    concurrent (jittable backends): run the units of a phase in threads whose simulations are
    batched together, at most `max_batch` gaits per program (None: sim.pool.default_max_batch of
    the physics); otherwise one unit after another."""
    cfg, run = engine.cfg, engine.run
    sources, targets = expand(cfg, engine.jittable())
    mine = shard(targets, k, n)
    needed = [s for s in sources
              if any(needs_source(t) and cfg.source_algorithm(t.algorithm) == s.algorithm and t.seeds == s.seeds
                     for t in mine)]
    todo = [u for u in needed + mine if not run.done(u)]
    total = sum(cfg.source.generations if u.phase == "source" else cfg.generations for u in todo)
    failed: dict[str, str] = {}
    stopped: list[str] = []
    if rerun_mode != "off" and todo and not stop.requested():
        engine.sink = open_sink(rerun_mode)
    from tqdm import tqdm

    def run_one(u: Unit) -> None:
        src = [s.uid for s in needed if s.algorithm == cfg.source_algorithm(u.algorithm) and s.seeds == u.seeds]
        if needs_source(u) and any(uid in failed for uid in src):
            failed[u.uid] = "its source run failed"
            return
        if stop.requested():
            return  # not started
        err_file = run.checkpoints / f"{u.uid}.error.txt"
        try:
            engine.run_unit(u)
            err_file.unlink(missing_ok=True)
        except Stopped:
            stopped.append(u.uid)
        except Exception as err:  # noqa: BLE001 - one broken cell must not stop a long sweep
            import traceback

            failed[u.uid] = f"{type(err).__name__}: {err}"
            integrity.write_text(err_file, traceback.format_exc(), record=False)
            say(f"unit {u.uid} failed: {failed[u.uid]} (traceback in {err_file}; a rerun retries it)")

    t_start = time.perf_counter()
    with tqdm(total=total, unit="gen", desc=f"{cfg.name} [{k}/{n}]", disable=not progress,
              dynamic_ncols=True, file=sys.stderr) as bar:
        engine.progress = bar
        if engine.jittable() and concurrent:
            # mjx: every unit of a phase runs in its own thread; their simulations are batched
            # into one program across units and terrains (trgo_jax.sim.pool). Phase 1: the
            # source runs and the target units that do not need them (Random); phase 2: the rest.
            for phase in ("source", "target"):
                units = [u for u in todo if needs_source(u) == (phase == "target")]
                if not units or stop.requested():
                    continue
                engine.start_pool(sorted({u.terrain for u in units}, key=str), max_batch)
                run_concurrently(units, run_one, engine.pool)
                p, engine.pool = engine.pool, None
                rate = p.steady_steps_per_s()
                steady = (f"steady {rate:,.0f} steps/s" if rate > 0 else
                          "no steady rate (every shape ran once)")
                say(f"{phase} pool: {p.batches} batches, {p.rows} gaits ({p.padded_rows - p.rows} padding), "
                    f"{p.sim_seconds:.1f} s simulating, {len(p.programs)} program shapes "
                    f"({', '.join(f'{t}x{r}' for t, r in sorted(p.programs))}: terrains x gaits each), compiled in "
                    f"{p.compile_seconds:.1f} s; {steady} (first runs of each shape, {p.first_run_seconds:.1f} s, "
                    f"left out)" + (f"; out of device memory {len(p.shrunk)} time(s): at most {p.max_batch} gaits "
                                    f"a program from then on (--max-batch)" if p.shrunk else ""))
        else:
            for u in todo:
                run_one(u)
    if engine.sink is not None:
        engine.sink.close()
    run.compact()
    finished = sum(run.done(u) for u in todo)
    say(f"{finished} of {len(todo)} unit(s) finished in {time.perf_counter() - t_start:.1f} s "
        f"({len(needed) + len(mine) - len(todo)} done before, {len(failed)} failed)")
    if stop.requested() and finished + len(failed) < len(todo):  # something is left to resume
        unstarted = len(todo) - finished - len(stopped) - len(failed)
        failed = {**failed, STOPPED: f"{len(stopped)} unit(s) checkpointed, {unstarted} not started"}
    return failed


def _stopped_before_work() -> int:
    print("stopped before any work; run the same command to start", file=sys.stderr)
    return stop.EXIT_STATUS


def main(argv: list[str] | None = None) -> int:
    """The command line. Everything is validated before the run folder is touched; then the
    folder is locked (trgo_jax.study.lock), verified (RunFolder.repair), computed into, reported."""
    with stop.handling(STOP_MESSAGE, say):
        return _main(argv)


def _main(argv: list[str] | None) -> int:
    from trgo_jax import parallel

    args = build_parser().parse_args(argv)
    # under a cluster launcher (srun, mpirun, JAX_COORDINATOR_ADDRESS): one JAX process per task,
    # each with its local GPUs; without --shard, task i of n runs shard i/n
    distributed = parallel.initialize_distributed()
    fresh = args.fresh and not args.report_only
    try:
        run = RunFolder(Path(args.out)) if args.out else None
        if args.report_only and args.config is None and run is not None and (run.root / RunFolder.CONFIG).exists():
            old, problem = recorded_config(run)  # report on the folder as it was run
            if problem is not None:
                raise ConfigError(f"{run.root / RunFolder.CONFIG} {problem}; pass --config to report with a "
                                  "config of your choice")
            cfg = config_mod.validate(old)
        else:
            cfg = config_mod.load(args.config)
        if args.backend is not None:
            cfg = dataclasses.replace(cfg, backend=args.backend)
        k, n = parse_shard(args.shard)
        if distributed and args.shard == "0/1":
            k, n = jax.process_index(), jax.process_count()
        if args.fresh and n > 1:
            raise ConfigError("--fresh with --shard K/N (N > 1) would delete the other shards' results; "
                              "start once with --fresh (or an empty --out), then run the shards")
        run_cfg = cfg
        if args.seeds is not None:
            if args.fresh or args.report_only:
                raise ConfigError("--seeds runs some of the config's seeds into a folder that keeps the others; "
                                  "it does not go with --fresh (which would delete them) or --report-only")
            run_cfg = dataclasses.replace(cfg, seeds=parse_seeds(args.seeds, cfg.seeds))
        rerun_mode = _check_rerun(args.rerun)
        if args.max_batch is not None and args.max_batch < 1:
            raise ConfigError(f"--max-batch: got {args.max_batch}; allowed: a positive number of gaits")
        if args.time_limit is not None and not (math.isfinite(args.time_limit) and args.time_limit > 0):
            raise ConfigError(f"--time-limit: got {args.time_limit}; allowed: a positive number of seconds")
        run = run or RunFolder(Path("runs") / cfg.name)
        lock = RunLock(run.root, (k, n), fresh=fresh)
        if not args.report_only:
            lock.check()  # read only, as every check here: nothing is written before all pass
        if not fresh:
            config_must_be_written(run, cfg)  # another config's folder is refused here
        engine = None
        if not args.report_only:
            engine = Engine(run_cfg, run, run_cfg.backend)
            check_evaluators(engine)
            if not fresh:
                check_same_simulation(run, engine.simulation())
        if stop.requested():
            return _stopped_before_work()
        check_writable(run.root)
    except (ConfigError, RunFolderLocked) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    if args.report_only:
        prepare_run_folder(run, cfg, fresh=False)
        return _report(run, cfg, failed={})
    try:
        lock.acquire(note=say)
    except RunFolderLocked as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    forget = stop.on_abort(lock.release)
    timer = _time_limit(args.time_limit)
    try:
        if len(holders(run.root)) == 1:  # no other sweep writes here: a dead one's temporaries can go
            integrity.remove_stale_temporaries([run.root, run.source, run.cells, run.checkpoints])
        prepare_run_folder(run, cfg, fresh=fresh)
        run.repair()
        if stop.requested():
            return _stopped_before_work()
        failed = run_sweep(engine, k, n, rerun_mode, progress=not args.no_progress,
                           concurrent=not args.sequential, max_batch=args.max_batch)
        if STOPPED in failed:
            print(f"stopped: {failed[STOPPED]}; run the same command to resume (no report written)",
                  file=sys.stderr)
            return TIME_LIMIT_STATUS if timer is not None and timer.fired else stop.EXIT_STATUS
        return _report(run, cfg, failed)
    finally:
        if timer is not None:
            timer.cancel()
        forget()
        lock.release()


TIME_LIMIT_STATUS = 3  # stopped at --time-limit: resumable, not an error


def _time_limit(seconds: float | None):
    """A timer that asks the sweep to stop gracefully after ``seconds`` (``--time-limit``), as
    Ctrl-C does; None without a limit. Its ``fired`` tells whether it went off."""
    if seconds is None:
        return None
    t0 = time.perf_counter()

    def fire():
        timer.fired = True
        say(f"time limit of {seconds:g} s reached after {time.perf_counter() - t0:.0f} s: {STOP_MESSAGE}")
        stop.request()

    timer = threading.Timer(seconds, fire)
    timer.daemon = True
    timer.fired = False
    timer.start()
    return timer


def _report(run: RunFolder, cfg: SweepConfig, failed: dict) -> int:
    from experiments import report

    try:
        path = report.write_all(run.root, cfg)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(f"report: {path}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
