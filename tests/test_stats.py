"""Study statistics: reference values from scipy where it has the same test, hand-computed
values, and properties (hypothesis) for the transforms."""

import math

import numpy as np
import pytest
import scipy.stats
from hypothesis import given, settings, strategies as st

from trgo_jax.moea.indicators import igd, igd_plus
from trgo_jax.study.analyse import stats

FAST = settings(max_examples=40, deadline=None)
seeds = st.integers(0, 2**31 - 1)


# --------------------------------------------------------------------------- Wilcoxon

@pytest.mark.parametrize("n, p", [(5, 0.0625), (10, 2 / 1024)])
def test_wilcoxon_smallest_exact_p(n, p):
    a, b = np.arange(1.0, n + 1) + 0.5, np.zeros(n)
    r = stats.wilcoxon_paired(a, b)
    assert r.pvalue == pytest.approx(p, rel=1e-12)
    assert (r.statistic, r.n, r.rank_biserial) == (0.0, n, 1.0)
    assert stats.wilcoxon_paired(b, a).rank_biserial == -1.0


@FAST
@given(st.integers(1, stats.EXACT_MAX_N), seeds)
def test_wilcoxon_exact_matches_scipy_without_ties(n, seed):
    rng = np.random.default_rng(seed)
    d = rng.permutation(np.arange(1, n + 1)) * rng.choice([-1.0, 1.0], n) + rng.random(n) * 0.1
    a, b = rng.normal(size=n), None
    b = a - d
    ref = scipy.stats.wilcoxon(a, b, method="exact")
    r = stats.wilcoxon_paired(a, b)
    assert r.pvalue == pytest.approx(ref.pvalue, rel=1e-9)
    assert r.statistic == pytest.approx(ref.statistic)
    assert r.n == n


@settings(max_examples=30, deadline=None)
@given(st.integers(2, 9), st.sampled_from(["wilcox", "pratt"]), seeds)
def test_wilcoxon_exact_with_ties_and_zeros_matches_scipy_permutation(n, zero_method, seed):
    # integer differences in -3..3: ties and zeros; scipy enumerates all 2^n sign patterns
    d = np.random.default_rng(seed).integers(-3, 4, n).astype(float)
    r = stats.wilcoxon_paired(d, np.zeros(n), zero_method=zero_method)
    if np.all(d == 0):
        assert (r.pvalue, r.n) == (1.0, 0)
        return
    ref = scipy.stats.wilcoxon(d, zero_method=zero_method,
                               method=scipy.stats.PermutationMethod(n_resamples=2**n + 1))
    assert r.pvalue == pytest.approx(ref.pvalue, rel=1e-9)
    assert r.n == int(np.sum(d != 0))


@pytest.mark.parametrize("zero_method", ["wilcox", "pratt"])
def test_wilcoxon_normal_approximation_matches_scipy(zero_method):
    d = np.random.default_rng(3).integers(-4, 9, 40).astype(float)  # ties and zeros, n > 25
    ref = scipy.stats.wilcoxon(d, zero_method=zero_method, method="asymptotic")
    r = stats.wilcoxon_paired(d, np.zeros_like(d), zero_method=zero_method)
    assert r.n > stats.EXACT_MAX_N
    assert r.pvalue == pytest.approx(ref.pvalue, rel=1e-9)


def test_wilcoxon_infinities_nan_and_edge_cases():
    inf = math.inf
    # never reached on both sides is a tie; never reached on one side the largest difference
    r = stats.wilcoxon_paired([inf, inf, 1, 2, 3, math.nan], [inf, 5, 0, 0, 0, 1])
    assert (r.n, r.pvalue, r.rank_biserial) == (4, 2 / 16, 1.0)
    assert stats.wilcoxon_paired([2, 2, 2], [2, 2, 2]) == (0.0, 1.0, 0, 0.0)
    assert stats.wilcoxon_paired([1.0], [0.0]).pvalue == 1.0
    assert stats.wilcoxon_paired([], []).n == 0
    with pytest.raises(ValueError, match="pair"):
        stats.wilcoxon_paired([1, 2], [1, 2, 3])
    with pytest.raises(ValueError, match="zero_method"):
        stats.wilcoxon_paired([1], [2], zero_method="zsplit")


@FAST
@given(st.lists(st.integers(-5, 5), min_size=1, max_size=30), seeds)
def test_wilcoxon_antisymmetric(d, seed):
    b = np.random.default_rng(seed).normal(size=len(d))
    a = b + np.asarray(d, float)
    r, s = stats.wilcoxon_paired(a, b), stats.wilcoxon_paired(b, a)
    assert r.pvalue == pytest.approx(s.pvalue) and 0 < r.pvalue <= 1
    assert r.rank_biserial == pytest.approx(-s.rank_biserial)
    assert r.statistic == pytest.approx(s.statistic)


