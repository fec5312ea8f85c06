"""The engine of a study's process: evaluators (pooled across units on MJX), the algorithm of
each unit, the initial population of each seed and the compiled generation step. A unit's
generation loop, checkpoints and result files are trgo_jax.study.run.unit's.

With a jittable backend (mjx) a unit holds all seeds of a cell, batched with vmap, and one
generation (ask -> evaluate -> tell) is one compiled program; with the native backend the
evaluation is a host call between jitted ask and tell and a unit holds one seed, so that its wall
time is its own. Costs: ``evals`` counts every simulated episode (initial population included:
random samples, re-evaluating POP_S on the target, TCA target samples and the inner solver of
Tr-GIGP); ``wall_s`` the seconds spent in the strategy and in ask/evaluate/tell, excluding JIT
compilation of the generation step (compiled ahead of time), metric logging and checkpoint I/O.
On resume the wall time of the lost generations after the last checkpoint is not charged.
"""

from __future__ import annotations

import dataclasses
import threading
import time
from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import numpy as np

from trgo_jax import robots
from trgo_jax.study.core.cell import read_cell
from trgo_jax.study.core.grid import Unit, needs_source
from trgo_jax.study.core.provenance import code_version, machine_name, simulation_of
from trgo_jax.study.core.runfolder import RunFolder
from trgo_jax.study.core.schema import SweepConfig
from trgo_jax.study.run import records


class Initial(NamedTuple):
    """One seed's initial population, every simulation of it counted."""

    X: np.ndarray  # (N, D)
    F: np.ndarray  # (N, 2)
    metrics: dict  # METRIC_KEYS -> (N,)
    evals: int  # simulations it took (a transfer strategy's inner solver included)
    wall_s: float


class Step(NamedTuple):
    """A unit's generation, compiled ahead of time (compile time is never charged)."""

    kind: str  # "jit": fn(states, keys) -> (states, (stats, X, F, metrics)), the whole generation;
    fn: Any  # "host": fn = (ask, tell) around a host evaluation
    population: Callable  # states -> (X (S, N, D), F (S, N, 2), valid (S, N))


class Physics(NamedTuple):
    """What the evaluators simulate (all are built alike)."""

    impl: str  # the MJX implementation, "-" off MJX
    steps_per_episode: int


