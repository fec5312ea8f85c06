"""What a `minimize` callback sees after each generation, and how its answer stops the run.

A callback is a host function `GenerationInfo -> bool | None`; one that returns True stops the
run after that generation, once every callback has seen it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any


@dataclasses.dataclass(frozen=True)
class GenerationInfo:
    """What a callback sees after each generation (with a leading S axis for a batch of keys).

    generation: generations told so far, counting those of a resumed state; n_evals: evaluations
    so far per seed (the initial population included); X (N, D), F (N, M): the population after
    tell; X_new, F_new: the individuals evaluated in this generation, as told (F_new in X's
    dtype); metrics: the evaluator's metrics of X_new ({} for X -> F; numpy from a host
    evaluator); stats: this generation's history entries.
    """

    generation: int
    n_evals: int
    X: Any
    F: Any
    state: Any
    X_new: Any
    F_new: Any
    metrics: dict
    stats: dict


def check_callbacks(callbacks: Sequence[Callable] | Callable) -> tuple[Callable, ...]:
    """One callback or a sequence of them, as a tuple; TypeError naming the first that is not callable."""
    callbacks = (callbacks,) if callable(callbacks) else tuple(callbacks)
    for i, cb in enumerate(callbacks):
        if not callable(cb):
            raise TypeError(f"callbacks[{i}] must be callable (GenerationInfo -> bool | None), got {cb!r}")
    return callbacks


def call_callbacks(callbacks: tuple[Callable, ...], info: GenerationInfo) -> bool:
    """Call every callback with ``info`` (all of them, in order); whether one asks to stop."""
    return any([_wants_stop(cb(info)) for cb in callbacks])


def _wants_stop(ret) -> bool:
    return ret is not None and bool(ret)
