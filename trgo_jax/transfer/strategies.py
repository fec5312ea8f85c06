"""Initial-population strategies on the target terrain (paper Section III.D; docs/transfer.md).

One registry, ``REGISTRY``: name -> ``Strategy(base, fixed, about)``. ``base`` is the builder
(``random``, ``platdata``, ``mutation``, ``best_of_k`` in ``baselines.py``; ``trgo`` here),
``fixed`` the transfer settings the strategy always runs with, which win over the caller's (the
named Tr-GO ablations), ``about`` one line for reports. ``STRATEGIES`` lists the names, the
paper's three first.

Every strategy returns exactly ``n`` evaluated individuals in the unit box, with every target
simulation it spent counted (``InitialPopulation.n_evals``, per stage in ``breakdown``) and the
wall time of the whole strategy measured. ``simulation_budget`` gives those counts without
running anything; they are exact (the fill of ``trgo`` does not depend on the data, see
``_budget``).

``trgo`` (Tr-GIGP, paper Algorithm 3): ``n_target_samples`` random target samples (default
``n - m``) evaluated, outliers dropped, the latent map (TCA, or the identity) fitted, one
transferred gait per ``POP_S`` member found by the inner solver (its simulations count). The
population is the ``m`` transferred gaits plus the best distinct evaluated target samples by
(non-dominated rank, crowding distance), outliers included (with their penalty objectives) only if
needed; if that still leaves fewer than ``n`` distinct gaits (``nearest`` picks its gaits among the
samples, and keeps one copy of a sample chosen for several source points), fresh random samples
fill the rest (counted). With the defaults ``trgo`` differs from ``platdata`` only in what it puts
in place of ``POP_S``.

``POP_S`` = the best ``min(n_source, n)`` source gaits by non-dominated sorting (``m`` of them).
"""

from __future__ import annotations

import dataclasses
import time
from types import MappingProxyType
from typing import Any, Mapping, NamedTuple

import jax
import numpy as np

from . import baselines
from .evaluation import take
from .gigp import GIGPConfig, tr_gigp
from .population import Assembly, InitialPopulation, best_by_nds, default_sample_fn, pop_s, sample


class Strategy(NamedTuple):
    """``base``: the builder (``BASES``). ``fixed``: transfer settings (keyword arguments of
    ``initial_population``) that win over the caller's; ``n_target_per_source`` sets
    ``n_target_samples`` to that multiple of ``m``. ``about``: one line for reports."""

    base: str
    fixed: Mapping[str, Any]
    about: str


BASES = ("random", "platdata", "mutation", "best_of_k", "trgo")
# 2 generations of 4 plus the evaluated warm start: 9 simulations per source point, 1000 in all at
# the defaults (n = 200, m = 100), 5x random's 200 against trgo's 8100 with es 8 x 10
LEAN_ES = MappingProxyType({"population_size": 4, "generations": 2, "evaluate_start": True})
# nearest picks among evaluated samples: with only n - m of them it is a reordering of random
NEAREST_SAMPLES_PER_SOURCE = 10


def _strategy(base: str, about: str, **fixed) -> Strategy:
    return Strategy(base, MappingProxyType(fixed), about)


REGISTRY: Mapping[str, Strategy] = MappingProxyType({
    "random": _strategy("random", "n random target samples"),
    "platdata": _strategy("platdata", "POP_S re-evaluated on the target plus n - m random samples (PlatData)"),
    "trgo": _strategy("trgo", "Tr-GIGP with the given transfer settings (paper Algorithm 3)"),
    "mutation": _strategy("mutation", "POP_S re-evaluated plus n - m polynomial mutants of its members"),
    "best_of_k": _strategy("best_of_k", "best n of k random target samples by non-dominated sorting "
                           "(k = budget, default trgo's simulations)"),
    "trgo_lean": _strategy("trgo", "Tr-GIGP, es at a lean budget: warm start + 2 generations of 4 per source point",
                           solver="es", solver_options=LEAN_ES),
    "trgo_surrogate": _strategy("trgo", "Tr-GIGP, surrogate inner solver (one simulation per source point)",
                                solver="surrogate"),
    "trgo_nearest": _strategy("trgo", f"Tr-GIGP, nearest evaluated sample among {NEAREST_SAMPLES_PER_SOURCE} x m "
                              "target samples", solver="nearest", n_target_per_source=NEAREST_SAMPLES_PER_SOURCE),
    "trgo_identity": _strategy("trgo", "Tr-GIGP with the identity map instead of TCA (plain objective matching)",
                               map="identity"),
})
STRATEGIES = tuple(REGISTRY)

_G = GIGPConfig()
# initial_population's transfer settings and their defaults (Tr-GIGP's from GIGPConfig)
TRANSFER_DEFAULTS = MappingProxyType({"n_target_samples": None, "solver": _G.solver, "solver_options": None,
                                      "dim": _G.dim, "mu": _G.mu, "gamma": _G.gamma, "scale": _G.scale,
                                      "map": _G.map, "budget": None})


