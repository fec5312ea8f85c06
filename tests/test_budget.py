"""Accountings of a run's cost and the comparisons the budgets decide (trgo_jax.study.analyse.budget)."""

import math

import numpy as np
import pytest

from trgo_jax.study.analyse import budget
from trgo_jax.study.core.cell import Cell


def _cell(strategy, seed, algorithm="nsga2", init=525):
    return Cell(terrain="E1", algorithm=algorithm, strategy=strategy, seed=seed, init_evals=init, init_wall_s=5.0)


def test_budget_decided_in_both_directions_and_not_when_censored():
    assert budget.budget_decided([525, 600], [250, 300], floors=(525, 50), names=("platdata", "random")) == \
        "platdata >= 525 > random max 300"
    assert budget.budget_decided([250, 300], [525, 600], floors=(50, 525), names=("random", "trgo")) == \
        "trgo >= 525 > random max 300"
    assert budget.budget_decided([525, 600], [250, math.inf], floors=(525, 50)) is None  # a censored seed
    assert budget.budget_decided([525, 600], [250, 525], floors=(525, 50)) is None  # not strictly above
    assert budget.budget_decided([525], [math.nan], floors=(525, 50)) is None  # unknown maximum
    assert budget.budget_decided([], [1.0], floors=(525, 0)) is None


def test_source_shares_split_each_source_run_over_its_users():
    cells = [_cell(s, k, a) for s in ("random", "platdata", "trgo") for k in (0, 1) for a in ("nsga2", "mopso")]
    src = [Cell(phase="source", terrain="E0", algorithm="nsga2", strategy="random", seed=k,
                history=dict(evals=np.array([200.0, 1200.0 + k]), wall_s=np.array([1.0, 40.0]))) for k in (0, 1)]
    # both target algorithms start from NSGA-II's source run: 4 users a seed
    shares = budget.source_shares(cells, src, source_algorithm=lambda a: "nsga2")
    assert len(shares) == 8 and shares["E1__mopso__trgo__s1"] == (1201.0 / 4, 10.0)
    assert sum(v[0] for k, v in shares.items() if k.endswith("__s0")) == pytest.approx(1200.0)  # charged once
    # each algorithm its own source: MOPSO's is missing, its share unknown
    own = budget.source_shares(cells, src)
    assert own["E1__nsga2__platdata__s0"] == (600.0, 20.0)
    assert all(math.isnan(v[0]) for k, v in own.items() if "__mopso__" in k)


def test_cost_offsets_and_floors():
    t, r = _cell("trgo", 0), _cell("random", 0, init=50)
    shares = {t.id: (160.0, 2.0)}
    assert budget.cost_offset(t, "charged") == (0.0, 0.0)
    assert budget.cost_offset(t, "uncharged") == (-525.0, -5.0)
    assert budget.cost_offset(t, "source_share", shares) == (160.0, 2.0)
    assert budget.cost_offset(r, "source_share", shares) == (0.0, 0.0)  # Random uses no source run
    assert budget.floor([t, _cell("trgo", 1, init=500)], "charged") == 500
    assert budget.floor([t], "uncharged") == 0
    assert budget.floor([t], "source_share", shares) == 685
    with pytest.raises(ValueError, match="view must be one of"):
        budget.cost_offset(t, "free")
    with pytest.raises(ValueError, match="needs shares"):
        budget.cost_offset(t, "source_share")
