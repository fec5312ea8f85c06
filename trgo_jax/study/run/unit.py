"""One unit of a study, from its initial population to its cells' result files, in three steps:

- :func:`start`: every seed's initial population (or the unit's checkpoint), the algorithm's
  states and the compiled generation (trgo_jax.study.run.runner.Engine.step);
- :func:`generation`: one generation of every seed (ask -> evaluate -> tell), its statistics
  recorded (trgo_jax.study.run.records), a checkpoint every ``checkpoint_every`` generations and
  when a stop is requested (then :class:`Stopped`);
- :func:`finish`: the cells' result files (trgo_jax.study.core.cell), the checkpoint removed.

The seeds of a unit run together: their states, keys and populations carry a leading axis S.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from trgo_jax.study.core import integrity
from trgo_jax.study.core.cell import HISTORY_KEYS, METRIC_KEYS, Cell, write_cell
from trgo_jax.study.core.console import say
from trgo_jax.study.core.grid import Unit, cell_key, stable_hash
from trgo_jax.study.core.provenance import simulation_of
from trgo_jax.study.core.runfolder import protocol
from trgo_jax.study.core.schema import terrain_name
from trgo_jax.study.run import checkpoint, records, stop, stream
from trgo_jax.study.run.checkpoint import UnitState
from trgo_jax.study.run.runner import Engine, Step


class Stopped(Exception):
    """Raised by a unit that checkpointed and returned early because a stop was requested."""


class Population(NamedTuple):
    """The seeds' populations as the framework reads them (MOPSO's repository has unused slots)."""

    X: np.ndarray  # (S, N, D)
    F: np.ndarray  # (S, N, 2)
    valid: np.ndarray  # (S, N) bool


class UnitRun(NamedTuple):
    """A unit between two generations."""

    unit: Unit
    algorithm: Any  # the configured trgo_jax.moea algorithm
    generations: int  # the last generation, G
    keys: jax.Array  # (S, 2): each seed's key (trgo_jax.study.core.grid.cell_key)
    step: Step
    evaluate: Any  # the unit's evaluator (pooled while a pool runs)
    states: Any  # the seeds' algorithm states, a pytree with leading axis S
    population: Population  # of ``states``
    progress: UnitState  # host side: generation, histories, metrics, provenance (checkpointed)
    checkpoint: Path
    ref: tuple[float, float]  # the hypervolume reference point of the unit's terrain


@jax.jit
def _generation_keys(keys: jax.Array, g) -> jax.Array:
    """(S,) seed keys -> generation g's keys, ``fold_in(key, g)`` each (g traced: one program)."""
    return jax.vmap(lambda k: jax.random.fold_in(k, g))(keys)


def run_unit(engine: Engine, unit: Unit) -> None:
    """Run ``unit`` to its result files, from its checkpoint where it has one; nothing when it
    is done. Raises :class:`Stopped` once it has checkpointed on a stop request."""
    if engine.run.done(unit):
        return
    u = start(engine, unit)
    for g in range(u.progress.gen + 1, u.generations + 1):
        u = generation(engine, u, g)
    finish(engine, u)


def start(engine: Engine, unit: Unit) -> UnitRun:
    """The unit at its last checkpoint, or at generation 0 with its initial populations (then
    checkpointed at once: a transfer strategy's costly inner solver is never lost)."""
    cfg = engine.cfg
    G = cfg.source.generations if unit.phase == "source" else cfg.generations
    alg = engine.algorithm(unit.algorithm, G)
    keys = jnp.stack([cell_key(unit, s) for s in unit.seeds])
    ck = engine.run.checkpoint_path(unit)
    ref = cfg.hv_reference(terrain_name(unit.terrain))
    restored = _restore(engine, unit, alg) if ck.exists() else None
    if restored is None:
        states, progress = _initial(engine, unit, alg, keys=keys, ref=ref)
    else:
        states, progress = restored
        progress.segments.append(engine.segment(progress.gen, progress.gen))
        say(f"resumed {unit.uid} at generation {progress.gen}")
    step = engine.step(unit, alg, states=states, keys=keys)
    u = UnitRun(unit, alg, G, keys, step, engine.evaluator(unit.terrain), states, _population(step, states),
                progress, ck, ref)
    stream.log(engine, stream.log_generation, u.unit, population=u.population, progress=u.progress, terrain=True)
    if engine.progress is not None:
        engine.progress.set_postfix_str(unit.uid, refresh=False)
        engine.progress.update(progress.gen)
    return u


