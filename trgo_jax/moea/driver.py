"""Run any algorithm on a jittable batched objective: one generation as a jittable step, a whole
run as one `lax.scan` (Brax-style), vmappable over seeds.

    step = generation(algo, objective_fn)          # step(state, key) -> (state, metrics)
    state, metrics = run(algo, key, objective_fn, X0, F0, generations)
    # 8 seeds at once:
    jax.vmap(lambda k: run(algo, k, objective_fn, X0, F0, generations))(jax.random.split(key, 8))

`objective_fn(X: (n, D)) -> F: (n, M)` must be a pure JAX function (for the simulator: the mjx
evaluator's `ev.fn` composed with taking F); it may also return `(F, metrics)`
(`split_output`). `trgo_jax.moea.minimize` builds on these steps, and runs host-side evaluators
too.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import jax
import jax.numpy as jnp

__all__ = ["generation", "run", "default_metrics", "split_output"]


def split_output(out) -> tuple[jax.Array, dict]:
    """(F, metrics) from what an objective returns: `F`, a pair `(F, metrics)`, or a record with
    fields `F` and (optionally) `metrics`. metrics: a mapping of per-row arrays ({} if none)."""
    if hasattr(out, "F"):
        return out.F, dict(getattr(out, "metrics", None) or {})
    if isinstance(out, (tuple, list)) and len(out) == 2:
        return out[0], dict(out[1] or {})
    return out, {}


def default_metrics(algo, state) -> dict[str, jax.Array]:
    """Per-generation summary of algo.population(state): objective means (M,) and minima (M,),
    and the evaluations spent so far."""
    _, F = algo.population(state)
    return {"f_mean": jnp.mean(F, axis=0), "f_min": jnp.min(F, axis=0), "n_evals": state.n_evals}


def generation(algo, objective_fn: Callable, metrics_fn: Callable | None = None,
               offspring: bool = False) -> Callable:
    """One generation (ask -> evaluate -> tell) as a pure `step(state, key) -> (state, metrics)`.

    metrics_fn(algo, state) -> pytree of arrays (default: default_metrics). Wrap with jax.jit to
    drive it from a host loop, e.g. to checkpoint every few generations. offspring=True makes
    the step return `(state, (metrics, X_new, F_new, objective_metrics))`: what was evaluated.
    """
    metrics_fn = metrics_fn or default_metrics

    def step(state, key):
        X, state = algo.ask(key, state)
        F, aux = split_output(objective_fn(X))
        state = algo.tell(state, X, F)
        m = metrics_fn(algo, state)
        return state, ((m, X, F, aux) if offspring else m)

    return step


@partial(jax.jit, static_argnames=("algo", "objective_fn", "generations", "metrics_fn"))
def run(algo, key: jax.Array, objective_fn: Callable, X0: jax.Array, F0: jax.Array,
        generations: int, metrics_fn: Callable | None = None):
    """init, then `generations` steps in one lax.scan. Returns (final_state, metrics) where each
    metrics leaf has a leading axis of length `generations` (after each tell).

    Compiles once per (algo config, objective_fn, shapes, generations, metrics_fn); the key,
    X0 and F0 are traced, so vmapping over seeds or initial populations reuses the program.
    """
    if not isinstance(generations, int) or generations < 1:
        raise ValueError(f"generations must be an int >= 1, got {generations!r}")
    k_init, k_run = jax.random.split(key)
    state = algo.init(k_init, X0, F0)
    return jax.lax.scan(generation(algo, objective_fn, metrics_fn), state,
                        jax.random.split(k_run, generations))
