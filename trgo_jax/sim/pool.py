"""Batch the simulations of many concurrent runs into one GPU program, or one C MuJoCo rollout.

A study is many small runs (cells x seeds, population 200). One run's generation fills a
fraction of a GPU, so an :class:`EvaluationPool` lets every run proceed in its own thread with
an ordinary evaluator (``pool.evaluator(terrain)``) and gathers their calls: when every
registered thread is waiting for a simulation, the rows of all pending calls, whatever their
terrain, are simulated together in one program of the ``mjx`` backend
(:func:`trgo_jax.sim.stacked.stack_terrains`: the model is vmapped over the terrain axis),
and each caller gets its own rows back. Nothing in the algorithms or the transfer strategies
changes. A run's numbers depend on which runs it was batched with only through float32
rounding inside XLA (rows are independent, padding rows are dropped, and each batch is laid out
by caller, the same in every run).

A program covers the terrains that have pending rows (the terrain axis gathers their models),
and the rows per terrain are bucketed (quarter-octave steps, at least ``min_rows``), so that a long
study compiles a handful of programs; they are compiled ahead of time, off the clock, and shared
by every pool of the same physics and shapes (the terrains are arguments). Calls
larger than ``max_batch`` gaits are split (default: :func:`default_max_batch`, less on MuJoCo Warp).
A batch that fails for want of device memory (:func:`out_of_memory`) is run again with half the
``max_batch``, down to ``min_rows`` a terrain, and the pool keeps the lower cap (``shrunk``).

On C MuJoCo (``native`` evaluators) a batch is one ``mujoco.rollout`` over every pending row,
each with its own terrain's model (:func:`trgo_jax.sim.native.stack_native`): the threads of a
rollout fill up as they do for one large call, nothing is padded or compiled, and each caller
gets exactly the numbers it gets alone. Since no number depends on the batching there, a batch
starts whenever the physics is idle and a call waits, not only once every thread waits: a
thread still computing (compiling its first generation, say, or Tr-GIGP's TCA) holds back no
one's simulations, and the cores simulate while it works.

Time accounting: each caller is charged its share of a batch's simulation time, in proportion
to its rows, not the time it waited (``excess_s()`` per thread: waited minus charged seconds).
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
import warnings

import jax
import jax.numpy as jnp
import numpy as np

from trgo_jax.sim.mjx_jax import JAX_MAX_BATCH
from trgo_jax.sim.stacked import stack_terrains
from trgo_jax.sim.warp import WARP_MAX_BATCH


def bucket(n: int, minimum: int = 64, multiple: int = 1) -> int:
    """The padded size for ``n`` rows: ``minimum`` or more, then quarter-octave steps (at most
    25 % padding), rounded up to a multiple of ``multiple`` (the device count)."""
    n = max(int(n), int(minimum))
    step = max(1, 2 ** (int(math.floor(math.log2(n))) - 2))
    n = -(-n // step) * step
    return -(-n // multiple) * multiple


NATIVE_MAX_BATCH = 1 << 20  # C MuJoCo rolls a batch out in chunks of its own: no cap needed


def default_max_batch(impl: str) -> int:
    """The most gaits of one pooled program for MJX's implementation ``impl`` (``"jax"`` or
    ``"warp"``): Warp's buffers live outside JAX's preallocated memory, so it gets fewer."""
    return WARP_MAX_BATCH if impl == "warp" else JAX_MAX_BATCH


# what XLA and MuJoCo Warp say when a program does not fit the device's memory
_OOM_MESSAGES = ("RESOURCE_EXHAUSTED", "out of memory", "Failed to allocate")


def out_of_memory(err: BaseException) -> bool:
    """Whether ``err`` says that a program did not fit the device's memory (XLA's
    RESOURCE_EXHAUSTED, CUDA's out of memory, or Warp's allocation failure in an FFI call)."""
    return any(m in str(err) for m in _OOM_MESSAGES)


class _Request:
    __slots__ = ("terrain", "X", "result", "error", "done", "share_s", "caller")

    def __init__(self, terrain: int, X: np.ndarray):
        self.terrain, self.X = terrain, X
        self.caller = threading.current_thread().name
        self.result = self.error = None
        self.done = False
        self.share_s = 0.0


class EvaluationPool:
    """``pool = EvaluationPool({name: mjx Evaluator})``; in each worker thread
    ``with pool.worker(): ... pool.evaluator(name)(X) ...``."""

    def __init__(self, evaluators: dict, *, max_batch: int | None = None, min_rows: int = 64):
        if not evaluators:
            raise ValueError("EvaluationPool needs at least one evaluator")
        kinds = {getattr(ev, "backend", None) for ev in evaluators.values()}
        if not (kinds <= {"mjx"} or kinds <= {"native"}):
            raise ValueError(f"EvaluationPool batches one backend, mjx or native; got {sorted(map(str, kinds))}")
        self.names = list(evaluators)
        self._evs = dict(evaluators)
        self._index = {n: i for i, n in enumerate(self.names)}
        self.native = kinds == {"native"}
        if self.native:  # C MuJoCo: one rollout over every row, each with its terrain's model
            from trgo_jax.sim.native import stack_native

            self._native = stack_native([ev.simulator for ev in evaluators.values()])
            max_batch = max_batch or NATIVE_MAX_BATCH
        else:
            self._fn = stack_terrains([ev.simulator for ev in evaluators.values()])
        if max_batch is None:
            # stack_terrains has checked that every evaluator has the same implementation
            max_batch = default_max_batch(str(getattr(next(iter(evaluators.values())), "impl", "jax")))
        self.max_batch, self.min_rows = int(max_batch), int(min_rows)
        self._cond = threading.Condition()
        self._active = 0
        self._busy = False
        self._pending: list[_Request] = []
        self._local = threading.local()
        self.batches = 0          # programs run
        self.rows = 0             # gaits simulated for callers
        self.padded_rows = 0      # gaits simulated including padding
        self.sim_seconds = 0.0
        self.compile_seconds = 0.0
        # the first run of each program shape, inside sim_seconds: MuJoCo Warp compiles its CUDA
        # kernels at its first launch, which the ahead-of-time compile does not see
        self.first_run_seconds = 0.0
        self.first_run_rows = 0
        self.programs: set[tuple[int, int]] = set()  # (terrains, rows per terrain) run
        self.shrunk: list[tuple[int, int]] = []  # (max_batch before, after) at each out-of-memory

    # ---- threads
    def reserve(self, n: int) -> None:
        """Count ``n`` workers before their threads start (each then enters
        ``worker(reserved=True)``), so that no batch runs before all of them have called."""
        with self._cond:
            self._active += n

    @contextlib.contextmanager
    def worker(self, reserved: bool = False):
        """Register the current thread: batches wait for it to call or to leave."""
        if not reserved:
            with self._cond:
                self._active += 1
        self._local.registered = True
        try:
            yield self
        finally:
            self._local.registered = False
            with self._cond:
                self._active -= 1
                self._cond.notify_all()

    @contextlib.contextmanager
    def released(self):
        """A registered thread that waits on other workers (e.g. joins them) steps out of the
        count meanwhile, so that batches do not wait for it."""
        with self._cond:
            self._active -= 1
            self._cond.notify_all()
        try:
            yield self
        finally:
            with self._cond:
                self._active += 1

    def map(self, fn, items, names) -> list:
        """``[fn(x) for x in items]``, each call in its own worker thread (named ``names[i]``,
        which orders its rows in a batch); the calling thread is released meanwhile. Re-raises
        the first exception."""
        results, errors = [None] * len(items), []

        def work(i, x):
            try:
                with self.worker(reserved=True):
                    results[i] = fn(x)
            except BaseException as err:  # noqa: BLE001 - re-raised in the caller
                errors.append(err)

        threads = [threading.Thread(target=work, args=(i, x), name=str(n), daemon=True)
                   for i, (x, n) in enumerate(zip(items, names))]
        with (self.released() if getattr(self._local, "registered", False) else contextlib.nullcontext()):
            self.reserve(len(threads))
            for t in threads:
                t.start()
            for t in threads:
                t.join()
        if errors:
            raise errors[0]
        return results

    def steady_steps_per_s(self) -> float:
        """Physics steps per second over the batches after each program shape's first run
        (padding rows included: they are simulated too); 0 until a shape has run twice."""
        rows, secs = self.padded_rows - self.first_run_rows, self.sim_seconds - self.first_run_seconds
        steps = max(ev.steps_per_episode for ev in self._evs.values())
        return rows * steps / secs if rows > 0 and secs > 0 else 0.0

    def excess_s(self) -> float:
        """Seconds this thread waited for simulations beyond its charged share (cumulative)."""
        return getattr(self._local, "excess", 0.0)

    def evaluator(self, name: str) -> "PooledEvaluator":
        if name not in self._index:
            raise KeyError(f"terrain {name!r} is not in this pool; it has {self.names}")
        return PooledEvaluator(self, name)

    # ---- batching
    def submit(self, name: str, X: np.ndarray):
        if not getattr(self._local, "registered", False):
            with self.worker():  # a lone caller is a batch of its own
                return self.submit(name, X)
        t0 = time.perf_counter()
        req = _Request(self._index[name], np.asarray(X))  # as the caller gave it (MJX casts to float32)
        batch = None
        with self._cond:
            self._pending.append(req)
            self._cond.notify_all()
            while not req.done:
                # mjx: when every registered thread waits (one program for all); C MuJoCo:
                # whenever the physics is idle
                if not self._busy and len(self._pending) >= (1 if self.native else self._active):
                    batch, self._pending, self._busy = self._pending, [], True
                    break
                self._cond.wait()
        if batch is not None:
            try:
                self._run_fitting(batch)
            except BaseException as err:  # noqa: BLE001 - handed to every caller of the batch
                for r in batch:
                    r.error = err
            finally:
                with self._cond:
                    self._busy = False
                    for r in batch:
                        r.done = True
                    self._cond.notify_all()
        self._local.excess = self.excess_s() + (time.perf_counter() - t0) - req.share_s
        if req.error is not None:
            raise req.error
        return req.result

    def _run_fitting(self, batch: list[_Request]) -> None:
        """:meth:`_run`, again with half the ``max_batch`` while the device runs out of memory
        (rows are independent, so a smaller program gives each caller the same rows)."""
        while True:
            counts = (self.padded_rows, self.first_run_rows, self.first_run_seconds, set(self.programs))
            try:
                return self._run(batch)
            except Exception as err:  # noqa: BLE001 - re-raised unless it is an out-of-memory
                # a failed attempt's programs did not run for anyone: leave them out of the counts
                self.padded_rows, self.first_run_rows, self.first_run_seconds, self.programs = counts
                floor = self.min_rows * len({r.terrain for r in batch})
                if not out_of_memory(err) or self.max_batch <= floor:
                    raise
                before, self.max_batch = self.max_batch, max(floor, self.max_batch // 2)
                self.shrunk.append((before, self.max_batch))
                warnings.warn(f"EvaluationPool: a program of up to {before} gaits ran out of device memory; "
                              f"running it again with at most {self.max_batch} ({str(err).splitlines()[0][:200]})",
                              RuntimeWarning, stacklevel=2)

    def _run(self, batch: list[_Request]) -> None:
        if self.native:
            return self._run_native(batch)
        t0 = time.perf_counter()
        terrains = sorted({r.terrain for r in batch})
        # rows in the order of the callers' thread names, not of arrival: each batch holds one
        # call of every waiting thread, so its layout is the same in every run
        per = {t: sorted((r for r in batch if r.terrain == t), key=lambda r: r.caller) for t in terrains}
        X_t = {t: np.concatenate([r.X for r in per[t]]) for t in terrains}
        n_max = max(x.shape[0] for x in X_t.values())
        ndev = self._fn.n_devices
        chunk = bucket(min(n_max, max(1, self.max_batch // len(terrains))), self.min_rows, ndev)
        out = {t: [] for t in terrains}
        for lo in range(0, n_max, chunk):
            blocks = []
            for t in terrains:
                x = X_t[t][lo:lo + chunk]
                if x.shape[0] == 0:
                    x = X_t[t][:1]
                blocks.append(np.concatenate([x, np.repeat(x[-1:], chunk - x.shape[0], axis=0)]))
            Xb, idx = jnp.asarray(np.stack(blocks), jnp.float32), jnp.asarray(terrains, jnp.int32)
            exe, tc = self._fn.compile(Xb, idx)  # compile time is kept out of every caller's share
            self.compile_seconds += tc
            t0 += tc
            shape = (len(terrains), chunk)
            first, t1 = shape not in self.programs, time.perf_counter()
            self.programs.add(shape)
            m = exe(Xb, idx)
            m = jax.tree.map(np.asarray, m)
            if first:
                self.first_run_seconds += time.perf_counter() - t1
                self.first_run_rows += len(terrains) * chunk
            for i, t in enumerate(terrains):
                n_t = max(0, min(chunk, X_t[t].shape[0] - lo))
                out[t].append(jax.tree.map(lambda a: a[i, :n_t], m))
            self.padded_rows += len(terrains) * chunk
        dt = time.perf_counter() - t0
        total = sum(r.X.shape[0] for r in batch)
        for t in terrains:
            mt = jax.tree.map(lambda *a: np.concatenate(a), *out[t])
            lo = 0
            for r in per[t]:
                n = r.X.shape[0]
                r.result = jax.tree.map(lambda a: a[lo:lo + n], mt).to_numpy()
                r.share_s = dt * n / total
                lo += n
        self.batches += 1
        self.rows += total
        self.sim_seconds += dt

    def _run_native(self, batch: list[_Request]) -> None:
        """C MuJoCo: every row of the batch in rollouts of mixed terrains, callers in the order
        of their thread names; nothing to pad or compile."""
        t0 = time.perf_counter()
        batch = sorted(batch, key=lambda r: r.caller)
        results = self._native([(r.terrain, r.X) for r in batch])
        dt = time.perf_counter() - t0
        total = sum(r.X.shape[0] for r in batch)
        for r, out in zip(batch, results):
            r.result = out.to_numpy()
            r.share_s = dt * r.X.shape[0] / total
        self.batches += 1
        self.rows += total
        self.padded_rows += total
        self.sim_seconds += dt


class PooledEvaluator:
    """An evaluator of one terrain whose calls go through an :class:`EvaluationPool`.

    Same call and attributes as the wrapped :class:`~trgo_jax.sim.evaluator.Evaluator`, but not
    ``jittable``: its simulations happen on the host side of a pool batch."""

    jittable = False
    fn = None

    def __init__(self, pool: EvaluationPool, name: str):
        self.pool, self.name = pool, name
        self.ev = pool._evs[name]

    def __call__(self, X):
        X = self.ev.validate(X)
        out = self.pool.submit(self.name, X)  # an Evaluation, as the wrapped evaluator's
        self.ev.n_evals += X.shape[0]
        return out

    def __getattr__(self, attr):  # terrain, penalty, backend, trajectory, validate, ...
        return getattr(self.ev, attr)