# --------------------------------------------------------------------------- effect sizes

@FAST
@given(st.lists(st.integers(0, 6), min_size=1, max_size=15),
       st.lists(st.integers(0, 6), min_size=1, max_size=15))
def test_a12_is_mann_whitney_u_over_pairs(a, b):
    u = scipy.stats.mannwhitneyu(a, b, method="asymptotic").statistic  # ties count 1/2
    assert stats.a12(a, b) == pytest.approx(u / (len(a) * len(b)))
    assert stats.cliffs_delta(a, b) == pytest.approx(2 * stats.a12(a, b) - 1)
    assert stats.cliffs_delta(a, b) == pytest.approx(-stats.cliffs_delta(b, a))


def test_effect_sizes_hand_values():
    assert stats.a12([1, 2, 3], [1, 2, 3]) == 0.5
    assert stats.a12([10, 11], [1, 2]) == 1.0
    assert stats.a12([1, math.inf], [math.inf, 0]) == pytest.approx((2 + 0.5) / 4)
    assert stats.cliffs_delta([1, 2, math.nan], [3, 4]) == -1.0
    assert math.isnan(stats.a12([math.nan], [1.0]))


@pytest.mark.parametrize("delta, label", [(0.0, "negligible"), (0.146, "negligible"),
                                          (-0.147, "small"), (0.329, "small"), (0.33, "medium"),
                                          (-0.473, "medium"), (0.474, "large"), (-1.0, "large"),
                                          (math.nan, "n/a")])
def test_magnitude_thresholds(delta, label):
    assert stats.magnitude(delta) == label


# --------------------------------------------------------------------------- Holm

def test_holm_hand_values_and_nan():
    adj = stats.holm([0.01, 0.04, 0.03, 0.005])
    np.testing.assert_allclose(adj, [0.03, 0.06, 0.06, 0.02])
    np.testing.assert_allclose(stats.holm([math.nan, 0.01, 0.5, 0.02]), [math.nan, 0.03, 0.5, 0.04])
    np.testing.assert_allclose(stats.holm([[0.2, 0.9], [0.6, 0.01]]), [[0.6, 1.0], [1.0, 0.04]])
    assert stats.holm([]).shape == (0,)
    with pytest.raises(ValueError, match="0, 1"):
        stats.holm([0.5, 1.2])


p_lists = st.lists(st.one_of(st.floats(0, 1), st.just(math.nan), st.sampled_from([0.01, 0.05])),
                   min_size=1, max_size=20)


@FAST
@given(p_lists)
def test_holm_properties(p):
    p = np.asarray(p)
    adj = stats.holm(p)
    ok = ~np.isnan(p)
    assert np.array_equal(np.isnan(adj), ~ok)
    p, adj, m = p[ok], adj[ok], ok.sum()
    if m == 0:
        return
    assert np.all(adj >= p) and np.all(adj <= 1)
    assert np.all((p[:, None] <= p[None, :]) <= (adj[:, None] <= adj[None, :]))  # order kept
    assert adj.min() == pytest.approx(min(1.0, m * p.min()))  # Bonferroni for the smallest
    for alpha in (0.01, 0.05, 0.2):  # the step-down procedure rejects exactly adj <= alpha
        rejected, order = np.zeros(m, bool), np.argsort(p, kind="stable")
        for k, i in enumerate(order):
            if (m - k) * p[i] > alpha:
                break
            rejected[i] = True
        assert np.array_equal(rejected, adj <= alpha)


# --------------------------------------------------------------------------- placebo

def test_placebo_pairs_cyclic_and_disjoint():
    a, b = stats.placebo_pairs([1, 2, 3])
    assert a.tolist() == [1, 2, 3] and b.tolist() == [2, 3, 1]
    a, b = stats.placebo_pairs({3: "h3", 1: "h1", 2: "h2"})  # histories, ordered by seed
    assert a == ["h1", "h2", "h3"] and b == ["h2", "h3", "h1"]
    a, b = stats.placebo_pairs(np.arange(10.0).reshape(5, 2), disjoint=True)
    assert a.tolist() == [[0, 1], [4, 5]] and b.tolist() == [[2, 3], [6, 7]]
    with pytest.raises(ValueError, match="2 seeds"):
        stats.placebo_pairs([1.0])


@FAST
@given(st.integers(2, 20), seeds)
def test_placebo_cyclic_differences_sum_to_zero(s, seed):
    x = np.random.default_rng(seed).normal(size=s)
    a, b = stats.placebo_pairs(x)
    assert np.sum(a - b) == pytest.approx(0.0, abs=1e-9)
    assert sorted(a) == sorted(b) == sorted(x)  # every seed on both sides, once


# --------------------------------------------------------------------------- IGD+