def _population(step: Step, states) -> Population:
    return Population(*(np.asarray(a) for a in step.population(states)))


def _initial(engine: Engine, unit: Unit, alg, *, keys, ref) -> tuple[Any, UnitState]:
    """(states, progress) at generation 0: every seed's initial population, evaluated, recorded
    and checkpointed."""
    t_unit = time.perf_counter()
    S = len(unit.seeds)
    init_keys = [jax.random.fold_in(k, stable_hash("init")) for k in keys]
    if engine.pool is not None:  # the seeds' initial populations are batched together too
        inits = engine.pool.map(lambda i: engine.initial(unit, unit.seeds[i], init_keys[i]), range(S),
                                [f"{unit.uid}/{s}" for s in unit.seeds])
    else:
        inits = [engine.initial(unit, s, init_keys[i]) for i, s in enumerate(unit.seeds)]
    Xi = jnp.asarray(np.stack([x.X for x in inits]), jnp.float32)
    Fi = jnp.asarray(np.stack([x.F for x in inits]), jnp.float32)
    engine.count(sum(x.evals for x in inits))
    states = engine.init_fn(alg)(keys, Xi, Fi)
    progress = UnitState(0, [{k: [] for k in HISTORY_KEYS} for _ in unit.seeds], [], [x.evals for x in inits],
                         [x.wall_s for x in inits], [engine.segment(-1, 0)])
    pop = Population(*(np.asarray(a) for a in jax.vmap(records.population_view(alg))(states)))
    for i, x in enumerate(inits):
        progress.pop_metrics.append(records.lookup_rows(pop.X[i], np.asarray(Xi[i]), x.metrics))
        records.record(progress.hist[i], 0, evals=x.evals, wall=x.wall_s, F=pop.F[i], valid=pop.valid[i],
                       metrics=progress.pop_metrics[i], offspring_success=x.metrics["success"], ref=ref)
    _save(engine, unit, states=states, progress=progress)
    N = engine.cfg.source.pop_size if unit.phase == "source" else engine.cfg.pop_size
    if max(progress.init_evals) > N:  # a transfer strategy's: worth a line in long logs
        say(f"{unit.uid}: initial population ready, {sum(progress.init_evals):,} simulations "
            f"({time.perf_counter() - t_unit:.0f} s)")
    if stop.requested():  # the initial population (Tr-GIGP's inner solver, say) is kept
        raise Stopped(unit.uid)
    return states, progress


def generation(engine: Engine, u: UnitRun, g: int) -> UnitRun:
    """The unit after generation ``g`` of every seed: its offspring evaluated and told, their
    metrics and the generation's statistics recorded, streamed, checkpointed when due."""
    S = len(u.unit.seeds)
    gkeys = _generation_keys(u.keys, g)
    t0, e0 = time.perf_counter(), engine.excess()
    if u.step.kind == "jit":
        states, (_, Xn, Fn, mn) = u.step.fn(u.states, gkeys)
        jax.block_until_ready(states)
    else:
        ask, tell = u.step.fn
        Xn, asked = ask(gkeys, u.states)
        Xflat = np.asarray(Xn).reshape(-1, Xn.shape[-1])
        Fflat, mn = u.evaluate(np.clip(Xflat, 0.0, 1.0))
        Fn = jnp.asarray(np.asarray(Fflat).reshape(Xn.shape[:2] + (-1,)), Xn.dtype)
        states = tell(asked, Xn, Fn)
        jax.block_until_ready(states)
    # seeds batched together share the time; pooled units pay their share of a batch
    wall = (time.perf_counter() - t0 - (engine.excess() - e0)) / S
    Xn = np.asarray(Xn)
    n_new = Xn.shape[1]
    engine.count(S * n_new)
    pop, progress = _population(u.step, states), u.progress
    for i in range(S):
        m_new = records.metrics_np({k: np.asarray(v).reshape(S, n_new)[i] for k, v in mn.items()}, n_new)
        pool_m = {k: np.concatenate([progress.pop_metrics[i][k], m_new[k]]) for k in METRIC_KEYS}
        # the offspring joined the last generation's population: its rows are found among both
        progress.pop_metrics[i] = records.lookup_rows(pop.X[i], np.concatenate([u.population.X[i], Xn[i]]), pool_m)
        h = progress.hist[i]
        records.record(h, g, evals=h["evals"][-1] + n_new, wall=h["wall_s"][-1] + wall, F=pop.F[i],
                       valid=pop.valid[i], metrics=progress.pop_metrics[i], offspring_success=m_new["success"],
                       ref=u.ref)
    progress.gen = g
    progress.segments[-1]["to"] = g
    u = u._replace(states=states, population=pop)
    stream.log(engine, stream.log_generation, u.unit, population=pop, progress=progress)
    if engine.progress is not None:
        engine.progress.update(1)
    halt = g < u.generations and stop.requested()  # read once: a signal between two reads would skip the save
    if halt or (g < u.generations and g % engine.cfg.checkpoint_every == 0):
        _save(engine, u.unit, states=states, progress=progress)
    if halt:
        raise Stopped(u.unit.uid)
    return u


