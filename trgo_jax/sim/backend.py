"""The records a simulation backend hands to the evaluator and to the pool.

Each backend module (:mod:`~trgo_jax.sim.native`, :mod:`~trgo_jax.sim.mjx_jax`,
:mod:`~trgo_jax.sim.warp`) builds a :class:`Backend` for one terrain: pure functions over the
gaits plus the data they close over. :func:`trgo_jax.sim.stacked.stack_terrains` turns MJX
backends of several terrains into one :class:`Stacked` program.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

from trgo_jax.sim.episode import Episode


@dataclasses.dataclass(frozen=True, eq=False)
class Backend:
    """One terrain's simulator.

    - model: the compiled ``mujoco.MjModel``; episode: the static settings.
    - run: ``X (N, D) -> Evaluation``, a batch called from the host (chunked and padded as the
      backend needs; the evaluator converts its arrays to numpy).
    - sensors: ``X (N, D) -> (N, samples, n_sensor)``, float64 samples at 100 Hz.
    - fn: the pure JAX ``X -> Evaluation`` of the same physics (usable inside ``jit``/``scan``),
      or None where the simulation runs outside JAX (C MuJoCo).
    - scene: what the MJX rollout simulates, for stacking terrains: a
      :class:`~trgo_jax.sim.mjx_rollout.Scene` on MJX-JAX, a
      :class:`~trgo_jax.sim.warp.WarpScene` on MuJoCo Warp, None on C MuJoCo."""

    model: Any
    episode: Episode
    run: Callable
    sensors: Callable
    fn: Callable | None = None
    scene: Any = None


@dataclasses.dataclass(frozen=True, eq=False)
class Stacked:
    """Several terrains of one grid as one program: ``(X (T, R, D), idx (T,)) -> Evaluation
    (T, R)``, block ``t`` simulated on terrain ``idx[t]``.

    compile: ``(X, idx) -> (program, seconds spent compiling now, 0 if it was compiled before)``,
    ``program(X, idx) -> Evaluation``: compiled ahead of time, so that a caller can keep the
    compilation off its clock. n_devices: the devices the gait axis ``R`` is sharded over (``R``
    must be a multiple of it)."""

    compile: Callable
    n_devices: int = 1

    def __call__(self, X, idx):
        return self.compile(X, idx)[0](X, idx)