def test_igd_plus_hand_value_and_mask():
    front = np.array([[0.0, 1.0], [1.0, 0.0]], np.float32)
    A = np.array([[0.5, 1.5], [2.0, 0.5]], np.float32)
    # to (0, 1): min(|(0.5, 0.5)|, |(2, 0)|) = 0.7071; to (1, 0): min(|(0, 1.5)|, |(1, 0.5)|) = 1.1180
    expect = (math.sqrt(0.5) + math.sqrt(1.25)) / 2
    assert float(igd_plus(A, front)) == pytest.approx(expect, rel=1e-6)
    assert float(igd_plus(np.array([[0.5, 0.5]]), front)) == pytest.approx(0.5)  # IGD: 0.7071
    assert float(igd_plus(A, front, mask=np.array([1, 0], bool))) == pytest.approx(
        (math.sqrt(0.5) + 1.5) / 2, rel=1e-6)
    assert math.isinf(float(igd_plus(A, front, mask=np.zeros(2, bool))))
    with pytest.raises(ValueError, match="igd_plus"):
        igd_plus(np.zeros((3, 2)), np.zeros((2, 3)))


@FAST
@given(st.sampled_from([1, 7]), st.sampled_from([1, 5]), st.sampled_from([2, 3]), seeds)
def test_igd_plus_properties(n, r, m, seed):
    rng = np.random.default_rng(seed)
    A, front = rng.random((n, m)).astype(np.float32), rng.random((r, m)).astype(np.float32)
    assert 0 <= float(igd_plus(A, front)) <= float(igd(A, front)) + 1e-6
    assert float(igd_plus(np.concatenate([A, front]), front)) == 0.0  # contains the front
    assert float(igd_plus(front - 0.1, front)) == 0.0  # dominates every front point
    assert float(igd_plus(front + 0.1, front)) > 0.0


def test_igd_plus_matches_pymoo():
    pymoo_igd_plus = pytest.importorskip("pymoo.indicators.igd_plus")
    rng = np.random.default_rng(0)
    A, front = rng.random((30, 2)), rng.random((20, 2))
    ref = pymoo_igd_plus.IGDPlus(front)(A)
    assert float(igd_plus(A.astype(np.float32), front.astype(np.float32))) == pytest.approx(ref, rel=1e-5)


# --------------------------------------------------------------------------- runtimes

def test_runtime_to_target():
    inf = math.inf
    H = np.array([[5.0, 4, 3, 2], [5, 5, 5, 5], [1, 9, 9, 9], [math.nan, 2, 1, 0]])
    assert stats.runtime_to_target(H, 3.0).tolist() == [2, inf, 0, 1]
    evals = np.array([[100, 300, 500, 700]] * 4)
    assert stats.runtime_to_target(H, 3.0, cost=evals).tolist() == [500, inf, 100, 300]
    assert stats.runtime_to_target(H, [2.0, 5.0, 0.5, 1.0]).tolist() == [3, 0, inf, 2]
    assert stats.runtime_to_target([[4.0, 1.0], [9.0, 3.0, 2.0]], 2.0).tolist() == [1, 2]  # ragged
    with pytest.raises(ValueError, match="cost"):
        stats.runtime_to_target(H, 3.0, cost=evals[:, :2])


def test_ecdf():
    r = [0.0, 2.0, math.inf, math.nan]
    np.testing.assert_allclose(stats.ecdf(r, [0, 1, 2, 1e9, math.inf]), [0.25, 0.25, 0.5, 0.5, 0.75])
    assert np.isnan(stats.ecdf([], [1.0, 2.0])).all()


@FAST
@given(st.lists(st.one_of(st.integers(0, 50).map(float), st.just(math.inf)), min_size=1,
                max_size=20))
def test_ecdf_properties(r):
    grid = np.arange(0.0, 60.0, 3.0)
    e = stats.ecdf(r, grid)
    assert np.all(np.diff(e) >= 0) and 0 <= e[0] and e[-1] == pytest.approx(np.isfinite(r).mean())
    ref = np.searchsorted(np.sort(r), grid, side="right") / len(r)
    np.testing.assert_allclose(e, ref)


# --------------------------------------------------------------------------- anytime curves

def test_interpolate_to_grid_step_function():
    evals = [[100.0, 300.0, 500.0], [200.0, 250.0, 300.0, 900.0]]  # seeds with different costs
    values = [[9.0, 8.0, 7.0], [6.0, 5.0, 4.0, 3.0]]
    out = stats.interpolate_to_grid(evals, values, [0, 100, 299, 300, 1000])
    np.testing.assert_array_equal(out, [[math.nan, 9, 9, 8, 7], [math.nan, math.nan, 5, 4, 3]])
    with pytest.raises(ValueError, match="nondecreasing"):
        stats.interpolate_to_grid([[3.0, 1.0]], [[1.0, 2.0]], [1.0])
    with pytest.raises(ValueError, match="seeds"):
        stats.interpolate_to_grid([[1.0]], [[1.0], [2.0]], [1.0])


