"""Indicators: exact hypervolume against an independent reference, IGD by definition."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from trgo_jax.moea import hypervolume, igd


def hv_grid(F, ref):
    """Reference HV by counting cells of the grid spanned by the points' coordinates."""
    m = F.shape[1]
    axes = [np.unique(np.concatenate([F[:, j], [ref[j]]])) for j in range(m)]
    axes = [a[a <= ref[j]] for j, a in enumerate(axes)]
    mids = np.meshgrid(*[(a[1:] + a[:-1]) / 2 for a in axes], indexing="ij")
    vols = np.ones_like(mids[0])
    for j in range(m):
        vols = vols * np.diff(axes[j]).reshape([-1 if k == j else 1 for k in range(m)])
    pts = np.stack([g.ravel() for g in mids], 1)
    covered = np.any(np.all(F[None, :, :] <= pts[:, None, :], -1), 1)
    return float(vols.ravel()[covered].sum())


@settings(max_examples=40, deadline=None)
@given(st.sampled_from([1, 5, 12]), st.sampled_from([2, 3]), st.integers(0, 2**31 - 1))
def test_hypervolume_exact(n, m, seed):
    rng = np.random.default_rng(seed)
    F = (rng.integers(0, 6, (n, m)) + rng.random((n, m)) * (seed % 2)).astype(np.float32)
    ref = np.full(m, 5.5, np.float32)  # some points lie beyond it: they must add nothing
    assert float(hypervolume(F, ref)) == pytest.approx(hv_grid(F, ref), rel=1e-5, abs=1e-5)


def test_hypervolume_known_values_mask_and_nonfinite():
    F = np.array([[0.0, 1.0], [0.5, 0.5], [1.0, 0.0]], np.float32)
    assert float(hypervolume(F, [1.0, 1.0])) == pytest.approx(0.25)
    assert float(hypervolume(F, [2.0, 2.0])) == pytest.approx(2.0 + 0.75 + 0.5)
    G = np.concatenate([F, [[np.nan, 0.0], [-np.inf, 0.2], [0.1, 0.1]]]).astype(np.float32)
    mask = np.array([1, 1, 1, 1, 1, 0], bool)
    assert float(hypervolume(G, [1.0, 1.0], mask=mask)) == pytest.approx(0.25)
    assert float(hypervolume(np.zeros((0, 2)), [1.0, 1.0])) == 0.0
    cube = np.array([[0.0, 0.0, 0.0]], np.float32)
    assert float(hypervolume(cube, [1.0, 2.0, 3.0])) == pytest.approx(6.0)


def test_igd_definition_and_mask():
    front = np.array([[0.0, 1.0], [1.0, 0.0]], np.float32)
    F = np.array([[0.0, 1.0], [1.0, 1.0], [5.0, 5.0]], np.float32)
    assert float(igd(F, front)) == pytest.approx(0.5)  # (0 + 1) / 2
    assert float(igd(F, front, mask=np.array([0, 1, 1], bool))) == pytest.approx(1.0)
    assert float(igd(front, front)) == 0.0


@pytest.mark.parametrize("F, ref", [(np.zeros((3, 4)), np.ones(4)), (np.zeros((3, 2)), np.ones(3))])
def test_hypervolume_rejects_bad_shapes(F, ref):
    with pytest.raises(ValueError):
        hypervolume(F, ref)


def test_igd_rejects_mismatched_objectives():
    with pytest.raises(ValueError, match="igd"):
        igd(np.zeros((3, 2)), np.zeros((4, 3)))