def resolve_strategy(strategy: str, m: int, **transfer) -> tuple[str, dict]:
    """``(base, settings)``: the builder of ``strategy`` and every transfer setting it runs with,
    for a ``POP_S`` of ``m``. The caller's ``transfer`` (keyword arguments of
    ``initial_population``; defaults ``TRANSFER_DEFAULTS``) is overridden by the strategy's fixed
    settings. A variant that fixes another inner solver than the caller's drops the caller's
    ``solver_options`` (they configure that other solver); with the same solver the variant's
    options win key by key and the caller's others pass through."""
    if strategy not in REGISTRY:
        raise ValueError(f"unknown strategy {strategy!r}; allowed: {', '.join(STRATEGIES)}")
    unknown = sorted(set(transfer) - set(TRANSFER_DEFAULTS))
    if unknown:
        raise TypeError(f"unknown transfer settings {unknown}; allowed: {', '.join(TRANSFER_DEFAULTS)}")
    spec = REGISTRY[strategy]
    out = {**TRANSFER_DEFAULTS, **transfer}
    fixed = dict(spec.fixed)
    per_source = fixed.pop("n_target_per_source", None)
    if per_source is not None:
        out["n_target_samples"] = per_source * m
    if fixed.get("solver", out["solver"]) != out["solver"]:
        out["solver_options"] = None
    options = fixed.pop("solver_options", None)
    out.update(fixed)
    if options is not None:
        out["solver_options"] = {**(out["solver_options"] or {}), **options}
    return spec.base, out


def _gigp_settings(s: dict) -> dict:
    return {f.name: s[f.name] for f in dataclasses.fields(GIGPConfig)}


def _n_target(s: dict, n: int, m: int) -> int:
    n_t = n - m if s["n_target_samples"] is None else s["n_target_samples"]
    if isinstance(n_t, bool) or not (isinstance(n_t, (int, np.integer)) and n_t >= 1):
        raise ValueError(
            f"trgo needs at least one target sample: n_target_samples = {n_t!r} (default n - m = {n} - {m})"
        )
    return int(n_t)


def _budget(base: str, n: int, m: int, s: dict) -> dict[str, int]:
    """Simulations per stage of builder ``base`` with settings ``s``, exact. ``trgo``'s fill is
    ``n - u - min(n - u, free samples)`` for ``u`` transferred gaits kept: with ``es`` and
    ``surrogate`` u = m and all ``n_t`` samples are free, so ``max(0, n - m - n_t)``; with
    ``nearest`` u = the distinct picked samples and ``n_t - u`` are free, so ``max(0, n - n_t)``
    whatever u is."""
    if base == "random":
        return {"target_samples": n}
    if base == "platdata":
        return {"source_reeval": m, "target_samples": n - m}
    if base == "mutation":
        return {"source_reeval": m, "mutants": n - m}
    if base == "best_of_k":
        k = s["budget"]
        if k is None:
            return {"target_samples": sum(_budget("trgo", n, m, s).values())}
        if isinstance(k, bool) or not (isinstance(k, (int, np.integer)) and k >= n):
            raise ValueError(f"best_of_k needs an integer budget >= n = {n}, got {k!r}")
        return {"target_samples": int(k)}
    cfg, n_t = GIGPConfig(**_gigp_settings(s)), _n_target(s, n, m)
    per_point = cfg.solver_config.budget if cfg.solver == "es" else int(cfg.solver == "surrogate")
    inner = m * per_point
    fill = max(0, n - n_t - (0 if cfg.solver == "nearest" else m))
    return {"target_samples": n_t, "inner": inner, "fill": fill}


def simulation_budget(strategy: str, n: int, n_source: int = 100, **transfer) -> dict[str, int]:
    """Target simulations per stage that ``initial_population(strategy, ..., n, n_source=n_source,
    **transfer)`` spends, computed without simulating, for a source population of at least
    ``n_source`` gaits (``POP_S`` of ``m = min(n_source, n)``). At the defaults (n = 200, m = 100):
    random, platdata, mutation, trgo_surrogate 200; trgo_lean 1000; trgo_nearest 1000; trgo,
    trgo_identity and best_of_k 8100."""
    m = min(n_source, n)
    base, s = resolve_strategy(strategy, m, **transfer)
    return _budget(base, n, m, s)


