"""What a unit records while it runs: the per-generation history of each seed and the metrics of
the population's rows (the finished cell's files: trgo_jax.study.core.cell)."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from trgo_jax.moea import hypervolume
from trgo_jax.objectives import BOOL_METRICS
from trgo_jax.pareto import first_front
from trgo_jax.study.core.cell import METRIC_KEYS


def metrics_np(metrics: dict, n: int) -> dict[str, np.ndarray]:
    """The ``METRIC_KEYS`` of an evaluation as (n,) numpy arrays (NaN where the evaluator has none)."""
    out = {}
    for k in METRIC_KEYS:
        v = np.asarray(metrics[k]).reshape(n) if k in metrics else np.full(n, np.nan)
        out[k] = v.astype(bool) if k in BOOL_METRICS else v.astype(np.float64)
    return out


def lookup_rows(pop_X: np.ndarray, pool_X: np.ndarray, pool_m: dict) -> dict:
    """Metrics of population rows, found by exact row equality in the pool they were chosen
    from (the previous population and the offspring): selection copies rows bit for bit."""
    index = {row.tobytes(): i for i, row in enumerate(pool_X)}
    idx = np.array([index.get(row.tobytes(), -1) for row in pop_X], dtype=np.int64)
    out = {}
    for k, v in pool_m.items():
        picked = v[np.maximum(idx, 0)].copy()
        if (idx < 0).any():
            picked[idx < 0] = False if picked.dtype == bool else np.nan
        out[k] = picked
    return out


def population_view(alg):
    """state -> (X, F, valid): the population the framework reads, with a validity mask.

    MOPSO's population is its repository, whose unused slots repeat the valid members (slot i
    holds valid member i mod n_valid, so the first n_valid rows are the members); statistics
    are taken over valid rows only. Other algorithms: every row is valid.
    """

    def view(state):
        X, F = alg.population(state)
        if hasattr(alg, "archive"):
            n_valid = jnp.maximum(jnp.sum(alg.archive(state)[2]), 1)
            return X, F, jnp.arange(X.shape[0]) < n_valid
        return X, F, jnp.ones(X.shape[0], bool)

    return view


def record(h: dict, gen: int, *, evals: int, wall: float, F: np.ndarray, valid: np.ndarray, metrics: dict,
           offspring_success: np.ndarray, ref) -> None:
    """Append generation ``gen``'s statistics to history ``h`` (HISTORY_KEYS -> list), over the
    valid rows of the population: ``F (N, 2)``, ``valid (N,)``, ``metrics``: METRIC_KEYS -> (N,);
    ``evals`` and ``wall`` (s) cumulative; ``ref``: the hypervolume's reference point."""
    F_all = np.asarray(F, np.float64)
    F = F_all[valid]
    pm = {k: v[valid] for k, v in metrics.items()}
    h["gen"].append(gen)
    h["evals"].append(int(evals))
    h["wall_s"].append(float(wall))
    h["f1_mean"].append(float(F[:, 0].mean()))
    h["f2_mean"].append(float(F[:, 1].mean()))
    h["f1_min"].append(float(F[:, 0].min()))
    h["f2_min"].append(float(F[:, 1].min()))
    h["hv"].append(float(hypervolume(F, np.asarray(ref))))
    h["success_rate"].append(float(np.mean(pm["success"])))
    h["offspring_success_rate"].append(float(np.mean(offspring_success)))
    h["front_size"].append(int(np.sum(first_front(F))))
    walking = ~(np.asarray(pm["fell"], bool) | np.asarray(pm["reversed"], bool)) & np.all(np.isfinite(F), axis=1)
    h["f1_mean_walking"].append(float(F[walking, 0].mean()) if walking.any() else float("nan"))
    h["f2_mean_walking"].append(float(F[walking, 1].mean()) if walking.any() else float("nan"))
    h["walking_fraction"].append(float(walking.mean()))
    # float32: the objectives come from float32 populations, so nothing is lost
    h["F"].append(np.where(valid[:, None], F_all, np.nan).astype(np.float32))
