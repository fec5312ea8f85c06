"""A paired comparison and its wording (trgo_jax.study.analyse.comparison): known cases and properties."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from trgo_jax.study.analyse import comparison, stats

FAST = settings(max_examples=60, deadline=None)


def test_compare_kinds():
    a, b = np.arange(1.0, 11.0) * 100, np.arange(1.0, 11.0) * 100 * 1.02
    plain = comparison.compare(a, b)
    assert plain["kind"] is None and plain["equivalence"] is None and plain["budget_decided"] is None
    cost = comparison.compare(a, b, kind="cost", floors=(50, 50))
    assert cost["equivalence"].scale == "log-ratio" and cost["equivalence"].equivalent
    assert cost["p"] == plain["p"] == pytest.approx(2 / 1024)  # 2 % faster on every seed: significant
    assert comparison.verdict(cost) == "faster"  # a difference comes first, even inside the margin
    hv = comparison.compare(a / 1000, b / 1000, kind="hv")
    assert hv["equivalence"].scale == "difference" and comparison.verdict(hv) == "worse"
    with pytest.raises(ValueError, match="kind must be one of"):
        comparison.compare(a, b, kind="ratio")


def test_verdict_words():
    rng = np.random.default_rng(0)
    b = rng.uniform(300, 900, 10)
    assert comparison.verdict(comparison.compare(b * 2, b, kind="cost")) == "slower"
    noise = b * np.tile([0.6, 1.6], 5)
    assert comparison.verdict(comparison.compare(noise, b, kind="cost")) == "inconclusive"
    near = b * np.tile([0.97, 1.04], 5)
    t = comparison.compare(near, b, kind="cost")
    assert t["p"] > 0.05 and comparison.verdict(t) == "equivalent"
    decided = comparison.compare(np.full(10, 525.0), b / 3, kind="cost", floors=(525, 50))
    assert comparison.verdict(decided) == "decided by budget" and math.isnan(decided["p"])
    assert comparison.verdict(comparison.compare(b + 1, b)) == "higher"
    assert comparison.verdict(None) == "n/a"


def test_holm_within_leaves_out_the_placebo_and_budget_decided_rows():
    ps = [0.01, 0.02, 0.04]
    rows = [dict(terrain="E1", placebo=False, test=dict(p=p, p_holm=math.nan)) for p in ps]
    rows += [dict(terrain="E1", placebo=True, test=dict(p=0.001, p_holm=math.nan)),
             dict(terrain="E1", placebo=False, test=dict(p=math.nan, p_holm=math.nan))]
    comparison.holm_within(rows, ("terrain",), lambda r: [r["test"]])
    np.testing.assert_allclose([r["test"]["p_holm"] for r in rows[:3]], stats.holm(ps))
    assert math.isnan(rows[3]["test"]["p_holm"]) and math.isnan(rows[4]["test"]["p_holm"])


@FAST
@given(st.integers(2, 12), st.floats(-0.5, 0.5), st.floats(0.01, 0.5), st.integers(0, 2**31 - 1),
       st.sampled_from(["cost", "hv", None]))
def test_verdict_never_says_equivalent_without_the_tost(n, shift, spread, seed, kind):
    rng = np.random.default_rng(seed)
    b = rng.uniform(1.0, 2.0, n)
    a = b * np.exp(shift + spread * rng.normal(size=n)) if kind == "cost" else b + shift + spread * rng.normal(size=n)
    t = comparison.compare(a, b, kind=kind, n_boot=100, seed=seed)
    t["p_holm"] = min(1.0, 3 * t["p"])  # as if in a family of three
    v = comparison.verdict(t)
    assert v in comparison.VERDICTS
    if v == "equivalent":
        assert t["equivalence"] is not None and t["equivalence"].p_tost <= 0.05
    if t["equivalence"] is None or t["equivalence"].p_tost > 0.05:
        assert v != "equivalent"
    if t["p_holm"] > 0.05:
        assert v in ("equivalent", "inconclusive")