class Engine:
    """Evaluators, algorithms, initial populations and compiled generation steps of one process."""

    def __init__(self, cfg: SweepConfig, run: RunFolder, backend: str, *, progress=None, sink=None):
        self.cfg = cfg
        self.run = run
        self.backend = backend
        self.progress = progress
        self.sink = sink
        self._evaluators: dict[str, Any] = {}
        self._compiled: dict[tuple, Any] = {}
        self._lock = threading.Lock()
        self.pool = None  # an EvaluationPool when units run concurrently (mjx)
        self.simulated = 0  # gaits simulated by this process's units (study.throughput)
        self.code_version = code_version()
        self.machine = machine_name()
        self.robot = robots.get_robot(cfg.robot)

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

    def count(self, gaits: int) -> None:
        with self._lock:
            self.simulated += int(gaits)

    def physics(self) -> Physics:
        ev = self._own_evaluator(self.cfg.source.terrain)
        return Physics(ev.impl if ev.backend == "mjx" else "-", int(ev.steps_per_episode))

    def excess(self) -> float:
        """Seconds this thread waited on pooled simulations beyond its share (see sim.pool)."""
        return 0.0 if self.pool is None else self.pool.excess_s()

    def algorithm(self, name: str, generations: int):
        """The configured algorithm; one whose config has a `generations` schedule (MOPSO's
        mutation) gets the run's length unless the config sets it."""
        from trgo_jax import moea

        params = dict(self.cfg.algorithm_params.get(name, {}))
        alg = moea.get(name, **params)
        fields = {f.name for f in dataclasses.fields(alg.config)} if dataclasses.is_dataclass(
            getattr(alg, "config", None)) else set()
        if "generations" in fields and "generations" not in params:
            alg = moea.get(name, **params, generations=generations)
        return alg

    def jittable(self) -> bool:
        """Batch the seeds of a cell and compile whole generations (the evaluator is pure JAX)."""
        return bool(getattr(self._own_evaluator(self.cfg.source.terrain), "jittable", False))

    def poolable(self) -> bool:
        """Whether units can run concurrently with their simulations batched (trgo_jax.sim.pool):
        on mjx and on C MuJoCo."""
        return self.jittable() or getattr(self._own_evaluator(self.cfg.source.terrain), "backend", "") == "native"

    @property
    def penalty(self) -> float:
        """The objective value of a failed gait (every evaluator is built from the same options)."""
        return float(self._own_evaluator(self.cfg.source.terrain).penalty)

    def sample(self, key, n: int) -> np.ndarray:
        return self.robot.sample(key, n, mode=self.cfg.sampling)

    # ---- initial populations
    def initial(self, unit: Unit, seed: int, key) -> Initial:
        """One seed's initial population."""
        ev = self.evaluator(unit.terrain)  # built before the clock starts
        t0, e0 = time.perf_counter(), self.excess()
        if unit.phase == "source":
            X = self.sample(key, self.cfg.source.pop_size)
            F, m = ev(X)
            n_evals = len(X)
        else:
            from trgo_jax import transfer

            Xs = Fs = None
            if needs_source(unit):
                src = Unit("source", self.cfg.source.terrain, self.cfg.source_algorithm(unit.algorithm), "random",
                           (seed,))
                Xs, Fs = read_cell(self.run.result_path("source", src.cell_id(seed))).pop_s
            ip = transfer.initial_population(
                unit.strategy, key, ev, self.cfg.pop_size, X_source=Xs, F_source=Fs,
                n_source=self.cfg.source.pop_s, sample_fn=self.sample, **self.cfg.transfer)
            X, F, m = ip.X, ip.F, ip.metrics
            n_evals = int(ip.n_evals)  # every simulation the strategy spent, compiled ones included
        wall = time.perf_counter() - t0 - (self.excess() - e0)
        X = np.asarray(X)
        return Initial(X, np.asarray(F), records.metrics_np(m, X.shape[0]), n_evals, wall)

    # ---- compiled generation step
    def step(self, unit: Unit, alg, *, states, keys) -> Step:
        """The unit's compiled generation for these states and keys (S of each): the whole of it
        where the evaluator is pure JAX and no pool batches it, else ask and tell around it."""
        jit_eval = self.jittable() and self.pool is None
        sig = (alg, unit.terrain if jit_eval else "", len(unit.seeds),  # alg: frozen config, hashable
               tuple((tuple(l.shape), str(l.dtype)) for l in jax.tree_util.tree_leaves(states)))
        with self._lock:  # units of a pool share compiled steps
            if sig not in self._compiled:
                self._compiled[sig] = self._compile_step(unit, alg, states=states, keys=keys, jit_eval=jit_eval)
            return self._compiled[sig]

    def init_fn(self, alg):
        """The jitted, seed-vmapped ``alg.init``, one per algorithm config (a fresh ``jax.jit``
        per unit would trace and compile it again for every unit)."""
        with self._lock:
            key = ("init", alg)
            if key not in self._compiled:
                self._compiled[key] = jax.jit(jax.vmap(alg.init))
            return self._compiled[key]

    def _compile_step(self, unit: Unit, alg, *, states, keys, jit_eval: bool) -> Step:
        """trgo_jax.minimize's generation (moea.compiled.compile_generation), compiled ahead of time."""
        from trgo_jax.moea.compiled import compile_generation

        pop = jax.jit(jax.vmap(records.population_view(alg))).lower(states).compile()
        if jit_eval:
            return Step("jit", compile_generation(alg, states, keys, self.evaluator(unit.terrain).fn), pop)
        return Step("host", compile_generation(alg, states, keys), pop)

    def segment(self, start: int, end: int) -> dict:
        """Provenance of generations (start, end]: this process's code, machine and physics."""
        return {"from": start, "to": end, "code": self.code_version, "machine": self.machine,
                **self.simulation()}

    def simulation(self) -> dict:
        """The physics this process simulates with (the source terrain's evaluator; every
        evaluator is built from the same options): backend, MJX implementation, solver."""
        return simulation_of(self._own_evaluator(self.cfg.source.terrain))
