"""``trgo sweep`` (``python -m experiments.sweep``): run a Tr-GO study, terrains x algorithms x
initial-population strategies x seeds, into a run folder, and write its report (docs/experiments.md).

    trgo sweep                                  # built-in demo (the config named demo)
    trgo sweep --config paper --backend mjx
    trgo sweep --config quick --shard 0/2 &     # two processes share one run folder
    trgo sweep --config quick --shard 1/2
    trgo sweep --config quick --seeds 1         # one seed of it (a study grows by seeds)

Every key is derived from (seed, unit identity), never the order of execution, so --shard,
resume and one uninterrupted run give the same numbers (trgo_jax.study.core.grid). A unit checkpoints
its full state every `checkpoint_every` generations, atomically, its SHA-256 recorded; finished
cells are skipped. Before it computes, a sweep verifies every file of its folder and moves one
that fails into quarantine/, to be computed again (trgo_jax.study.core.integrity); it locks the folder
against a second sweep (trgo_jax.study.core.lock). Interrupting (SIGINT, e.g. Ctrl-C, SIGTERM or SIGHUP,
from the first line on) stops gracefully: every running unit finishes its generation, checkpoints
it and returns, and the sweep exits with status 130 without a report; the same command resumes
with nothing lost. A signal once every unit is finished lets the report be written, says so, and
exits as a finished sweep does. A second signal exits at once (back to the last checkpoint).
--time-limit SECONDS does the same after that long (status 3). A full disk stops the sweep with
one line naming the folder, status 2. docs/reliability.md lists the faults a run folder survives.

This module computes; the command (trgo_jax.cli) writes the report once every unit is finished,
and answers --report-only as ``trgo report`` does.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import threading
import time
from pathlib import Path

from collections.abc import Callable

from trgo_jax.study.core import config as config_mod
from trgo_jax.study.core import integrity
from trgo_jax.study.core.console import say
from trgo_jax.study.core.grid import parse_seeds, parse_shard
from trgo_jax.study.core.integrity import no_space
from trgo_jax.study.core.lock import RunFolderLocked, RunLock, holders
from trgo_jax.study.core.runfolder import (RunFolder, check_same_simulation, check_writable, config_must_be_written,
                                           prepare_run_folder)
from trgo_jax.study.core.schema import BACKENDS, ConfigError, SweepConfig
from trgo_jax.study.run import stop

REPORT_MESSAGE = "writing the report, then exiting"
STOP_MESSAGE = ("stopping after the current generation of every running unit (each checkpoints; the same "
                "command resumes; a unit still computing its initial population, Tr-GIGP's say, finishes that "
                "first)")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="trgo sweep", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", default=None,
                   help="YAML config, or the name of a built-in one (" + ", ".join(config_mod.available()) + "; default: demo)")
    p.add_argument("--out", default=None, help="run folder (default: runs/<config name>)")
    p.add_argument("--shard", default="0/1", help="K/N: run the K-th of N deterministic blocks of cells (0-based)")
    p.add_argument("--seeds", default=None,
                   help="run only these of the config's seeds (comma-separated, e.g. 3,4). The run folder keeps "
                        "the whole config and the report covers every finished cell, so a study can grow by "
                        "seeds across calls. On mjx a unit simulates the seeds it is given together, so give "
                        "only the seeds not yet run: a unit of all the config's seeds would run the finished "
                        "ones again")
    p.add_argument("--backend", default=None, choices=BACKENDS, help="override the config's backend")
    p.add_argument("--rerun", default="off",
                   help="stream to Rerun: off | spawn | save:PATH | connect:URL (default off)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--resume", dest="fresh", action="store_false", default=False,
                   help="skip finished cells, resume unfinished ones from their checkpoint (default)")
    g.add_argument("--fresh", dest="fresh", action="store_true",
                   help="discard earlier results in the run folder and start over")
    p.add_argument("--report-only", action="store_true",
                   help="only rebuild summary, plots and report, as trgo report does (of --out's own config "
                        "unless --config is given)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--time-limit", type=float, default=None, metavar="SECONDS",
                   help="stop gracefully after this long (every running unit checkpoints; exit status 3); "
                        "the same command resumes")
    p.add_argument("--sequential", action="store_true",
                   help="run units one after another (on mjx each generation one compiled program) "
                        "(default: units run concurrently and their simulations are batched)")
    p.add_argument("--max-batch", type=int, default=None,
                   help="mjx: most gaits simulated in one program (default 65536 on MJX-JAX, "
                        "24576 on MuJoCo Warp, whose buffers lie outside JAX's memory)")
    return p


def check_flags(args: argparse.Namespace) -> tuple[int, int]:
    """The flags that need no config, checked (ConfigError naming the flag); --shard's (K, N)."""
    k, n = parse_shard(args.shard)
    if args.max_batch is not None and args.max_batch < 1:
        raise ConfigError(f"--max-batch: got {args.max_batch}; allowed: a positive number of gaits")
    if args.time_limit is not None and not (math.isfinite(args.time_limit) and args.time_limit > 0):
        raise ConfigError(f"--time-limit: got {args.time_limit}; allowed: a positive number of seconds")
    return k, n


def _check_rerun(mode: str) -> str:
    if mode == "off":
        return mode
    from trgo_jax.viz.rerun_mode import parse_mode

    try:
        parse_mode(mode)
    except ValueError as err:
        raise ConfigError(f"--rerun: {err}") from None
    return mode


