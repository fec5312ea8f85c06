"""A whole optimisation run in one call: pymoo's `minimize(problem, algorithm, termination)`,
functional, with explicit keys.

    res = minimize(problems.zdt1(), "nsga2", key=jax.random.key(0), generations=100,
                   pop_size=100, ref_point=(1.1, 1.1))
    res.X, res.F                  # final population, (N, D) and (N, M)
    res.history["hv"]             # (G,) hypervolume after each generation

What it runs on depends on what it is given:
- a pure JAX function `X (n, D) -> F (n, M)` (or `-> (F, metrics)`), such as a
  `trgo_jax.problems` problem: each generation is one compiled `driver.generation` step
  (ask -> evaluate -> tell), dispatched asynchronously from a host loop;
- a host evaluator `X -> (F, metrics)` on numpy arrays, such as `trgo_jax.sim.make_evaluator`'s:
  compiled ask and tell around one host call per generation.
The compiled pieces, and `compile_generation` for a caller with its own loop, are
`trgo_jax.moea.compiled`'s.
`evaluation="auto"` tells them apart by tracing the function once on abstract shapes (no data):
a function that raises there (it converts its input to numpy, branches on values, checks its
type) is a host evaluator. Pass `evaluation="host"` for one that must never see a tracer.

The generation loop is on the host, not a `lax.scan`, so that callbacks and early stopping cost
nothing extra and every path computes the same numbers: XLA compiles an objective inside a scan
body with different rounding (ZDT1 by up to 1e-6), which changes selections within a few
generations. For a whole run as one vmappable program use `driver.run`.

Keys: the initial population and `init` use `fold_in(key, 0)`; generation g (1, 2, ...) asks with
`fold_in(key, g)`, g counted from the state's `generation`. So the same key gives the same run
with or without callbacks, on the jitted and host paths (for an evaluator that returns the same
numbers), and a run continued from its state (`state=`) is the uninterrupted run.
A batch of keys (shape (S,)) runs S seeds at once: every array gains a leading S axis, and a
host evaluator sees all S x N rows in one call.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from functools import partial
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from trgo_jax.moea import compiled, registry
from trgo_jax.moea.base import check_algorithm
from trgo_jax.moea.callbacks import GenerationInfo, call_callbacks, check_callbacks
from trgo_jax.moea.operators import non_dominated_mask

__all__ = ["minimize", "MinimizeResult", "GenerationInfo", "EVALUATIONS"]

EVALUATIONS = ("auto", "jit", "host")
DEFAULT_POP_SIZE = 100


@dataclasses.dataclass(frozen=True)
class MinimizeResult:
    """The end of a run (with a leading S axis for a batch of keys).

    X (N, D), F (N, M): the final population (`algorithm.population(state)`); state: the
    algorithm state, to continue with `minimize(..., state=res.state)`; history: per generation
    of this call, `generation` (G,) and `n_evals` (G,) and, per seed, `f_min` and `f_mean`
    (G, M) of the population and `hv` (G,) when a reference point was given; generations: tells
    in total; n_evals: evaluations per seed; stopped: whether a callback ended the run early.
    """

    X: jax.Array
    F: jax.Array
    state: Any
    algorithm: Any
    history: dict[str, np.ndarray]
    generations: int
    n_evals: int
    stopped: bool

    def non_dominated(self):
        """(X, F) of the distinct non-dominated members of the final population, as numpy; a
        list of such pairs for a batch of keys."""
        X, F = np.asarray(self.X), np.asarray(self.F)
        if X.ndim == 3:
            return [_front(x, f) for x, f in zip(X, F)]
        return _front(X, F)


def _front(X, F):
    keep = np.asarray(non_dominated_mask(jnp.asarray(F)))
    _, first = np.unique(np.concatenate([X, F], 1)[keep], axis=0, return_index=True)
    idx = np.flatnonzero(keep)[np.sort(first)]
    return X[idx], F[idx]


def minimize(problem_or_evaluator: Callable, algorithm, *, key, generations: int, X0=None, F0=None,
             pop_size: int | None = None, n_var: int | None = None, state=None,
             callbacks: Sequence[Callable] | Callable = (), ref_point=None,
             evaluation: str = "auto") -> MinimizeResult:
    """Minimise `problem_or_evaluator` with `algorithm` for `generations` generations.

    problem_or_evaluator: `X (n, D) -> F (n, M)` or `-> (F, metrics)`, pure JAX or host (see the
    module docstring). algorithm: a registered name (`trgo_jax.moea.names()`, built with its
    defaults; one with a `generations` config field, MOPSO's mutation schedule, gets the run's
    length: to split one run over several calls, pass the object built with the whole length)
    or an algorithm object. key: a JAX PRNG key (`jax.random.key(seed)`), or a batch of S keys for S seeds.
    generations: generations to run in this call (an int >= 1).
    X0: the initial population (N, D) in [0, 1] (or (S, N, D)); default: uniform from the key,
    pop_size rows (default 100) of n_var columns (default: the problem's `n_var` or `n_params`).
    F0: X0's objectives, if already known (then X0 is not evaluated).
    state: an algorithm state to continue from instead (X0, F0 and pop_size must then be None).
    callbacks: functions called on the host after each generation with a `GenerationInfo`; one
    returning True stops the run after that generation.
    ref_point: (M,) reference point for the `hv` history. evaluation: "auto", "jit" or "host".
    """
    batch = compiled.check_key(key)
    batched = batch is not None
    if isinstance(generations, bool) or not isinstance(generations, (int, np.integer)) or generations < 1:
        raise ValueError(f"generations must be a positive int, got {generations!r}")
    generations = int(generations)
    callbacks = check_callbacks(callbacks)
    if evaluation not in EVALUATIONS:
        raise ValueError(f"evaluation must be one of {', '.join(EVALUATIONS)}, got {evaluation!r}")
    if not callable(problem_or_evaluator):
        raise TypeError(f"problem_or_evaluator must be a callable X -> F or X -> (F, metrics), "
                        f"got {problem_or_evaluator!r}")
    fn = compiled.static(problem_or_evaluator)
    g0, n0 = _counters(state, batch, X0=X0, F0=F0, pop_size=pop_size)
    algo = compiled.static(_algorithm(algorithm, g0 + generations))
    mode = None
    if state is None:
        X0 = _initial_population(problem_or_evaluator, key, batch, X0, pop_size, n_var)
        mode = _evaluation_mode(fn, X0, evaluation)
        if F0 is None:
            F0, _ = compiled.evaluate_jit(fn, X0, batched) if mode == "jit" else compiled.evaluate_host(fn, X0)
        F0 = jnp.asarray(F0)
        if F0.ndim != X0.ndim or F0.shape[:-1] != X0.shape[:-1]:
            raise ValueError(f"F0 must have one row per row of X0 {X0.shape}, got shape {F0.shape}")
        state = compiled.init(algo, _split(key, batched, 1), X0, F0.astype(X0.dtype), batched)
        g0, n0 = 0, X0.shape[-2]
    X_new = jax.eval_shape(partial(compiled.ask, algo, batched=batched), _fold(key, g0 + 1, batched), state)[0]
    n_new = X_new.shape[-2]  # offspring per generation (shapes are fixed)
    mode = mode or _evaluation_mode(fn, X_new, evaluation)
    ref = _reference(ref_point, algo, state, batched)

    hist, stopped, n_evals, done = [], False, n0, 0
    for g in range(g0 + 1, g0 + generations + 1):
        k = _fold(key, g, batched)
        if mode == "jit":  # dispatched asynchronously: nothing waits for it without callbacks
            state, (stats, X_new, F_new, metrics) = compiled.step(algo, fn, state, k, ref, batched)
        else:
            X_new, asked = compiled.ask(algo, k, state, batched)
            F_new, metrics = compiled.evaluate_host(fn, X_new)
            F_new = jnp.asarray(F_new, X_new.dtype)
            state = compiled.tell(algo, asked, X_new, F_new, batched)
            stats = compiled.stats(algo, state, ref, batched)
        n_evals, done = n_evals + n_new, done + 1
        hist.append(stats)
        if callbacks:
            X, F = compiled.population(algo, state, batched)
            info = GenerationInfo(g, n_evals, X, F, state, X_new, F_new, metrics, stats)
            stopped = call_callbacks(callbacks, info)
            if stopped:
                break
    hist = {"generation": np.arange(g0 + 1, g0 + done + 1), "n_evals": n0 + n_new * np.arange(1, done + 1),
            **{k: np.stack([np.asarray(h[k]) for h in hist], axis=1 if batched else 0) for k in hist[0]}}
    X, F = compiled.population(algo, state, batched)
    return MinimizeResult(X, F, state, compiled.unwrap(algo), hist, g0 + done, int(n_evals), stopped)


# ---------------------------------------------------------------- argument checks


def _counters(state, batch, **exclusive) -> tuple[int, int]:
    """(generations, evaluations) a state to continue from has done; (0, 0) without one."""
    if state is None:
        return 0, 0
    for name, v in exclusive.items():
        if v is not None:
            raise ValueError(f"{name} must be None when continuing from state=")
    if not hasattr(state, "generation"):
        raise ValueError("state: continuing needs a state with a `generation` field (tells so far)")
    gen = np.asarray(state.generation)
    if gen.shape != (() if batch is None else (batch,)):
        raise ValueError(f"state: its generation counter has shape {gen.shape}; "
                         + ("one key continues one state" if batch is None
                            else f"a batch of {batch} keys continues a batch of {batch} states"))
    return int(gen.max()), (int(np.asarray(state.n_evals).max()) if hasattr(state, "n_evals") else 0)


def _reference(ref_point, algo, state, batched):
    """ref_point as an (M,) float32 array, or None."""
    if ref_point is None:
        return None
    m = jax.eval_shape(partial(compiled.population, algo, batched=batched), state)[1].shape[-1]
    ref = np.asarray(ref_point, np.float32)
    if ref.shape != (m,) or not np.all(np.isfinite(ref)):
        raise ValueError(f"ref_point must be {m} finite numbers (one per objective), got {ref_point!r}")
    return jnp.asarray(ref)


def _algorithm(algorithm, total_generations: int):
    if isinstance(algorithm, str):
        algo = registry.get(algorithm)
        config = getattr(algo, "config", None)
        if dataclasses.is_dataclass(config) and "generations" in {f.name for f in dataclasses.fields(config)}:
            algo = registry.get(algorithm, generations=total_generations)  # MOPSO's mutation schedule
        return algo
    return check_algorithm(algorithm, "algorithm must be a registered name or an algorithm; got")


def _initial_population(problem, key, batch, X0, pop_size, n_var) -> jax.Array:
    """X0 checked, or sampled uniformly in [0, 1]^n from fold_in(key, 0): (N, n) or (S, N, n)."""
    known = n_var if n_var is not None else getattr(problem, "n_var", getattr(problem, "n_params", None))
    if known is not None and (isinstance(known, bool) or not isinstance(known, (int, np.integer)) or known < 1):
        raise ValueError(f"n_var must be a positive int, got {known!r}")
    if pop_size is not None and (isinstance(pop_size, bool) or not isinstance(pop_size, (int, np.integer))
                                 or pop_size < 1):
        raise ValueError(f"pop_size must be a positive int, got {pop_size!r}")
    if X0 is not None:
        X0 = jnp.asarray(X0)
        ndims = (2, 3) if batch is not None else (2,)
        if X0.ndim not in ndims or (X0.ndim == 3 and X0.shape[0] != batch):
            want = "(N, D)" + (f" or ({batch}, N, D)" if batch is not None else "")
            raise ValueError(f"X0 must have shape {want}, got {X0.shape}")
        if known is not None and X0.shape[-1] != known:
            raise ValueError(f"X0 has {X0.shape[-1]} columns but the problem has n_var = {known}")
        if pop_size is not None and X0.shape[-2] != pop_size:
            raise ValueError(f"pop_size = {pop_size} but X0 has {X0.shape[-2]} rows; give one or make them agree")
        if not jnp.issubdtype(X0.dtype, jnp.floating):
            X0 = X0.astype(jnp.float32)
        if not bool(jnp.all((X0 >= 0) & (X0 <= 1))):
            raise ValueError("X0 must be finite and lie in the unit box [0, 1]")
        return X0 if batch is None or X0.ndim == 3 else jnp.broadcast_to(X0, (batch,) + X0.shape)
    if known is None:
        raise ValueError("n_var: the number of decision variables is unknown; pass n_var=, X0=, or a "
                         "problem with an n_var (or n_params) attribute")
    shape = (pop_size or DEFAULT_POP_SIZE, int(known))
    k_pop = _split(key, batch is not None, 0)
    if batch is None:
        return jax.random.uniform(k_pop, shape)
    return jax.vmap(lambda k: jax.random.uniform(k, shape))(k_pop)


def _evaluation_mode(fn, X, evaluation: str) -> str:
    if evaluation != "auto":
        return evaluation
    rows = jax.ShapeDtypeStruct((int(np.prod(X.shape[:-1])), X.shape[-1]), X.dtype)
    try:
        jax.eval_shape(fn, rows)
    except Exception:  # a genuine error, not one of tracing, raises again on the host call
        return "host"
    return "jit"


# ---------------------------------------------------------------- keys


def _fold(key, g, batched: bool):
    return jax.vmap(lambda k: jax.random.fold_in(k, g))(key) if batched else jax.random.fold_in(key, g)


def _split(key, batched: bool, which: int):
    """One of the two keys of split(fold_in(key, 0)): 0 samples X0, 1 initialises the algorithm."""
    k = _fold(key, 0, batched)
    return (jax.vmap(jax.random.split)(k)[:, which]) if batched else jax.random.split(k)[which]
