"""Shared operators: ranking against brute force (ties, duplicates), crowding, variation, repair."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from trgo_jax.moea import crowding_distance, non_dominated_mask, non_dominated_rank
from trgo_jax.moea import operators as ops
from trgo_jax.moea.operators import repair_clip, repair_midpoint, survival_rank_crowding

# jitted once here: eager op-by-op dispatch of these small functions costs more than compiling
sbx = jax.jit(ops.sbx, static_argnames=("eta", "prob", "prob_var"))
polynomial_mutation = jax.jit(ops.polynomial_mutation, static_argnames=("eta", "prob_var"))
binary_tournament = jax.jit(ops.binary_tournament, static_argnames="n_select")



def brute_rank(F):
    """Definition: front k = points dominated by no point outside fronts 0..k-1."""
    n = len(F)
    dom = lambda i, j: np.all(F[i] <= F[j]) and np.any(F[i] < F[j])  # noqa: E731
    rank, free, k = np.full(n, -1), np.ones(n, bool), 0
    while free.any():
        front = [j for j in range(n) if free[j] and not any(free[i] and dom(i, j) for i in range(n))]
        rank[front], free[front], k = k, False, k + 1
    return rank


# small integer grids force ties in single objectives and exact duplicate points
objective_sets = st.builds(
    lambda n, m, seed, levels: np.random.default_rng(seed).integers(0, levels, (n, m)).astype(np.float32),
    st.sampled_from([1, 2, 9, 24]), st.sampled_from([2, 3]), st.integers(0, 2**31 - 1),
    st.sampled_from([2, 4, 50]))


@settings(max_examples=40, deadline=None)
@given(objective_sets)
def test_rank_matches_brute_force(F):
    np.testing.assert_array_equal(np.asarray(non_dominated_rank(F)), brute_rank(F))


@settings(max_examples=30, deadline=None)
@given(objective_sets)
def test_non_dominated_mask_is_front_zero(F):
    np.testing.assert_array_equal(np.asarray(non_dominated_mask(F)), brute_rank(F) == 0)


def test_rank_with_penalty_duplicates_and_nonfinite():
    F = np.array([[1, 2], [2, 1], [100, 100], [100, 100], [100, 100], [np.nan, 0], [3, 3]], np.float32)
    r = np.asarray(non_dominated_rank(F))
    # NaN reads as the largest float: (max, 0) is not dominated by anything with f2 > 0
    assert r[0] == r[1] == r[5] == 0 and r[6] == 1
    assert r[2] == r[3] == r[4] == 2


def test_rank_mask_and_early_stop():
    F = np.array([[0, 0], [1, 1], [2, 2], [3, 3]], np.float32)
    r = np.asarray(non_dominated_rank(F, mask=np.array([False, True, True, True])))
    np.testing.assert_array_equal(r, [4, 0, 1, 2])
    r = np.asarray(non_dominated_rank(F, n_stop=2))
    np.testing.assert_array_equal(r, [0, 1, 4, 4])  # beyond n_stop: rank N


def brute_crowding(F):
    n, m = F.shape
    d = np.zeros(n)
    for j in range(m):
        o = np.argsort(F[:, j], kind="stable")
        span = F[o[-1], j] - F[o[0], j]
        d[o[0]] = d[o[-1]] = np.inf
        for k in range(1, n - 1):
            d[o[k]] += (F[o[k + 1], j] - F[o[k - 1], j]) / (span if span > 0 else 1.0)
    return d


def test_crowding_matches_reference_on_distinct_front():
    x = np.sort(np.random.default_rng(0).random(30)).astype(np.float32)
    F = np.stack([x, 1 - np.sqrt(x)], 1)
    cd = np.asarray(crowding_distance(F, np.zeros(30, np.int32)))
    np.testing.assert_allclose(cd, brute_crowding(F), rtol=1e-5)


def test_crowding_keeps_extremes_per_front_and_zero_range():
    F = np.array([[0, 1], [0.5, 0.5], [1, 0], [0.2, 0.9], [1, 1], [1, 1], [1, 1], [1, 1]], np.float32)
    rank = np.array([0, 0, 0, 0, 1, 1, 1, 1])
    cd = np.asarray(crowding_distance(F, rank))
    assert np.isinf(cd[[0, 2]]).all() and np.isfinite(cd[[1, 3]]).all()
    assert not np.isnan(cd).any()
    # an all-duplicate front (zero range in every objective): ends inf, interior 0, no NaN
    assert np.isinf(cd[4:]).sum() >= 1 and (cd[4:][np.isfinite(cd[4:])] == 0).all()
    # a front where one objective has zero range still ranks by the other
    G = np.array([[0, 3], [0, 1], [0, 2], [0, 0]], np.float32)
    cg = np.asarray(crowding_distance(G, np.zeros(4, np.int32)))
    assert np.isinf(cg[[0, 3]]).all() and not np.isnan(cg).any()


@settings(max_examples=25, deadline=None)
@given(st.builds(lambda n, seed: np.random.default_rng(seed).integers(0, 6, (n, 2)).astype(np.float32),
                 st.sampled_from([2, 24]), st.integers(0, 2**31 - 1)))
def test_front_crowding_equals_crowding_on_a_ranking(F):
    # the one-sort 2-D form agrees with the per-objective definition wherever no duplicate
    # decides which copy is the extreme
    rank = non_dominated_rank(F)
    a, b = np.asarray(ops.front_crowding(F, rank)), np.asarray(crowding_distance(F, rank))
    dup = np.array([(F == f).all(1).sum() > 1 for f in F])
    np.testing.assert_allclose(a[~dup], b[~dup], rtol=1e-5)


def test_survival_takes_whole_fronts_then_least_crowded_out():
    x = np.linspace(0, 1, 11, dtype=np.float32)
    front0 = np.stack([x, 1 - x], 1)
    F = np.concatenate([front0, front0[:5] + 1.0])
    idx, rank, crowd = survival_rank_crowding(jnp.asarray(F), 8)
    idx = np.asarray(idx)
    assert (idx < 11).all() and 0 in idx and 10 in idx  # extremes kept
    assert (np.asarray(rank) == 0).all()


def test_tournament_prefers_rank_then_crowding():
    rank = jnp.array([0, 1, 1, 2])
    crowd = jnp.array([0.0, 5.0, 1.0, 9.0])
    win = np.asarray(binary_tournament(jax.random.key(0), rank, crowd, 2000))
    counts = np.bincount(win, minlength=4)
    assert counts[0] > counts[1] > counts[2] > counts[3] == 0


def test_variation_stays_in_box_and_is_deterministic():
    key = jax.random.key(1)
    P = jax.random.uniform(key, (64, 10))
    P = P.at[:8].set(0.0).at[8:16].set(1.0)  # parents on the bounds
    C1, C2 = sbx(key, P[:32], P[32:], eta=20.0, prob=1.0, prob_var=1.0)
    M = polynomial_mutation(key, jnp.concatenate([C1, C2]), eta=20.0, prob_var=1.0)
    for A in (C1, C2, M):
        A = np.asarray(A)
        assert np.isfinite(A).all() and (A >= 0).all() and (A <= 1).all()
    again = sbx(key, P[:32], P[32:], eta=20.0, prob=1.0, prob_var=1.0)
    np.testing.assert_array_equal(np.asarray(again[0]), np.asarray(C1))
    # identical parents: nothing to cross
    same = sbx(key, P[:32], P[:32], eta=20.0, prob=1.0, prob_var=1.0)
    np.testing.assert_array_equal(np.asarray(same[0]), np.asarray(P[:32]))


def test_sbx_children_mean_equals_parents_mean():
    key = jax.random.key(2)
    P1 = jnp.full((4000, 1), 0.4)
    P2 = jnp.full((4000, 1), 0.6)
    C1, C2 = sbx(key, P1, P2, eta=20.0, prob=1.0, prob_var=1.0)
    np.testing.assert_allclose(np.asarray(C1 + C2), 1.0, atol=1e-5)  # SBX is mean-preserving


def test_repairs():
    X = jnp.array([[-0.5, 0.3, 1.7, jnp.nan]])
    np.testing.assert_allclose(np.asarray(repair_clip(X)), [[0, 0.3, 1, 0.5]])
    ref = jnp.array([[0.4, 0.1, 0.6, 0.2]])
    np.testing.assert_allclose(np.asarray(repair_midpoint(X, ref)), [[0.2, 0.3, 0.8, 0.1]])


@pytest.mark.parametrize("bad", [np.zeros(5), np.zeros((2, 3, 2))])
def test_rank_rejects_bad_shapes(bad):
    with pytest.raises(ValueError, match=r"\(N, M\)"):
        non_dominated_rank(bad)
