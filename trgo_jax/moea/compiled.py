"""The compiled pieces of :func:`trgo_jax.moea.optimize.minimize`, over one key or a batch of S
keys (``batched``: every array with a leading S axis): the algorithm's ``init``, ``ask``, ``tell``
and ``population``, the population's statistics, and one whole generation (ask -> evaluate ->
tell) as one program; the evaluation of a generation's rows, compiled or on the host; and
:func:`compile_generation`, the generation compiled ahead of time for a caller with its own loop.

Algorithms and problems are static arguments: a run compiles once per (algorithm config,
problem, shapes), and a second run of the same kind reuses the program.
"""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

from trgo_jax.moea.base import check_algorithm
from trgo_jax.moea.driver import generation, split_output
from trgo_jax.moea.indicators import hypervolume

__all__ = ["compile_generation"]


def check_key(key) -> int | None:
    """None for one key, S for a batch of S keys; raise for anything else."""
    if isinstance(key, (jax.Array, np.ndarray)):
        if jax.dtypes.issubdtype(key.dtype, jax.dtypes.prng_key) and key.ndim <= 1:
            return None if key.ndim == 0 else key.shape[0]
        if key.dtype == np.uint32 and key.ndim in (1, 2) and key.shape[-1] == 2:  # jax.random.PRNGKey
            return None if key.ndim == 1 else key.shape[0]
    raise TypeError(f"key must be a JAX PRNG key such as jax.random.key(0), or a batch of S keys "
                    f"(shape (S,)), got {key!r}")


class _ById:
    """Hashes an unhashable algorithm or function by identity, so that it can be static."""

    def __init__(self, obj):
        self.obj = obj

    def __getattr__(self, name):
        return getattr(self.obj, name)

    def __call__(self, *args, **kwargs):
        return self.obj(*args, **kwargs)


def static(obj):
    try:
        hash(obj)
    except TypeError:
        return _ById(obj)
    return obj


def unwrap(obj):
    return obj.obj if isinstance(obj, _ById) else obj


def _vmap_if(f, batched: bool):
    return jax.vmap(f) if batched else f


def _checked(fn, X):
    F, metrics = split_output(fn(X))
    if getattr(F, "ndim", None) != 2 or F.shape[0] != X.shape[0]:
        raise ValueError(f"problem_or_evaluator must return F of shape ({X.shape[0]}, M) for X of shape "
                         f"{tuple(X.shape)}, or (F, metrics); got F of shape {getattr(F, 'shape', None)}")
    return F, metrics


@partial(jax.jit, static_argnames=("fn", "batched"))
def evaluate_jit(fn, X, batched):
    return _vmap_if(partial(_checked, fn), batched)(X)


def evaluate_host(fn, X):
    """One host call for every row of X (..., D): F (..., M) as numpy, metrics reshaped alike."""
    X = np.asarray(X)
    lead = X.shape[:-1]
    F, metrics = _checked(fn, X.reshape(-1, X.shape[-1]))
    F = np.asarray(F)
    return F.reshape(lead + F.shape[1:]), {k: np.asarray(v).reshape(lead + np.shape(v)[1:])
                                           for k, v in metrics.items()}


@partial(jax.jit, static_argnames=("algo", "batched"))
def init(algo, key, X0, F0, batched):
    return _vmap_if(algo.init, batched)(key, X0, F0)


@partial(jax.jit, static_argnames=("algo", "batched"))
def ask(algo, key, state, batched):
    return _vmap_if(algo.ask, batched)(key, state)


@partial(jax.jit, static_argnames=("algo", "batched"))
def tell(algo, state, X, F, batched):
    return _vmap_if(algo.tell, batched)(state, X, F)


@partial(jax.jit, static_argnames=("algo", "batched"))
def population(algo, state, batched):
    return _vmap_if(algo.population, batched)(state)


def _stats_one(algo, state, ref):
    _, F = algo.population(state)
    out = {"f_min": jnp.min(F, axis=0), "f_mean": jnp.mean(F, axis=0)}
    if ref is not None:
        out["hv"] = hypervolume(F, ref)
    return out


@partial(jax.jit, static_argnames=("algo", "batched"))
def stats(algo, state, ref, batched):
    return _vmap_if(lambda s: _stats_one(algo, s, ref), batched)(state)


@partial(jax.jit, static_argnames=("algo", "fn", "batched"))
def step(algo, fn, state, key, ref, batched):
    """One generation, ask -> evaluate -> tell, as one program: (state, (stats, X_new, F_new,
    metrics)). A batch of seeds is evaluated as one call on all S x N rows, as a host evaluator
    sees it (a simulator batches rows, not seeds)."""
    if not batched:
        one = generation(algo, lambda X: _checked(fn, X), lambda a, s: _stats_one(a, s, ref), offspring=True)
        return one(state, key)
    X, state = jax.vmap(algo.ask)(key, state)
    F, metrics = _checked(fn, X.reshape((-1, X.shape[-1])))
    lead = X.shape[:-1]
    F, metrics = F.reshape(lead + F.shape[1:]), {k: v.reshape(lead + v.shape[1:]) for k, v in metrics.items()}
    state = jax.vmap(algo.tell)(state, X, F)
    return state, (jax.vmap(lambda s: _stats_one(algo, s, ref))(state), X, F, metrics)


def compile_generation(algorithm, state, key, fn=None):
    """``minimize``'s generation, compiled ahead of time for a state and key (or S keys) of
    these shapes, for a caller with its own loop (``trgo_jax.study.run.runner``: checkpoints, pooled
    evaluation, wall times without compilation). fn, pure JAX ``X -> F`` or ``(F, metrics)``:
    ``step(state, key) -> (state, (stats, X_new, F_new, metrics))``. fn None (a host evaluator):
    ``(ask(key, state) -> (X_new, asked), tell(asked, X_new, F_new) -> state)``."""
    batched = check_key(key) is not None
    algo = static(check_algorithm(algorithm, "algorithm must be an algorithm object; got"))
    if fn is not None:
        compiled = step.lower(algo, static(fn), state, key, None, batched).compile()
        return lambda state, key: compiled(state, key, None)
    X_new, asked = jax.eval_shape(partial(ask, algo, batched=batched), key, state)
    n_obj = jax.eval_shape(partial(population, algo, batched=batched), state)[1].shape[-1]
    F_new = jax.ShapeDtypeStruct(X_new.shape[:-1] + (n_obj,), X_new.dtype)
    ask_c = ask.lower(algo, key, state, batched).compile()
    tell_c = tell.lower(algo, asked, X_new, F_new, batched).compile()
    return (lambda key, state: ask_c(key, state)), (lambda asked, X, F: tell_c(asked, X, F))