def _compile_cache(cfg: SweepConfig) -> None:
    """The persistent XLA cache (trgo_jax.study.run.xla_cache) for the config's physics, set
    before anything compiles; an invalid backend or impl is left to the config's checks."""
    from trgo_jax.sim.evaluator import pick_backend, pick_impl
    from trgo_jax.study.run import xla_cache

    try:
        backend = pick_backend(cfg.backend)
        impl = pick_impl((cfg.simulation or {}).get("impl", "auto"), backend)
    except (TypeError, ValueError):
        return
    xla_cache.enable(backend, impl)


def stopped_before_work() -> int:
    print("stopped before any work; run the same command to start", file=sys.stderr)
    return stop.EXIT_STATUS


def main(argv: list[str] | None = None, *, then: Callable[[RunFolder, SweepConfig], int] | None = None) -> int:
    """The sweep of the command line (but --report-only, which trgo_jax.cli answers). Everything is
    validated before the run folder is touched; then the folder is locked (trgo_jax.study.core.lock),
    verified (RunFolder.repair) and computed into. Once every unit is finished, ``then(run, cfg)``
    runs while the folder is still locked (the command writes the report) and gives the status;
    a unit that failed makes it 1."""
    with stop.handling(STOP_MESSAGE, say):
        return _main(build_parser().parse_args(argv), then)


def _main(args: argparse.Namespace, then) -> int:
    import jax

    from trgo_jax import parallel
    from trgo_jax.study.run.runner import Engine
    from trgo_jax.study.run.scheduler import STOPPED, check_evaluators, run_sweep

    # under a cluster launcher (srun, mpirun, JAX_COORDINATOR_ADDRESS): one JAX process per task,
    # each with its local GPUs; without --shard, task i of n runs shard i/n
    distributed = parallel.initialize_distributed()
    fresh = args.fresh
    try:
        run = RunFolder(Path(args.out)) if args.out else None
        cfg = config_mod.load(args.config)
        if args.backend is not None:
            cfg = dataclasses.replace(cfg, backend=args.backend)
        _compile_cache(cfg)
        k, n = check_flags(args)
        if distributed and args.shard == "0/1":
            k, n = jax.process_index(), jax.process_count()
        if fresh and n > 1:
            raise ConfigError("--fresh with --shard K/N (N > 1) would delete the other shards' results; "
                              "start once with --fresh (or an empty --out), then run the shards")
        run_cfg = cfg
        if args.seeds is not None:
            if fresh:
                raise ConfigError(SEEDS_ALONE)
            run_cfg = dataclasses.replace(cfg, seeds=parse_seeds(args.seeds, cfg.seeds))
        rerun_mode = _check_rerun(args.rerun)
        run = run or RunFolder(Path("runs") / cfg.name)
        lock = RunLock(run.root, (k, n), fresh=fresh)
        lock.check()  # read only, as every check here: nothing is written before all pass
        if not fresh:
            config_must_be_written(run, cfg)  # another config's folder is refused here
        engine = Engine(run_cfg, run, run_cfg.backend)
        check_evaluators(engine)
        if not fresh:
            check_same_simulation(run, engine.simulation())
        if stop.requested():
            return stopped_before_work()
        check_writable(run.root)
    except (ConfigError, RunFolderLocked) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    try:
        lock.acquire(note=say)
    except RunFolderLocked as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        return no_space(err, run.root)
    forget = stop.on_abort(lock.release)
    timer = _time_limit(args.time_limit)
    try:
        if len(holders(run.root)) == 1:  # no other sweep writes here: a dead one's temporaries can go
            integrity.remove_stale_temporaries([run.root, run.source, run.cells, run.checkpoints])
        prepare_run_folder(run, cfg, fresh=fresh)
        run.repair()
        if stop.requested():
            return stopped_before_work()
        failed = run_sweep(engine, k, n, rerun_mode=rerun_mode, progress=not args.no_progress,
                           concurrent=not args.sequential, max_batch=args.max_batch)
        if STOPPED in failed:
            print(f"stopped: {failed[STOPPED]}; run the same command to resume (no report written)",
                  file=sys.stderr)
            return TIME_LIMIT_STATUS if timer is not None and timer.fired else stop.EXIT_STATUS
        if stop.requested():  # asked while the last generations ran: nothing is left to stop
            say("every unit finished before the stop took effect, so nothing is left to resume: writing the report")
        if timer is not None:
            timer.cancel()  # the report is not cut short
        stop.install(f"every unit is finished: {REPORT_MESSAGE} as a finished sweep does")
        status = then(run, cfg) if then is not None else 0
        return status or (1 if failed else 0)
    except OSError as err:
        return no_space(err, run.root)
    finally:
        if timer is not None:
            timer.cancel()
        forget()
        lock.release()


SEEDS_ALONE = ("--seeds runs some of the config's seeds into a folder that keeps the others; it does not go "
               "with --fresh (which would delete them) or --report-only")


def computing_flags(args: argparse.Namespace) -> list[str]:
    """The flags given that only change how cells are computed (--backend, --rerun, --fresh,
    --shard, --time-limit, --sequential, --max-batch), which --report-only has nothing to apply
    to."""
    given = {"--backend": args.backend is not None, "--rerun": args.rerun != "off", "--fresh": args.fresh,
             "--shard": args.shard != "0/1", "--time-limit": args.time_limit is not None,
             "--sequential": args.sequential, "--max-batch": args.max_batch is not None}
    return [flag for flag, on in given.items() if on]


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
