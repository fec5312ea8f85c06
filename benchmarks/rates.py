"""The C MuJoCo references of ``benchmarks.throughput``: the bare ``mj_step`` rate and
``mujoco.rollout`` on one thread, and the aggregate steps/s of independent one-thread processes
started together (bare ``mj_step`` loops, or ``mujoco.rollout`` over a share of the gaits), the
limit for the ``native`` backend. Processes are spawned, never forked: the caller has started
XLA's threads.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from trgo_jax import terrains
from trgo_jax.robots import hexapod


def _held_tripod(terrain, contact="body"):
    """The model and a state holding the tripod's t = 0 targets, settled for 200 steps."""
    m = hexapod.build_model(terrain, contact=contact)
    d = hexapod.initial_data(m)
    amp, phase, offset = hexapod.decode(hexapod.tripod())
    d.ctrl[:] = hexapod.targets(amp, phase, offset, 2 * np.pi, 0.0, xp=np)
    mujoco.mj_step(m, d, nstep=200)
    return m, d


def bare_step_rate(terrain, steps: int = 20000, contact: str = "body") -> dict:
    """One thread, C loop: ``mj_step(m, d, nstep)`` holding the tripod's t = 0 targets, and
    ``mujoco.rollout`` with one thread on the tripod's real control sequence."""
    from mujoco import rollout as mj_rollout

    from trgo_jax.sim import native

    m, d = _held_tripod(terrain, contact)
    t0 = time.perf_counter()
    mujoco.mj_step(m, d, nstep=steps)
    bare = steps / (time.perf_counter() - t0)
    s0, _ = native.initial_state(m)
    ctrl = native.controls(hexapod.tripod()[None], omega=2 * np.pi, steps=steps, dt=m.opt.timestep)
    with mj_rollout.Rollout(nthread=0) as pool:
        pool.rollout(m, mujoco.MjData(m), s0[None], ctrl[:, :200], nstep=200)
        t0 = time.perf_counter()
        pool.rollout(m, mujoco.MjData(m), s0[None], ctrl, nstep=steps)
        roll1 = steps / (time.perf_counter() - t0)
    return {"bare_mj_step": bare, "rollout_1thread": roll1}


def _rollout_worker(name, X, episode_s, solver, contact, barrier, out):
    from mujoco import rollout as mj_rollout

    from trgo_jax.sim import native

    m = hexapod.build_model(terrains.load(name), solver_iterations=solver[0], ls_iterations=solver[1], contact=contact)
    s0, _ = native.initial_state(m)
    steps = int(round(episode_s / m.opt.timestep))
    ctrl = native.controls(X, omega=2 * np.pi, steps=steps, dt=m.opt.timestep)
    with mj_rollout.Rollout(nthread=0) as pool:
        warm = min(50, steps)
        pool.rollout(m, mujoco.MjData(m), s0[None], ctrl[:1, :warm], nstep=warm)  # warm up
        barrier.wait()
        t0 = time.perf_counter()
        pool.rollout(m, mujoco.MjData(m), np.tile(s0, (len(X), 1)), ctrl, nstep=steps)
    out.put((len(X) * steps, time.perf_counter() - t0))


def rollout_processes_rate(terrain_name: str, X: np.ndarray, episode_s: float, processes: int,
                           solver=(100, 50), contact: str = "body") -> float:
    """Aggregate steps/s of ``processes`` independent processes, each rolling out its share of
    the gaits ``X`` on one thread (``mujoco.rollout(nthread=0)``: a C loop of ``mj_step``),
    started together."""
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    barrier, out = ctx.Barrier(processes), ctx.Queue()
    parts = [p for p in np.array_split(X, processes) if len(p)]
    procs = [ctx.Process(target=_rollout_worker, args=(terrain_name, p, episode_s, solver, contact, barrier, out))
             for p in parts]
    if len(procs) < processes:  # fewer gaits than processes
        return float("nan")
    for pr in procs:
        pr.start()
    res = _collect(procs, out, timeout_s=1800)
    return sum(n for n, _ in res) / max(t for _, t in res)


def _collect(procs, out, timeout_s: float) -> list:
    """One result from each of ``procs`` (started) through ``out``, then join them. Raises
    RuntimeError as soon as one of them has died without its result (the others are stopped),
    TimeoutError after ``timeout_s``."""
    import queue

    res, t_end = [], time.monotonic() + timeout_s
    try:
        while len(res) < len(procs):
            try:
                res.append(out.get(timeout=1.0))
                continue
            except queue.Empty:
                pass
            dead = [pr for pr in procs if pr.exitcode not in (None, 0)]
            if dead:
                raise RuntimeError(f"a benchmark process exited with status {dead[0].exitcode} before its result "
                                   "(its traceback is above)")
            if time.monotonic() > t_end:
                raise TimeoutError(f"no result from {len(procs) - len(res)} benchmark process(es) in {timeout_s:.0f} s")
    finally:
        for pr in procs:
            if pr.exitcode is None and len(res) < len(procs):
                pr.terminate()
            pr.join()
    return res


def _bare_worker(name, steps, contact, barrier, out):
    m, d = _held_tripod(terrains.load(name), contact)
    barrier.wait()
    t0 = time.perf_counter()
    mujoco.mj_step(m, d, nstep=steps)
    out.put(time.perf_counter() - t0)


def bare_processes_rate(terrain_name: str, processes: int, steps: int = 20000, contact: str = "body") -> float:
    """Aggregate steps/s of ``processes`` independent processes, each a bare one-thread
    ``mj_step`` loop (:func:`bare_step_rate`), started together: the machine's limit for
    independent simulations (cores share caches and memory bandwidth, so it is below
    ``processes`` x one process)."""
    import multiprocessing as mp

    ctx = mp.get_context("spawn")  # no fork of a process that has started XLA's threads
    barrier, out = ctx.Barrier(processes), ctx.Queue()
    procs = [ctx.Process(target=_bare_worker, args=(terrain_name, steps, contact, barrier, out))
             for _ in range(processes)]
    for pr in procs:
        pr.start()
    times = _collect(procs, out, timeout_s=600)
    return processes * steps / max(times)
