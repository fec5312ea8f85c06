"""What a run costs, in the three accountings of the study analysis, and the comparisons that the
budgets decide before any data (docs/experiments.md).

Accountings (``VIEWS``) of a target cell's cost at a generation, in evaluations (simulations)
and wall seconds:

- ``charged``: the history's cumulative count, which includes every simulation of the initial
  population (random samples, POP_S re-evaluated, Tr-GIGP's target samples and inner solver);
- ``uncharged``: the same less the initial population's (``init_evals``, ``init_wall_s``): the
  evolution alone, the paper's view;
- ``source_share``: charged, plus the cell's share of the source run whose POP_S it starts from:
  the source run's final evaluations (and seconds) divided by the number of target cells of the
  analysis that use that source run (same seed and source algorithm, every strategy but
  Random). Random uses no source run and gets nothing added. The shares of one source run sum
  to its cost, so a study's total is charged exactly once.

A run can cost no less than its generation 0: its floor is ``init_evals`` charged, 0
uncharged, ``init_evals`` + its share with the source's share.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from trgo_jax.study.core.cell import Cell

__all__ = ["VIEWS", "uses_source", "source_shares", "cost_offset", "floor", "budget_decided"]

VIEWS = ("charged", "uncharged", "source_share")


def uses_source(strategy: str) -> bool:
    """Whether a strategy's initial population is built from the source population: every
    strategy but Random (as `trgo_jax.study.core.grid.needs_source`)."""
    return strategy != "random"


def source_shares(cells: Sequence[Cell], sources: Sequence[Cell],
                  source_algorithm: Callable[[str], str] | None = None) -> dict[tuple, tuple[float, float]]:
    """Cell id -> (evaluations, wall seconds) of the source run's share, for each target cell
    that uses a source run (`uses_source`).

    sources: source runs as `cell.load_cells(root, "source")` gives them (``algorithm``,
    ``seed``, ``history`` with cumulative ``evals`` and ``wall_s``); source_algorithm: the
    algorithm whose source run a target algorithm's cells start from (the config's
    ``source_algorithm``; default: the same algorithm). A cell whose source run is not among
    `sources` gets (NaN, NaN): its share is unknown.
    """
    src_of = source_algorithm or (lambda a: a)
    cost = {(s.algorithm, s.seed): (float(s.history["evals"][-1]), float(s.history["wall_s"][-1]))
            for s in sources}
    users = [c for c in cells if uses_source(c.strategy)]
    count = Counter((src_of(c.algorithm), c.seed) for c in users)
    out = {}
    for c in users:
        k = (src_of(c.algorithm), c.seed)
        ev, wall = cost.get(k, (math.nan, math.nan))
        out[c.id] = (ev / count[k], wall / count[k])
    return out


def cost_offset(cell: Cell, view: str, shares: Mapping | None = None) -> tuple[float, float]:
    """(evaluations, wall seconds) to add to a cell's charged history in `view` (``VIEWS``)."""
    if view == "charged":
        return 0.0, 0.0
    if view == "uncharged":
        return -float(cell.init_evals), -float(cell.init_wall_s)
    if view == "source_share":
        if shares is None:
            raise ValueError("view 'source_share' needs shares: source_shares(cells, sources)")
        if not uses_source(cell.strategy):
            return 0.0, 0.0
        return shares.get(cell.id, (math.nan, math.nan))
    raise ValueError(f"view must be one of {VIEWS}, got {view!r}")


def floor(cells: Sequence[Cell], view: str, shares: Mapping | None = None) -> float:
    """The least evaluations any of these runs can cost in `view`: the smallest over them of
    their generation 0 (``init_evals`` plus `cost_offset`)."""
    return min(float(c.init_evals) + cost_offset(c, view, shares)[0] for c in cells)


def _fmt(v: float) -> str:
    return "∞" if math.isinf(v) else f"{v:,.0f}"


def budget_decided(a, b, *, floors: tuple[float, float],
                   names: tuple[str, str] = ("strategy", "reference")) -> str | None:
    """Whether the budgets decide a cost comparison before any data: one side's floor (the least
    it can cost) exceeds every cost the other side observed.

    a, b: (S,) per-seed costs (inf: never reached); floors: their floors (`floor`); names: theirs.
    The other side's maximum is inf where any of its seeds is censored (then nothing is decided)
    and unknown where any is NaN. Returns None, or the reason, e.g. "platdata >= 525 > random
    max 300": then every seed of a costs more than every seed of b whatever the runs did, A12 =
    1 and the smallest p are certain, and the row is shown without a p-value and kept out of
    the Holm family.
    """
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    (floor_a, floor_b), (name_a, name_b) = floors, names
    if a.size == 0 or b.size == 0:
        return None
    max_a, max_b = float(np.max(a)), float(np.max(b))  # NaN if any is NaN, inf if any is inf
    if floor_a > max_b:
        return f"{name_a} >= {_fmt(floor_a)} > {name_b} max {_fmt(max_b)}"
    if floor_b > max_a:
        return f"{name_b} >= {_fmt(floor_b)} > {name_a} max {_fmt(max_a)}"
    return None
