"""Running a shard of a study: which units, in which order, concurrently where the physics
batches (trgo_jax.sim.pool), with one failed unit never stopping the rest."""

from __future__ import annotations

import sys
import time

from trgo_jax.study.core import integrity, throughput
from trgo_jax.study.core.console import say
from trgo_jax.study.core.grid import Unit, expand, needs_source, shard
from trgo_jax.study.core.schema import ConfigError
from trgo_jax.study.run import stop, stream
from trgo_jax.study.run.runner import Engine
from trgo_jax.study.run.unit import Stopped, run_unit


def run_concurrently(units: list[Unit], fn, pool) -> None:
    """fn(unit) for every unit, each in a thread registered with the pool (all counted before
    the first batch runs); re-raises the first exception that fn let through (fn handles a
    unit's own failure)."""
    pool.map(fn, units, [u.uid for u in units])


STOPPED = "<stopped>"  # the key in run_sweep's result when a stop was requested


def pool_phase(phase: str, pool, wall_s: float) -> dict:
    """One phase of the batched path: its wall time and its pool's counters."""
    return {"phase": phase, "wall_s": wall_s, "gaits": pool.rows, "padded_gaits": pool.padded_rows,
            "batches": pool.batches, "sim_s": pool.sim_seconds, "compile_s": pool.compile_seconds,
            "steady_steps_per_s": pool.steady_steps_per_s()}


def check_evaluators(engine: Engine) -> None:
    """Build every terrain's evaluator (still before any episode): invalid simulation options
    raise ConfigError naming the field."""
    cfg = engine.cfg
    try:
        for name in (cfg.source.terrain,) + cfg.targets:
            engine.evaluator(name)
    except (TypeError, ValueError) as err:
        raise ConfigError(f"config field 'simulation': {err}") from None


def open_sink(mode: str, penalty: float):
    """The Rerun sink for --rerun MODE, or None (said in one line) where no viewer can open:
    the sweep's results and report never wait on the viewer. ``penalty``: the evaluators' (the
    sink leaves gaits at the penalty out of its fronts)."""
    from trgo_jax.viz.rerun_mode import ViewerUnavailable
    from trgo_jax.viz.rerun_sink import RerunSink

    try:
        sink = RerunSink(penalty=penalty).open(mode)
    except ViewerUnavailable as err:
        say(f"--rerun {mode}: {err}; the sweep goes on without a viewer")
        return None
    sink.send_blueprint()
    return sink


def run_sweep(engine: Engine, k: int, n: int, *, rerun_mode: str = "off", progress: bool = True,
              concurrent: bool = True, max_batch: int | None = None) -> dict[str, str]:
    """Run shard k of n of the engine's config into its run folder (checked and prepared:
    see main). Returns {unit id: error} of failed units (empty: all done; the key STOPPED when a
    stop was requested, trgo_jax.study.run.stop). A full disk stops every unit at its next
    generation and raises the OSError (ENOSPC) once they have returned.

    concurrent (mjx and native): run the units of a phase in threads whose simulations are
    batched together, at most `max_batch` gaits per program (None: sim.pool.default_max_batch of
    the physics); otherwise one unit after another."""
    cfg, run = engine.cfg, engine.run
    sources, targets = expand(cfg, engine.jittable())
    mine = shard(targets, k, n)
    needed = [s for s in sources
              if any(needs_source(t) and cfg.source_algorithm(t.algorithm) == s.algorithm and t.seeds == s.seeds
                     for t in mine)]
    todo = [u for u in needed + mine if not run.done(u)]
    run.drop_finished_checkpoints([u for u in needed + mine if run.done(u)])
    total = sum(cfg.source.generations if u.phase == "source" else cfg.generations for u in todo)
    failed: dict[str, str] = {}
    stopped: list[str] = []
    full: list[OSError] = []  # a full disk stops the sweep: every other unit would fail the same way
    if rerun_mode != "off" and todo and not stop.requested():
        engine.sink = open_sink(rerun_mode, engine.penalty)
        stream.log(engine, stream.log_terrains, todo)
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
            run_unit(engine, u)
            err_file.unlink(missing_ok=True)
        except Stopped:
            stopped.append(u.uid)
        except Exception as err:  # noqa: BLE001 - one broken cell must not stop a long sweep
            import traceback

            if integrity.out_of_space(err):
                full.append(err)
                stop.request()  # the other units checkpoint (if they can) and return
                return
            failed[u.uid] = f"{type(err).__name__}: {err}"
            try:
                integrity.write_text(err_file, traceback.format_exc(), record=False)
                where = f"traceback in {err_file}"
            except OSError as werr:
                where = f"its traceback could not be written to {err_file}: {werr.strerror or werr}"
            say(f"unit {u.uid} failed: {failed[u.uid]} ({where}; a rerun retries it)")

    t_start = time.perf_counter()
    phases: list[dict] = []
    with tqdm(total=total, unit="gen", desc=f"{cfg.name} [{k}/{n}]", disable=not progress,
              dynamic_ncols=True, file=sys.stderr) as bar:
        engine.progress = bar
        if engine.poolable() and concurrent:
            # mjx and native: every unit of a phase runs in its own thread; their simulations are
            # batched across units and terrains (trgo_jax.sim.pool). Phase 1: the source runs and
            # the target units that do not need them (Random); phase 2: the rest.
            for phase in ("source", "target"):
                units = [u for u in todo if needs_source(u) == (phase == "target")]
                if not units or stop.requested():
                    continue
                engine.start_pool(sorted({u.terrain for u in units}, key=str), max_batch)
                t_phase = time.perf_counter()
                run_concurrently(units, run_one, engine.pool)
                p, engine.pool = engine.pool, None
                phases.append(pool_phase(phase, p, time.perf_counter() - t_phase))
                rate = p.steady_steps_per_s()
                steady = (f"steady {rate:,.0f} steps/s" if rate > 0 else
                          "no steady rate (every shape ran once)")
                if p.native:
                    say(f"{phase} pool: {p.batches} batches of C MuJoCo rollouts, {p.rows} gaits, "
                        f"{p.sim_seconds:.1f} s simulating; steady {rate:,.0f} steps/s")
                    continue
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
    if full:
        raise full[0]
    run.compact()
    finished = sum(run.done(u) for u in todo)
    wall = time.perf_counter() - t_start
    say(f"{finished} of {len(todo)} unit(s) finished in {wall:.1f} s "
        f"({len(needed) + len(mine) - len(todo)} done before, {len(failed)} failed)")
    if engine.simulated:
        impl, spe = engine.physics()
        throughput.write_record(run.root, machine=engine.machine, code=engine.code_version, backend=engine.backend,
                                impl=impl, units=len(todo), finished=finished, wall_s=wall, gaits=engine.simulated,
                                steps_per_episode=spe, phases=phases)
        say(f"sustained {engine.simulated * spe / wall:,.0f} physics steps/s over the {wall:.0f} s "
            f"({engine.simulated:,} gaits x {spe} steps)")
    if stop.requested() and finished + len(failed) < len(todo):  # something is left to resume
        unstarted = len(todo) - finished - len(stopped) - len(failed)
        failed = {**failed, STOPPED: f"{len(stopped)} unit(s) checkpointed, {unstarted} not started"}
    return failed
