"""One strategy against the reference over paired seeds, as every table of the study analysis
reports it (docs/experiments.md), and the words a comparison supports.

- `compare`: the paired Wilcoxon signed-rank test (two-sided, exact for n <= 25), A12 and
  Cliff's delta; for costs and hypervolumes also the equivalence record
  (`trgo_jax.study.analyse.equivalence`) and, for costs, whether the budgets decide the comparison
  (`trgo_jax.study.analyse.budget.budget_decided`: then no p-value);
- `holm_within`: Holm's correction over one table's family, placebo and budget-decided rows
  left out;
- `pairs`: the cells of a strategy and of the reference paired by seed, or the A/A placebo's
  (the reference's seed i against its seed i + 1, `stats.placebo_pairs`, cyclic);
- `verdict`: "faster"/"slower" (costs), "better"/"worse" (hypervolume), "lower"/"higher" (other
  values), "equivalent", "inconclusive" or "decided by budget".
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from trgo_jax.study.analyse.budget import budget_decided
from trgo_jax.study.analyse.equivalence import ALPHA, COST_MARGIN, HV_MARGIN, equivalence, log_ratio
from trgo_jax.study.analyse.stats import a12, cliffs_delta, holm, magnitude, placebo_pairs, wilcoxon_paired

__all__ = ["KINDS", "VERDICTS", "compare", "holm_within", "pairs", "roles", "ratio", "verdict"]

KINDS = (None, "cost", "hv")  # what the compared values are: other, a minimised cost, a normalised hypervolume
VERDICTS = ("faster", "slower", "better", "worse", "lower", "higher", "equivalent", "inconclusive",
            "decided by budget")
_WORDS = {"cost": ("faster", "slower"), "hv": ("worse", "better"), None: ("lower", "higher")}


def compare(a, b, kind: str | None = None, *, floors: tuple[float, float] | None = None,
            names: tuple[str, str] = ("strategy", "reference"), n_boot: int = 2000, seed: int = 0) -> dict:
    """Paired comparison of a strategy's per-seed values a (S,) with the reference's b (S,).

    Always: Wilcoxon ``p`` (two-sided, exact for n <= 25), ``n`` nonzero pairs,
    ``rank_biserial``, ``a12`` and Cliff's ``delta`` with its ``magnitude`` (A12 > 0.5, delta >
    0: a tends to be larger); ``p_holm`` is filled in by the table (`holm_within`).
    kind="cost" (a minimised cost, inf: never reached): ``equivalence`` of the paired log-ratio
    log(a / b) within ±log 1.25, and with ``floors`` = (floor of a, floor of b), the least each
    side can cost, ``budget_decided``: the reason where one floor exceeds the other side's
    maximum, and then ``p`` is NaN. kind="hv" (hypervolumes on a normalised scale):
    ``equivalence`` of the paired difference a - b within ±0.02. Otherwise ``equivalence`` and
    ``budget_decided`` are None. n_boot, seed: the bootstrap interval's.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    w = wilcoxon_paired(a, b)
    d = cliffs_delta(a, b)
    decided = budget_decided(a, b, floors=floors, names=names) if kind == "cost" and floors else None
    eq = None
    if kind == "cost":
        eq = equivalence(log_ratio(a, b), COST_MARGIN, "log-ratio", n_boot=n_boot, seed=seed)
    elif kind == "hv":
        eq = equivalence(a - b, HV_MARGIN, "difference", n_boot=n_boot, seed=seed)
    return dict(a=a, b=b, kind=kind, p=math.nan if decided else w.pvalue, n=w.n, rank_biserial=w.rank_biserial,
                a12=a12(a, b), delta=d, magnitude=magnitude(d), p_holm=math.nan, budget_decided=decided,
                equivalence=eq)


def verdict(test: dict | None, alpha: float = ALPHA) -> str:
    """How a `compare` result may be worded (one of ``VERDICTS``; "n/a" for None).

    In order: "decided by budget" where the budgets decide it; a direction where the
    Holm-adjusted p (the raw p where the row is outside a Holm family, as the placebo) is <=
    alpha, read from the sign of the rank-biserial correlation (a below b: "faster" for a cost,
    "worse" for a hypervolume, "lower" otherwise); "equivalent" only where the TOST gives
    p_tost <= alpha; else "inconclusive". A nonsignificant difference is never "equivalent"
    by itself.
    """
    if test is None:
        return "n/a"
    if test.get("budget_decided"):
        return "decided by budget"
    p = test["p_holm"] if not math.isnan(test["p_holm"]) else test["p"]
    if p <= alpha and test["rank_biserial"] != 0:
        below, above = _WORDS[test.get("kind")]
        return below if test["rank_biserial"] < 0 else above
    eq = test.get("equivalence")
    if eq is not None and eq.p_tost <= alpha:
        return "equivalent"
    return "inconclusive"


def holm_within(rows: list[dict], family: Sequence[str], tests_of: Callable[[dict], list]) -> None:
    """Set ``p_holm`` of the comparisons ``tests_of(row)`` over the non-placebo rows of each
    family (rows with equal values of the keys `family`). Tests without a p-value (decided by
    the budget) are not in the family and keep ``p_holm`` NaN."""
    fams: dict = {}
    for r in rows:
        if not r["placebo"]:
            fams.setdefault(tuple(r[k] for k in family), []).extend(
                t for t in tests_of(r) if t is not None and not math.isnan(t["p"]))
    for tests in fams.values():
        for t, q in zip(tests, holm([t["p"] for t in tests])):
            t["p_holm"] = float(q)


def roles(by_strategy: dict, reference: str, placebo: str | None = None) -> list[tuple[str, bool]]:
    """(strategy, is_placebo) of a table's comparison rows: every strategy but the reference,
    then the placebo (default: the reference itself)."""
    return [(s, False) for s in by_strategy if s != reference] + [(placebo or reference, True)]


def pairs(by_strategy: dict, strategy: str, reference: str, *, is_placebo: bool):
    """(strategy cells, reference cells) paired by seed; for the placebo, `strategy`'s seed i
    (in the strategy's role) against its seed i + 1 (in the reference's), cyclic. None when
    there is nothing to pair (the placebo needs 2 seeds)."""
    if is_placebo:
        seeds = by_strategy.get(strategy, {})
        return placebo_pairs([seeds[k] for k in sorted(seeds)]) if len(seeds) >= 2 else None
    a, b = by_strategy.get(strategy, {}), by_strategy.get(reference, {})
    common = sorted(set(a) & set(b))
    if strategy == reference or not common:
        return None
    return [a[k] for k in common], [b[k] for k in common]


def ratio(cost, ref) -> np.ndarray:
    """cost / ref per seed; 1 where both are 0, inf where only ref is, NaN where both are inf."""
    cost, ref = np.asarray(cost, np.float64), np.asarray(ref, np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = cost / ref
    return np.where(ref == 0, np.where(cost == 0, 1.0, math.inf), r)