def finish(engine: Engine, u: UnitRun) -> None:
    """Write the unit's cells (a source run's with its POP_S), remove its checkpoint and stream
    each cell's best gait."""
    from trgo_jax.moea.base import pop_s_candidates
    from trgo_jax.transfer import best_by_nds

    unit, pop, progress, cfg = u.unit, u.population, u.progress, engine.cfg
    if unit.phase == "source":  # POP_S: the best of the algorithm's pool (MOPSO: repository and swarm)
        cX, cF, cv = (np.asarray(a) for a in jax.vmap(lambda s: pop_s_candidates(u.algorithm, s))(u.states))
    ev = engine.evaluator(unit.terrain)
    name = terrain_name(unit.terrain)
    for i, seed in enumerate(unit.seeds):
        v = pop.valid[i]
        pop_s = None
        if unit.phase == "source":
            X, F = cX[i][cv[i]], cF[i][cv[i]]
            best = best_by_nds(F, cfg.source.pop_s)
            pop_s = (X[best], F[best])
        hist = progress.hist[i]
        cell = Cell(phase=unit.phase, terrain=name, algorithm=unit.algorithm, strategy=unit.strategy, seed=seed,
                    X=pop.X[i][v], F=pop.F[i][v], history={k: h for k, h in hist.items() if k != "F"},
                    hist_F=np.asarray(hist["F"]), pop={k: progress.pop_metrics[i][k][v] for k in METRIC_KEYS},
                    pop_s=pop_s, init_evals=int(progress.init_evals[i]), init_wall_s=float(progress.init_wall_s[i]),
                    **simulation_of(ev), penalty=float(ev.penalty), code=engine.code_version, machine=engine.machine,
                    segments=tuple(progress.computed_segments()), hv_ref=tuple(cfg.hv_reference(name)),
                    protocol=protocol(cfg))
        write_cell(engine.run.result_path(unit.phase, cell.id), cell)
    u.checkpoint.unlink(missing_ok=True)
    stream.log(engine, stream.log_best_gaits, unit)


def _save(engine: Engine, unit: Unit, *, states, progress: UnitState) -> None:
    checkpoint.save(engine.run.checkpoint_path(unit), uid=unit.uid, states=states, progress=progress, protocol=protocol(engine.cfg))


def _restore(engine: Engine, unit: Unit, alg):
    """(states, progress) from the unit's checkpoint, or None if it belongs to something else
    (then it is quarantined, named, and the unit starts over)."""
    path, S = engine.run.checkpoint_path(unit), len(unit.seeds)
    N = engine.cfg.source.pop_size if unit.phase == "source" else engine.cfg.pop_size
    # the pytree structure comes from tracing init on shapes only (no compute)
    template = jax.eval_shape(jax.vmap(alg.init), jax.ShapeDtypeStruct((S, 2), jnp.uint32),
                              jax.ShapeDtypeStruct((S, N, engine.robot.n_params), jnp.float32),
                              jax.ShapeDtypeStruct((S, N, 2), jnp.float32))
    restored = checkpoint.load(path, uid=unit.uid, template=template, n_seeds=S)
    if restored is None:
        root = engine.run.root
        dest = integrity.quarantine(path, root)
        say(f"{path.relative_to(root)} is a checkpoint of another unit, version or algorithm state; moved to "
            f"{dest.relative_to(root)}, and {unit.uid} starts over")
    return restored