@FAST
@given(st.lists(st.integers(1, 50), min_size=1, max_size=12), seeds)
def test_interpolate_to_grid_recovers_values_at_generations(steps, seed):
    e = np.cumsum(steps).astype(float)
    v = np.random.default_rng(seed).normal(size=e.size)
    np.testing.assert_array_equal(stats.interpolate_to_grid([e], [v], e)[0], v)
    np.testing.assert_array_equal(stats.interpolate_to_grid([e], [v], e + 0.5)[0], v)


def test_bootstrap_band_known_cases():
    # two seeds: resampled medians are x1, the mean or x2 with probabilities 1/4, 1/2, 1/4
    C = np.array([[0.0, 1.0, 5.0, math.nan], [2.0, 1.0, math.inf, math.nan]])
    band = stats.bootstrap_band(C, n_boot=4000, seed=1)
    np.testing.assert_array_equal(band.median, [1, 1, math.inf, math.nan])
    np.testing.assert_array_equal(band.lo, [0, 1, 5, math.nan])
    np.testing.assert_array_equal(band.hi, [2, 1, math.inf, math.nan])
    mid = stats.bootstrap_band(C[:, :1], q=(0.3, 0.7), n_boot=4000, seed=1)
    assert (mid.lo[0], mid.hi[0]) == (1.0, 1.0)
    one = stats.bootstrap_band(C[:1, :3], seed=0)  # a single seed: no spread
    assert one.lo.tolist() == one.hi.tolist() == one.median.tolist() == [0.0, 1.0, 5.0]
    with pytest.raises(ValueError, match="quantiles"):
        stats.bootstrap_band(C, q=(0.9, 0.1))


@FAST
@given(st.integers(1, 12), st.integers(1, 6), seeds)
def test_bootstrap_band_reproducible_and_ordered(s, g, seed):
    C = np.random.default_rng(seed).normal(size=(s, g))
    b1, b2 = stats.bootstrap_band(C, n_boot=200, seed=seed), stats.bootstrap_band(C, n_boot=200, seed=seed)
    for x, y in zip(b1, b2):
        np.testing.assert_array_equal(x, y)
    assert np.all(b1.lo <= b1.hi)
    assert np.all(b1.lo >= C.min(0)) and np.all(b1.hi <= C.max(0))
    np.testing.assert_allclose(b1.median, np.median(C, axis=0))


# --------------------------------------------------------------------------- one-sided Wilcoxon

@FAST
@given(st.integers(1, stats.EXACT_MAX_N), st.sampled_from(["greater", "less"]), seeds)
def test_one_sided_wilcoxon_exact_matches_scipy_without_ties(n, alternative, seed):
    rng = np.random.default_rng(seed)
    d = rng.permutation(np.arange(1, n + 1)) * rng.choice([-1.0, 1.0], n) + rng.random(n) * 0.1
    ref = scipy.stats.wilcoxon(d, alternative=alternative, method="exact")
    r = stats.wilcoxon_paired(d, 0.0, alternative=alternative)
    assert r.pvalue == pytest.approx(ref.pvalue, rel=1e-9)
    assert r.statistic == pytest.approx(ref.statistic)  # W+, scipy's one-sided statistic


@pytest.mark.parametrize("n", [5, 10])
def test_one_sided_wilcoxon_smallest_p_and_both_tails(n):
    d = np.arange(1.0, n + 1)
    assert stats.wilcoxon_paired(d, 0.0, alternative="greater").pvalue == pytest.approx(2.0**-n, rel=1e-12)
    assert stats.wilcoxon_paired(d, 0.0, alternative="less").pvalue == 1.0
    # the two one-sided tails meet at the observed W+, so they sum to 1 + P(W+ = w+)
    x = np.array([3.0, -1.0, 2.5, -4.0, 6.0, 0.5])
    g, l = (stats.wilcoxon_paired(x, 0.0, alternative=a).pvalue for a in ("greater", "less"))
    two = stats.wilcoxon_paired(x, 0.0).pvalue
    assert two == pytest.approx(2 * min(g, l)) and g + l > 1


def test_one_sided_wilcoxon_normal_approximation_matches_scipy():
    d = np.random.default_rng(5).normal(0.3, 1.0, 40)
    for alternative in ("greater", "less"):
        ref = scipy.stats.wilcoxon(d, alternative=alternative, method="asymptotic")
        assert stats.wilcoxon_paired(d, 0.0, alternative=alternative).pvalue == pytest.approx(ref.pvalue, rel=1e-9)
    with pytest.raises(ValueError, match="alternative"):
        stats.wilcoxon_paired(d, 0.0, alternative="above")
