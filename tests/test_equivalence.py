"""Equivalence over paired seeds (trgo_jax.study.analyse.equivalence): TOST on constructed equal and unequal
samples, its one-sided tests against scipy, the bootstrap interval, and properties."""

import math

import numpy as np
import pytest
import scipy.stats
from hypothesis import given, settings, strategies as st

from trgo_jax.study.analyse import equivalence as eqv

FAST = settings(max_examples=40, deadline=None)
seeds = st.integers(0, 2**31 - 1)
M = math.log(1.25)


def test_tost_declares_equivalence_of_equal_samples():
    # costs within ±5 % of the reference's on every seed: the log-ratios lie well inside ±log 1.25
    rng = np.random.default_rng(0)
    b = rng.uniform(300, 900, 10)
    a = b * rng.uniform(0.95, 1.05, 10)
    e = eqv.equivalence(eqv.log_ratio(a, b), eqv.COST_MARGIN, "log-ratio", seed=1)
    assert e.equivalent and e.p_tost == pytest.approx(2.0**-10)  # every shifted difference on one side
    assert (e.lower, e.upper, e.n, e.scale) == (-M, M, 10, "log-ratio")
    assert -M < e.lo <= e.estimate <= e.hi < M
    # identical costs: every log-ratio is 0
    same = eqv.equivalence(eqv.log_ratio(b, b), eqv.COST_MARGIN, "log-ratio")
    assert same.equivalent and (same.estimate, same.lo, same.hi) == (0.0, 0.0, 0.0)


def test_tost_does_not_declare_equivalence_of_unequal_samples():
    rng = np.random.default_rng(1)
    b = rng.uniform(300, 900, 10)
    slower = eqv.equivalence(eqv.log_ratio(1.6 * b, b), eqv.COST_MARGIN, "log-ratio")
    assert not slower.equivalent and slower.p_upper == 1.0 and slower.p_lower == pytest.approx(2.0**-10)
    # no shift but a wide spread (ratios 0.5 to 2): not shown to be within the margins either
    noisy = eqv.equivalence(eqv.log_ratio(b * np.tile([0.5, 2.0], 5), b), eqv.COST_MARGIN, "log-ratio")
    assert not noisy.equivalent and noisy.p_tost > 0.05
    # too few seeds: even a perfect match cannot reach 5 % with 4 pairs (2^-4 = 0.0625)
    few = eqv.equivalence(np.zeros(4), eqv.HV_MARGIN, "difference")
    assert few.p_tost == pytest.approx(1 / 16) and not few.equivalent


@FAST
@given(st.integers(1, 20), st.floats(0.0, 0.3), seeds)
def test_one_sided_tests_are_scipys_exact_wilcoxon_on_the_shifted_differences(n, shift, seed):
    d = np.random.default_rng(seed).normal(shift, 0.1, n)
    p_lo, p_hi = eqv.tost(d, -0.2, 0.2)
    for p, shifted, alt in ((p_lo, d + 0.2, "greater"), (p_hi, d - 0.2, "less")):
        if np.any(shifted == 0) or np.unique(np.abs(shifted)).size < n:
            continue  # scipy's exact null assumes no ties and no zeros
        assert p == pytest.approx(scipy.stats.wilcoxon(shifted, alternative=alt, method="exact").pvalue, rel=1e-9)


def test_log_ratio_conventions():
    inf = math.inf
    d = eqv.log_ratio([100, 0, 0, inf, 50, inf, math.nan], [50, 0, 10, 100, inf, inf, 1])
    assert d[0] == pytest.approx(math.log(2)) and d[1] == 0.0
    assert d[2] == -inf and d[3] == inf and d[4] == -inf  # censored on one side: an extreme value
    assert np.isnan(d[5]) and np.isnan(d[6])  # censored on both sides: no ratio
    assert eqv.log_ratio([625.0], [500.0])[0] == M  # exactly at the margin, so a zero of that test
    with pytest.raises(ValueError, match="a must hold costs"):
        eqv.log_ratio([-1.0], [1.0])


def test_infinite_log_ratios_are_legitimate_extremes():
    # the reference never reaches the target on 3 seeds, the strategy always does, within 10 %
    d = np.r_[np.full(3, -math.inf), np.log(np.linspace(0.92, 1.08, 7))]
    e = eqv.equivalence(d, eqv.COST_MARGIN, "log-ratio")
    assert e.n == 10 and not e.equivalent  # -inf lies below the lower margin
    assert e.p_lower > 0.05 and e.p_upper == pytest.approx(2.0**-10)
    both = eqv.equivalence([math.nan] * 5 + [0.0] * 5, eqv.COST_MARGIN, "log-ratio")
    assert both.n == 5 and both.p_tost == pytest.approx(2.0**-5)  # the censored pairs are left out


def test_bootstrap_interval_is_reproducible_and_contains_the_true_shift():
    rng = np.random.default_rng(7)
    d = 0.3 + rng.normal(0, 0.05, 15)
    one, two = eqv.bootstrap_interval(d, seed=3), eqv.bootstrap_interval(d, seed=3)
    assert one == two
    est, lo, hi = one
    assert lo < 0.3 < hi and lo <= est <= hi and est == np.median(d)
    rng_given = eqv.bootstrap_interval(d, seed=np.random.default_rng(3))  # a Generator works as a seed
    assert rng_given == one
    assert all(math.isnan(v) for v in eqv.bootstrap_interval([math.nan]))
    est, lo, hi = eqv.bootstrap_interval([-math.inf, math.inf], seed=0)  # the median is undefined
    assert math.isnan(est)


def test_argument_errors_name_the_argument():
    with pytest.raises(ValueError, match="lower < upper"):
        eqv.tost([0.0], 0.2, -0.2)
    with pytest.raises(ValueError, match="scale must be"):
        eqv.equivalence([0.0], 0.1, "ratio")
    with pytest.raises(ValueError, match="margin must be > 0"):
        eqv.equivalence([0.0], 0.0, "difference")


@FAST
@given(st.integers(3, 15), st.floats(-0.3, 0.3), seeds)
def test_tost_p_is_monotone_in_the_margin(n, shift, seed):
    rng = np.random.default_rng(seed)
    d = rng.normal(shift, 0.1, n)
    m1, m2 = np.sort(rng.uniform(0.01, 0.5, 2))
    p1 = max(eqv.tost(d, -m1, m1))
    p2 = max(eqv.tost(d, -m2, m2))
    assert p2 <= p1 + 1e-12  # a wider margin never makes equivalence harder to show