def _trgo(asm: Assembly, keys, n: int, Xs, Fs, sample_fn, s: dict) -> dict:
    k_sample, k_fill, k_inner = keys
    n_t, D = _n_target(s, n, len(Xs)), Xs.shape[1]
    Xt = sample(sample_fn, k_sample, n_t, D)
    res = tr_gigp(k_inner, asm.ev, Xs, Fs, Xt, **_gigp_settings(s))
    asm.charge("target_samples", res.n_evals - res.n_inner_evals)
    asm.charge("inner", res.n_inner_evals)
    X, F, metrics = res.X, res.F, res.metrics
    # fill with the best evaluated target samples that are not already in the population
    free = np.ones(n_t, bool)
    if res.sample_index is not None:
        # nearest repeats a sample when there are fewer non-outliers than source points: keep one
        first = np.sort(np.unique(res.sample_index, return_index=True)[1])
        X, F, metrics = X[first], F[first], take(metrics, first)
        free[res.sample_index] = False
    asm.add(X, F, metrics)
    n_more = min(n - len(X), int(free.sum()))
    if n_more > 0:
        pick = best_by_nds(res.F_target, n_more, valid=free)
        asm.add(res.X_target[pick], res.F_target[pick], take(res.metrics_target, pick))
    if n > asm.n_rows:
        asm.simulate("fill", sample(sample_fn, k_fill, n - asm.n_rows, D))
    return {"gigp": res}


def initial_population(
    strategy: str,
    key: jax.Array,
    evaluate,
    n: int,
    *,
    X_source=None,
    F_source=None,
    n_source: int = 100,
    sample_fn=None,
    n_target_samples: int | None = None,
    solver: str = _G.solver,
    solver_options: dict | None = None,
    dim: int = _G.dim,
    mu: float = _G.mu,
    gamma: float = _G.gamma,
    scale: str = _G.scale,
    map: str = _G.map,
    budget: int | None = None,
) -> InitialPopulation:
    """Initial population of ``n`` individuals on the target evaluated by ``evaluate``.

    Args:
      strategy: a name in ``STRATEGIES`` (see ``REGISTRY`` and the module docstring).
      key: PRNG key for sampling, mutation and the inner solver.
      evaluate: target evaluator ``X: (N, D) -> (F: (N, k), metrics)`` with ``fell``/``reversed``.
      n: population size (paper: 200).
      X_source, F_source: the final source population ``(M, D)`` and its source objectives
        ``(M, k)``; ``POP_S`` is its best ``n_source`` (paper: 100) by non-dominated sorting.
        Needed by every strategy but ``random`` and ``best_of_k`` (which uses only ``len(X_source)``,
        when given, for the size of ``POP_S`` in trgo's budget).
      sample_fn: ``(key, count) -> (count, D)`` in the unit box; default the ``sample`` of
        ``evaluate.robot`` (a :class:`trgo_jax.robots.Robot`), or the hexapod's.
      n_target_samples: Tr-GO's random target samples; default ``n - m``.
      solver, solver_options, dim, mu, gamma, scale, map: Tr-GO's settings, a ``GIGPConfig``.
      budget: ``best_of_k``'s k (>= n); default the simulations ``trgo`` spends with the same
        settings (``simulation_budget("trgo", ...)``).

    A named variant's fixed settings win over these (``resolve_strategy``).
    """
    if not (isinstance(n, (int, np.integer)) and n >= 1):
        raise ValueError(f"n must be a positive integer, got {n!r}")
    if strategy not in REGISTRY:
        raise ValueError(f"unknown strategy {strategy!r}; allowed: {', '.join(STRATEGIES)}")
    transfer = dict(n_target_samples=n_target_samples, solver=solver, solver_options=solver_options, dim=dim,
                    mu=mu, gamma=gamma, scale=scale, map=map, budget=budget)
    sample_fn = default_sample_fn(evaluate) if sample_fn is None else sample_fn
    t0 = time.perf_counter()
    keys = jax.random.split(key, 3)  # sample, fill, inner
    Xs = Fs = None
    if REGISTRY[strategy].base in ("random", "best_of_k"):
        m = min(n_source, n) if X_source is None else min(n_source, n, len(X_source))
    else:
        Xs, Fs = pop_s(strategy, X_source, F_source, n_source, n)
        m = len(Xs)
    base, s = resolve_strategy(strategy, m, **transfer)
    stages = _budget(base, n, m, s)
    asm = Assembly(evaluate, None if Fs is None else Fs.shape[1], tuple(stages), t0)
    info = {}
    if base == "random":
        baselines.random_samples(asm, keys[0], n, sample_fn)
    elif base == "platdata":
        baselines.platdata(asm, keys[0], n, Xs, sample_fn)
    elif base == "mutation":
        baselines.mutation(asm, keys[0], n, Xs)
    elif base == "best_of_k":
        D = None if X_source is None else np.shape(X_source)[1]
        baselines.best_of_k(asm, keys[0], n, stages["target_samples"], sample_fn, D)
    else:
        info = _trgo(asm, keys, n, Xs, Fs, sample_fn, s)
    return asm.result(info)
