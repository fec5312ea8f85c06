"""Host-side Pareto fronts (trgo_jax.pareto): the first front against brute force, and ranks,
NSGA-II's selection, the hypervolume and IGD+ against the jitted ones of trgo_jax.moea."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from trgo_jax import pareto
from trgo_jax.moea import indicators, operators


def brute_first_front(F):
    """Brute-force first non-dominated front of (N, 2) minimised objectives."""
    F = np.asarray(F)
    dom = (F[None, :, :] <= F[:, None, :]).all(-1) & (F[None, :, :] < F[:, None, :]).any(-1)
    return ~dom.any(axis=1)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 6), st.integers(0, 6)), min_size=1, max_size=40))
def test_first_front_matches_brute_force(points):
    F = np.array(points, np.float64)  # small integers: many ties and duplicates
    assert np.array_equal(pareto.first_front(F), brute_first_front(F))
    assert not pareto.first_front(np.array([[np.nan, np.nan], [1.0, 1.0]]))[0]  # NaN rows are in no front


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.booleans())
def test_ranks_and_selection_are_the_jitted_ones(seed, ties):
    """Same float32 objectives, same ranks, same survivors in the same order (the report's
    plots draw them in that order), ties and duplicates included."""
    rng = np.random.default_rng(seed)
    F = (rng.integers(0, 5, (24, 2)) if ties else rng.random((24, 2))).astype(np.float32)
    np.testing.assert_array_equal(pareto.non_dominated_rank(F), np.asarray(operators.non_dominated_rank(F)))
    for k in (1, 7, 24):
        np.testing.assert_array_equal(pareto.best_by_rank_crowding(F, k),
                                      np.asarray(operators.survival_rank_crowding(F, k)[0]))


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 60), st.integers(0, 2**32 - 1))
def test_hypervolume_and_igd_plus_agree_with_the_jitted_ones(n, seed):
    """Same float32 inputs, same algorithm: equal but for the order of the final sum."""
    rng = np.random.default_rng(seed)
    F = rng.random((n, 2)) * 1.2
    F[rng.random(n) < 0.1] = np.nan  # failed rows are ignored
    front = rng.random((7, 2))
    mask = rng.random(n) < 0.8
    ref = np.array([1.1, 1.1])
    assert pareto.hypervolume(F, ref) == pytest.approx(float(indicators.hypervolume(F, ref)), rel=1e-6, abs=1e-7)
    got, want = pareto.igd_plus(F, front, mask), float(indicators.igd_plus(F, front, mask))
    assert got == want or got == pytest.approx(want, rel=1e-6)


def test_hypervolume_known_values_and_shapes():
    ref = np.array([4.0, 4.0])
    assert pareto.hypervolume(np.array([[1.0, 3.0], [2.0, 2.0], [3.0, 1.0]]), ref) == 6.0
    assert pareto.hypervolume(np.array([[5.0, 5.0], [np.inf, 0.0]]), ref) == 0.0  # beyond ref, non-finite
    with pytest.raises(ValueError, match=r"\(N, 2\)"):
        pareto.hypervolume(np.zeros((3, 3)), np.zeros(3))
    with pytest.raises(ValueError, match="ref must have shape"):
        pareto.hypervolume(np.zeros((3, 2)), np.zeros(3))
    assert pareto.igd_plus(np.array([[0.0, 0.0]]), np.array([[1.0, 1.0]])) == 0.0  # dominates the front
    assert pareto.igd_plus(np.array([[0.0, 0.0]]), np.array([[1.0, 1.0]]), np.array([False])) == np.inf
