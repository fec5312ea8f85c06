"""The finished cells of a study as the analysis groups and summarises them: by terrain,
algorithm, strategy and seed, their last-generation numbers, when a history first reaches a
level and what it cost to get there, its value at a budget, and the failure penalty they were
computed with (the cells themselves: trgo_jax.study.core.cell).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from trgo_jax.study.core.cell import Cell


def groups(cells: Sequence[Cell]) -> dict[tuple[str, str], dict[str, dict[int, Cell]]]:
    """(terrain, algorithm) -> strategy -> seed -> cell, every level in sorted order."""
    out: dict = {}
    for c in sorted(cells, key=lambda c: (c.terrain, c.algorithm, c.strategy, c.seed)):
        out.setdefault((c.terrain, c.algorithm), {}).setdefault(c.strategy, {})[c.seed] = c
    return out


def first_reach(history: dict, key: str, level: float, *, sense: str = "min") -> int | None:
    """Index of the first generation whose ``history[key]`` is at or below ``level`` ("min") or
    at or above it ("max"); None if no generation of the run gets there."""
    v = np.asarray(history[key], np.float64)
    hit = np.flatnonzero(v <= level if sense == "min" else v >= level)
    return int(hit[0]) if hit.size else None


def cost_at(history: dict, g: int | None) -> tuple[float, float, float]:
    """(generation, cumulative evaluations, cumulative wall seconds) at generation index ``g``,
    the initial population charged; infinite where ``g`` is None (never reached)."""
    if g is None:
        return math.inf, math.inf, math.inf
    return float(history["gen"][g]), float(history["evals"][g]), float(history["wall_s"][g])


def value_at_evals(history: dict, key: str, budget: float) -> float:
    """history[key] at the last generation whose cumulative evaluations are <= budget (NaN if
    even the initial population cost more)."""
    ok = np.flatnonzero(np.asarray(history["evals"]) <= budget)
    return float(np.asarray(history[key])[ok[-1]]) if ok.size else math.nan


def final_stats(cell: Cell, penalty: float | None = None) -> dict:
    """Last-generation numbers of one cell."""
    h = cell.history
    F = np.asarray(cell.F, np.float64)
    ok = ~(np.asarray(cell.pop["fell"], bool) | np.asarray(cell.pop["reversed"], bool))
    if penalty is not None:
        ok &= F[:, 0] < penalty
    wv = np.asarray(cell.pop["wv"], np.float64)
    return {
        "generations": int(h["gen"][-1]),
        "evals": int(h["evals"][-1]),
        "wall_s": float(h["wall_s"][-1]),
        "init_evals": int(cell.init_evals),
        "init_wall_s": float(cell.init_wall_s),
        "f1_mean": float(h["f1_mean"][-1]),
        "f2_mean": float(h["f2_mean"][-1]),
        "hv": float(h["hv"][-1]),
        "success_rate": float(h["success_rate"][-1]),
        "walking_fraction": float(ok.mean()),
        "f1_mean_walking": float(F[ok, 0].mean()) if ok.any() else math.nan,
        "f2_mean_walking": float(F[ok, 1].mean()) if ok.any() else math.nan,
        "best_wv": float(np.nanmax(wv)) if np.isfinite(wv).any() else math.nan,
    }


def penalty_of(results: Sequence[Cell]) -> float:
    """The failure penalty the results were computed with (recorded in every cell); the
    evaluator's default for results that do not record it (and for none). Results with different
    penalties cannot be summarised together."""
    values = {r.penalty for r in results}
    if None in values or not values:  # older cells: the default of trgo_jax.objectives, which imports JAX
        from trgo_jax.objectives import DEFAULT_PENALTY

        values = {DEFAULT_PENALTY if v is None else v for v in values} or {DEFAULT_PENALTY}
    values = {float(v) for v in values}
    if len(values) > 1:
        raise ValueError(f"the results were computed with different failure penalties {sorted(values)}; "
                         "report them separately")
    return values.pop()
