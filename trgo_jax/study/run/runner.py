"""The engine of a study: evaluators, the initial population of each seed, compiled
generation steps and the generation loop of one unit, with checkpoints and result files.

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
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from trgo_jax import robots
from trgo_jax.pareto import first_front

from trgo_jax.study.run import checkpoint, records, stop
from trgo_jax.study.core import integrity
from trgo_jax.study.run.checkpoint import UnitState
from trgo_jax.study.core.console import say
from trgo_jax.study.core.cell import HISTORY_KEYS, METRIC_KEYS, Cell, read_cell, write_cell
from trgo_jax.study.core.grid import Unit, cell_key, needs_source, stable_hash
from trgo_jax.study.core.provenance import code_version, machine_name, simulation_of
from trgo_jax.study.core.runfolder import RunFolder, protocol
from trgo_jax.study.core.schema import SweepConfig, terrain_name


class Stopped(Exception):
    """Raised by a unit that checkpointed and returned early because a stop was requested."""


@jax.jit
def _generation_keys(keys: jax.Array, g) -> jax.Array:
    """(S,) seed keys -> generation g's keys, ``fold_in(key, g)`` each (g traced: one program)."""
    return jax.vmap(lambda k: jax.random.fold_in(k, g))(keys)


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

    def physics(self) -> tuple[str, int]:
        """(implementation, physics steps per episode) of the evaluators (all built alike)."""
        ev = self._own_evaluator(self.cfg.source.terrain)
        return (ev.impl if ev.backend == "mjx" else "-"), int(ev.steps_per_episode)

    def _excess(self) -> float:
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

    @property
    def penalty(self) -> float:
        """The objective value of a failed gait (every evaluator is built from the same options)."""
        return float(self._own_evaluator(self.cfg.source.terrain).penalty)

    def sample(self, key, n: int) -> np.ndarray:
        return self.robot.sample(key, n, mode=self.cfg.sampling)

    # ---- initial populations
    def initial(self, unit: Unit, seed: int, key) -> tuple[np.ndarray, np.ndarray, dict, int, float]:
        """(X, F, metrics, evals, wall_s) of one seed's initial population, every simulation counted."""
        ev = self.evaluator(unit.terrain)  # built before the clock starts
        t0, e0 = time.perf_counter(), self._excess()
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
        wall = time.perf_counter() - t0 - (self._excess() - e0)
        X = np.asarray(X)
        return X, np.asarray(F), records.metrics_np(m, X.shape[0]), n_evals, wall

    # ---- compiled generation step
    def step_fns(self, unit: Unit, alg, states, keys):
        """Ahead-of-time compiled (step, population); compile time is never charged.

        jittable: step(states, keys) -> (states, (stats, X, F, metrics)), the whole generation.
        host: step = (ask, tell) around a host evaluation.
        """
        jit_eval = self.jittable() and self.pool is None
        sig = (alg, unit.terrain if jit_eval else "", len(unit.seeds),  # alg: frozen config, hashable
               tuple((tuple(l.shape), str(l.dtype)) for l in jax.tree_util.tree_leaves(states)))
        with self._lock:  # units of a pool share compiled steps
            if sig not in self._compiled:
                self._compiled[sig] = self._compile_step(unit, alg, states, keys, jit_eval)
            return self._compiled[sig]

    def _init_fn(self, alg):
        """The jitted, seed-vmapped ``alg.init``, one per algorithm config (a fresh ``jax.jit``
        per unit would trace and compile it again for every unit)."""
        with self._lock:
            key = ("init", alg)
            if key not in self._compiled:
                self._compiled[key] = jax.jit(jax.vmap(alg.init))
            return self._compiled[key]

    def _compile_step(self, unit: Unit, alg, states, keys, jit_eval: bool):
        """trgo_jax.minimize's generation (moea.optimize.compile_generation), compiled ahead of time."""
        from trgo_jax.moea.optimize import compile_generation

        pop = jax.jit(jax.vmap(records.population_view(alg))).lower(states).compile()
        if jit_eval:
            return "jit", compile_generation(alg, states, keys, self.evaluator(unit.terrain).fn), pop
        return "host", compile_generation(alg, states, keys), pop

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
        keys = jnp.stack([cell_key(unit, s) for s in unit.seeds])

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
            self.count(sum(x[3] for x in inits))
            states = self._init_fn(alg)(keys, Xi, Fi)
            us = UnitState(0, [{k: [] for k in HISTORY_KEYS} for _ in unit.seeds], [],
                           [x[3] for x in inits], [x[4] for x in inits], [self._segment(-1, 0)])
            popX, popF, valid = (np.asarray(a) for a in jax.vmap(records.population_view(alg))(states))
            for i in range(S):
                us.pop_metrics.append(records.lookup_rows(popX[i], np.asarray(Xi[i]), inits[i][2]))
                records.record(us.hist[i], 0, us.init_evals[i], us.init_wall_s[i], popF[i], valid[i],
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
        kind, step, pop = self.step_fns(unit, alg, states, keys)
        popX, popF, valid = (np.asarray(a) for a in pop(states))
        if self.sink is not None:
            self._stream(self._log_sink, unit, popF, valid, us, True)
        if self.progress is not None:
            self.progress.set_postfix_str(unit.uid, refresh=False)
            self.progress.update(us.gen)
        ev = self.evaluator(unit.terrain)
        for g in range(us.gen + 1, G + 1):
            gkeys = _generation_keys(keys, g)
            prevX = popX  # the population the offspring join: the last generation's, read once
            t0, e0 = time.perf_counter(), self._excess()
            if kind == "jit":
                states, (_, Xn, Fn, mn) = step(states, gkeys)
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
            self.count(S * n_new)
            popX, popF, valid = (np.asarray(a) for a in pop(states))
            for i in range(S):
                m_new = records.metrics_np({k: np.asarray(v).reshape(S, n_new)[i] for k, v in mn.items()}, n_new)
                pool_m = {k: np.concatenate([us.pop_metrics[i][k], m_new[k]]) for k in METRIC_KEYS}
                us.pop_metrics[i] = records.lookup_rows(popX[i], np.concatenate([prevX[i], Xn[i]]), pool_m)
                h = us.hist[i]
                records.record(h, g, h["evals"][-1] + n_new, h["wall_s"][-1] + wall, popF[i], valid[i],
                             us.pop_metrics[i], m_new["success"], ref)
            us.gen = g
            us.segments[-1]["to"] = g
            if self.sink is not None:
                self._stream(self._log_sink, unit, popF, valid, us)
            if self.progress is not None:
                self.progress.update(1)
            halt = g < G and stop.requested()  # read once: a signal between two reads would skip the save
            if halt or (g < G and g % cfg.checkpoint_every == 0):
                self._save_checkpoint(ck, unit, states, us)
            if halt:
                raise Stopped(unit.uid)
        self._write_results(unit, alg, states, pop, us)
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

    def _segment(self, start: int, end: int) -> dict:
        return {"from": start, "to": end, "code": self.code_version, "machine": self.machine,
                **self.simulation()}

    def simulation(self) -> dict:
        """The physics this process simulates with (the source terrain's evaluator; every
        evaluator is built from the same options): backend, MJX implementation, solver."""
        return simulation_of(self._own_evaluator(self.cfg.source.terrain))

    # ---- checkpoints
    def _save_checkpoint(self, path: Path, unit: Unit, states, us: UnitState) -> None:
        checkpoint.save(path, unit.uid, states, us, protocol(self.cfg))

    def _load_checkpoint(self, path: Path, unit: Unit, alg, N: int):
        """(states, UnitState) from a checkpoint, or None if it belongs to something else (then
        it is quarantined, named, and the unit starts over)."""
        S = len(unit.seeds)
        # the pytree structure comes from tracing init on shapes only (no compute)
        template = jax.eval_shape(jax.vmap(alg.init), jax.ShapeDtypeStruct((S, 2), jnp.uint32),
                                  jax.ShapeDtypeStruct((S, N, self.robot.n_params), jnp.float32),
                                  jax.ShapeDtypeStruct((S, N, 2), jnp.float32))
        restored = checkpoint.load(path, unit.uid, template, S)
        if restored is None:
            dest = integrity.quarantine(path, self.run.root)
            say(f"{path.relative_to(self.run.root)} is a checkpoint of another unit, version or algorithm "
                f"state; moved to {dest.relative_to(self.run.root)}, and {unit.uid} starts over")
        return restored

    # ---- results
    def _write_results(self, unit: Unit, alg, states, pop, us: UnitState) -> None:
        from trgo_jax.moea.base import pop_s_candidates
        from trgo_jax.transfer import best_by_nds

        popX, popF, valid = (np.asarray(a) for a in pop(states))
        if unit.phase == "source":  # POP_S: the best of the algorithm's pool (MOPSO: repository and swarm)
            cX, cF, cv = (np.asarray(a) for a in jax.vmap(lambda s: pop_s_candidates(alg, s))(states))
        ev = self.evaluator(unit.terrain)
        name = terrain_name(unit.terrain)
        for i, seed in enumerate(unit.seeds):
            v = valid[i]
            pop_s = None
            if unit.phase == "source":
                X, F = cX[i][cv[i]], cF[i][cv[i]]
                best = best_by_nds(F, self.cfg.source.pop_s)
                pop_s = (X[best], F[best])
            cell = Cell(phase=unit.phase, terrain=name, algorithm=unit.algorithm, strategy=unit.strategy, seed=seed,
                        X=popX[i][v], F=popF[i][v], history={k: h for k, h in us.hist[i].items() if k != "F"},
                        hist_F=np.asarray(us.hist[i]["F"]),
                        pop={k: us.pop_metrics[i][k][v] for k in METRIC_KEYS}, pop_s=pop_s,
                        init_evals=int(us.init_evals[i]), init_wall_s=float(us.init_wall_s[i]), **simulation_of(ev),
                        penalty=float(ev.penalty), code=self.code_version, machine=self.machine,
                        segments=tuple(us.computed_segments()), hv_ref=tuple(self.cfg.hv_reference(name)),
                        protocol=protocol(self.cfg))
            write_cell(self.run.result_path(unit.phase, cell.id), cell)

    def _log_best_gaits(self, unit: Unit) -> None:
        """Stream each finished cell's best gait (torso line strip and pose over simulated time),
        re-simulated once in C MuJoCo from the written result file (off the generation loop)."""
        from trgo_jax import terrains
        from trgo_jax.viz import replay

        ter = terrains.load(unit.terrain)
        for seed in unit.seeds:
            cell = read_cell(self.run.result_path(unit.phase, unit.cell_id(seed)))
            best = replay.best_index(cell)
            if best is not None:
                pos, quat, dt = replay.gait_trajectory(ter, cell.X[best], robot=self.cfg.robot, **self.cfg.simulation)
                self.sink.log_trajectory(replay.entity_path(cell), pos, quat, dt)

    def _log_sink(self, unit: Unit, popF: np.ndarray, valid: np.ndarray, us: UnitState,
                  terrain: bool = False) -> None:
        """Stream the generation just finished (its population's objectives and validity, as the
        history recorded them) to Rerun: host data only, outside the timing."""
        from trgo_jax import terrains
        from trgo_jax.viz.rerun_sink import cell_path

        name = terrain_name(unit.terrain)
        ref = self.cfg.hv_reference(name)
        for i, seed in enumerate(unit.seeds):
            path = cell_path(name, unit.algorithm, "source" if unit.phase == "source" else unit.strategy, seed)
            if terrain:
                self.sink.log_terrain(path, terrains.load(unit.terrain))
            F = popF[i][valid[i]]
            rank0 = first_front(F)
            self.sink.log_generation(path, us.gen, F, rank0,
                                     {k: v[-1] for k, v in us.hist[i].items() if k not in ("gen", "F")}, ref=ref)


# --------------------------------------------------------------------------- CLI
