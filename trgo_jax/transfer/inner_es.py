"""The ``es`` inner solver of Tr-GIGP (:mod:`trgo_jax.transfer.inner`): one evosax strategy per
source point (default Sep-CMA-ES), vmapped over all points and warm-started at the source gait
``p_i``; candidates are clipped to the box (and told clipped). Budget per point:
``population_size * generations`` simulations, plus one when ``evaluate_start`` (the warm start
``p_i`` itself is evaluated and competes as a candidate, so that a short search never returns a
gait worse than its start). With a jittable evaluator (``.jittable`` and ``.fn``) the whole
search is one compiled ``lax.scan``; otherwise each generation is one batched host call covering
every point's candidates. Fallen or reversed candidates get fitness +inf. The answer per point is
its best evaluated candidate (no extra simulation).
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache

import jax
import jax.numpy as jnp
import numpy as np

from .evaluation import CountedEvaluator, OUTLIER_KEYS, outliers
from .tca import LatentMap


@dataclasses.dataclass(frozen=True)
class ESConfig:
    """``es`` inner solver. Simulations per source point: ``budget``."""

    strategy: str = "Sep_CMA_ES"
    population_size: int = 8
    generations: int = 10
    std_init: float = 0.1
    evaluate_start: bool = False

    def __post_init__(self):
        from evosax.algorithms import algorithms

        if self.strategy not in algorithms:
            raise ValueError(f"unknown evosax strategy {self.strategy!r}; allowed: {sorted(algorithms)}")
        if self.population_size < 2 or self.generations < 1:
            raise ValueError(
                f"es needs population_size >= 2 and generations >= 1, got {self.population_size}, {self.generations}"
            )
        if not self.std_init > 0:
            raise ValueError(f"std_init must be > 0, got {self.std_init}")

    @property
    def budget(self) -> int:
        """Simulations per source point: ``population_size * generations (+ 1 warm start)``."""
        return self.population_size * self.generations + int(self.evaluate_start)


def _es_parts(cfg: ESConfig, n_dim: int):
    # the number of generations and the warm start do not change the per-generation programs
    return _es_parts_cached(dataclasses.replace(cfg, generations=1, evaluate_start=False), n_dim)


@lru_cache(maxsize=16)
def _es_parts_cached(cfg: ESConfig, n_dim: int):
    from evosax.algorithms import algorithms

    es = algorithms[cfg.strategy](population_size=cfg.population_size, solution=jnp.zeros(n_dim))
    # one compiled program instead of dozens of eagerly dispatched (each compiled) small ops
    params = jax.jit(lambda: es.default_params)()
    if hasattr(params, "std_init"):
        params = params.replace(std_init=jnp.asarray(cfg.std_init, jnp.float32))
    init = jax.jit(jax.vmap(es.init, in_axes=(0, 0, None)))
    ask = jax.vmap(es.ask, in_axes=(0, 0, None))
    tell = jax.vmap(es.tell, in_axes=(0, 0, 0, 0, None))
    return params, init, ask, tell


def _rank_key(xp, latent, targets, out):
    """Squared latent distance to the target, +1e20 for outliers: the best candidate so far
    prefers non-outliers, then the smaller latent distance. ``xp``: numpy or jax.numpy."""
    g = xp.sum((latent - targets) ** 2, -1)
    return g + xp.where(out, 1e20, 0.0).astype(g.dtype)


def _es_generation(ask, tell, params, key, states, evaluate_latent, targets):
    """One generation for all m points. evaluate_latent: (m*lam, D) -> (latent, F, metrics, out)."""
    m = targets.shape[0]
    ka, kt = jax.random.split(key)
    pop, states = ask(jax.random.split(ka, m), states, params)
    pop = jnp.clip(pop, 0.0, 1.0)
    lam, D = pop.shape[1], pop.shape[2]
    lat, F, metrics, out = evaluate_latent(pop.reshape(m * lam, D))
    out = out.reshape(m, lam)
    rank_key = _rank_key(jnp, lat.reshape(m, lam, -1), targets[:, None, :], out)
    fit_es = jnp.where(out, jnp.inf, rank_key).astype(pop.dtype)
    states, _ = tell(jax.random.split(kt, m), pop, fit_es, states, params)
    j = jnp.argmin(rank_key, 1)
    ii = jnp.arange(m)
    gen_best = (rank_key[ii, j], pop[ii, j], F.reshape(m, lam, -1)[ii, j],
                {k: v.reshape(m, lam)[ii, j] for k, v in metrics.items()})
    return states, gen_best


def _merge_best(best, gen_best):
    better = gen_best[0] < best[0]
    sel = lambda a, b: jnp.where(better.reshape(better.shape + (1,) * (a.ndim - 1)), b, a)
    return jax.tree_util.tree_map(sel, best, gen_best)


@lru_cache(maxsize=16)
def _es_compiled(cfg: ESConfig, n_dim: int, fn):
    params, init, ask, tell = _es_parts(cfg, n_dim)

    @jax.jit
    def run(key, X0, targets, fit):
        m = X0.shape[0]

        def evaluate_latent(X):
            F, metrics = fn(X)
            out = jnp.asarray(metrics["fell"], bool) | jnp.asarray(metrics["reversed"], bool)
            return fit.embed(F), F, metrics, out

        k0, key = jax.random.split(key)
        states = init(jax.random.split(k0, m), X0, params)
        if cfg.evaluate_start:
            lat, F0, met0, out0 = evaluate_latent(X0)
            best = (_rank_key(jnp, lat, targets, out0).astype(targets.dtype), X0, F0, dict(met0))
        else:
            F_s, met_s = jax.eval_shape(fn, X0)
            best = (
                jnp.full((m,), jnp.inf, targets.dtype), X0,
                jnp.zeros(F_s.shape, F_s.dtype),
                {k: jnp.zeros(v.shape, v.dtype) for k, v in met_s.items()},
            )

        def body(carry, k):
            states, best = carry
            states, gen_best = _es_generation(ask, tell, params, k, states, evaluate_latent, targets)
            return (states, _merge_best(best, gen_best)), None

        (_, best), _ = jax.lax.scan(body, (states, best), jax.random.split(key, cfg.generations))
        return best

    return run


def _es_host_parts(cfg: ESConfig, n_dim: int):
    return _es_host_parts_cached(dataclasses.replace(cfg, generations=1, evaluate_start=False), n_dim)


@lru_cache(maxsize=16)
def _es_host_parts_cached(cfg: ESConfig, n_dim: int):
    params, init, ask, tell = _es_parts(cfg, n_dim)

    @jax.jit
    def ask_j(key, states):
        ka, _ = jax.random.split(key)
        m = jax.tree_util.tree_leaves(states)[0].shape[0]
        pop, states = ask(jax.random.split(ka, m), states, params)
        return jnp.clip(pop, 0.0, 1.0), states

    @jax.jit
    def tell_j(key, states, pop, fit_es):
        _, kt = jax.random.split(key)
        states, _ = tell(jax.random.split(kt, pop.shape[0]), pop, fit_es, states, params)
        return states

    return params, init, ask_j, tell_j


def search(cfg: ESConfig, key, fit: LatentMap, targets, X0, evaluator: CountedEvaluator):
    """(X (m, D), F (m, k), metrics of (m,) arrays): each source point's best evaluated
    candidate, from ``m`` searches warm-started at ``X0 (m, D)`` towards ``targets (m, d)``."""
    X0 = np.asarray(X0)
    m, D = X0.shape
    if evaluator.jittable:
        F_s, _ = jax.eval_shape(evaluator.fn, jnp.zeros((1, D), jnp.float32))
        dt = F_s.dtype
        run = _es_compiled(cfg, D, evaluator.fn)
        _, Xb, Fb, metb = run(key, jnp.asarray(X0, dt), jnp.asarray(targets, dt), fit.astype(dt))
        evaluator.add(m * cfg.budget)
        X = np.asarray(Xb, np.float64)
        F, metrics = evaluator.check(Fb, {k: np.asarray(v) for k, v in metb.items()}, m)
    else:
        params, init, ask_j, tell_j = _es_host_parts(cfg, D)
        k0, key = jax.random.split(key)
        states = init(jax.random.split(k0, m), jnp.asarray(X0, jnp.float32), params)
        best_key = np.full(m, np.inf)
        X, F, metrics = X0.astype(np.float64).copy(), None, None
        if cfg.evaluate_start:
            F0, m0 = evaluator(X)
            F, metrics = F0.copy(), {kk: v.copy() for kk, v in m0.items()}  # updated in place below
            best_key = _rank_key(np, np.asarray(fit.transform(F)), targets, outliers(metrics))
        lam = cfg.population_size
        for k in jax.random.split(key, cfg.generations):
            pop, states = ask_j(k, states)
            P = np.asarray(pop, np.float64)
            Fg, mg = evaluator(P.reshape(m * lam, D))
            out = outliers(mg).reshape(m, lam)
            rank_key = _rank_key(np, np.asarray(fit.transform(Fg)).reshape(m, lam, -1), targets[:, None], out)
            states = tell_j(k, states, pop, jnp.asarray(np.where(out, np.inf, rank_key), pop.dtype))
            j = np.argmin(rank_key, 1)
            ii = np.arange(m)
            better = rank_key[ii, j] < best_key
            flat = ii * lam + j
            if F is None:
                F = Fg[flat].copy()
                metrics = {kk: v[flat].copy() for kk, v in mg.items()}
            X[better] = P[ii, j][better]
            F[better] = Fg[flat][better]
            for kk in metrics:
                metrics[kk][better] = mg[kk][flat][better]
            best_key = np.minimum(best_key, rank_key[ii, j])
    for kk in OUTLIER_KEYS:
        metrics[kk] = np.asarray(metrics[kk], bool)
    return X, F, metrics
