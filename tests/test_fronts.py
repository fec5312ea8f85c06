"""Final fronts in a normalised space (trgo_jax.study.analyse.fronts): hand-computed values and properties."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from trgo_jax.study.analyse import fronts

FAST = settings(max_examples=40, deadline=None)
seeds = st.integers(0, 2**31 - 1)


# --------------------------------------------------------------------------- front quality

PEN = 100.0


def test_walking_mask_and_pooled_front():
    F1 = np.array([[1.0, 10.0], [3.0, 4.0], [PEN, 2.0], [6.0, 11.0], [0.1, PEN]])
    F2 = np.array([[5.0, 2.0], [3.0, 4.0], [PEN, PEN], [0.5, math.nan]])  # duplicate, fell, NaN
    assert fronts.walking_mask(F1, PEN).tolist() == [True, True, False, True, False]
    assert fronts.walking_mask(F2, PEN).tolist() == [True, True, False, False]
    front = fronts.pooled_front([F1, F2], PEN)
    assert front.tolist() == [[1.0, 10.0], [3.0, 4.0], [5.0, 2.0]]
    ideal, nadir = fronts.pooled_reference([F1, F2], PEN)
    assert ideal.tolist() == [1.0, 2.0] and nadir.tolist() == [5.0, 10.0]
    # one point dominates all: the worst walking value, else the unit scale
    ideal, nadir = fronts.pooled_reference([np.array([[2.0, 3.0], [4.0, 3.0], [PEN, 1.0]])], PEN)
    assert ideal.tolist() == [2.0, 3.0] and nadir.tolist() == [4.0, 4.0]
    with pytest.raises(ValueError, match="walking"):
        fronts.pooled_front([np.full((3, 2), PEN)], PEN)


def test_normalised_hypervolume_hand_value():
    F = np.array([[1.0, 10.0], [3.0, 4.0], [5.0, 2.0]])
    ideal, nadir = np.array([1.0, 2.0]), np.array([5.0, 10.0])
    np.testing.assert_allclose(fronts.normalise(F, ideal, nadir), [[0, 1], [0.5, 0.25], [1, 0]])
    # widths 0.5, 0.5, 0.1 under heights 0.1, 0.85, 1.1 (reference 1.1, 1.1)
    expect = 0.5 * 0.1 + 0.5 * 0.85 + 0.1 * 1.1
    assert fronts.normalised_hypervolume(F, ideal, nadir) == pytest.approx(expect, rel=1e-6)
    G = np.concatenate([F, [[PEN, 2.0], [PEN, PEN], [math.inf, 0.0]]])  # penalised add nothing
    assert fronts.normalised_hypervolume(G, ideal, nadir) == pytest.approx(expect, rel=1e-6)
    assert fronts.normalised_hypervolume(np.zeros((0, 2)), ideal, nadir) == 0.0
    with pytest.raises(ValueError, match="exceed"):
        fronts.normalise(F, nadir, ideal)
    with pytest.raises(ValueError, match="shape"):
        fronts.normalise(F, [0.0], [1.0])


@FAST
@given(seeds)
def test_normalised_hypervolume_invariant_to_objective_scale(seed):
    rng = np.random.default_rng(seed)
    pops = [rng.random((12, 2)) for _ in range(3)]
    scale, shift = rng.uniform(0.1, 20, 2), rng.uniform(-5, 5, 2)
    hv = []
    for fs in (pops, [f * scale + shift for f in pops]):
        ideal, nadir = fronts.pooled_reference(fs, PEN)
        hv.append([fronts.normalised_hypervolume(f, ideal, nadir) for f in fs])
        assert all(0 <= h <= 1.21 + 1e-6 for h in hv[-1])
    np.testing.assert_allclose(hv[0], hv[1], rtol=1e-4, atol=1e-6)
