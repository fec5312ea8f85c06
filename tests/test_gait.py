import jax
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from hypothesis.extra import numpy as hnp

from trgo_jax.robots import hexapod

unit_vectors = hnp.arrays(np.float64, (3, hexapod.N_PARAMS), elements=st.floats(0.0, 1.0))


@settings(max_examples=50, deadline=None)
@given(unit_vectors)
def test_decode_bounds_and_roundtrip(u):
    amp, phase, offset = hexapod.decode(u)
    assert np.all(amp >= 0) and np.all(amp <= hexapod.AMP_MAX + 1e-12)
    assert np.all(phase >= 0) and np.all(phase <= 2 * np.pi + 1e-12)
    assert np.all(offset >= hexapod.JOINT_LO - 1e-12) and np.all(offset <= hexapod.JOINT_HI + 1e-12)
    back = hexapod.encode(amp, phase, offset)
    u_wrapped = u.copy()
    u_wrapped[:, 18:36] = np.mod(u[:, 18:36], 1.0)
    np.testing.assert_allclose(back, u_wrapped, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(unit_vectors, st.floats(0.0, 20.0))
def test_targets_stay_in_joint_range(u, t):
    amp, phase, offset = hexapod.decode(u)
    th = hexapod.targets(amp, phase, offset, 2 * np.pi, t, xp=np)
    assert np.all(th >= hexapod.JOINT_LO - 1e-12) and np.all(th <= hexapod.JOINT_HI + 1e-12)


def test_tripod_groups_are_half_a_period_apart():
    amp, phase, _ = hexapod.decode(hexapod.tripod())
    femur_phase = phase[1::3]  # one per leg
    for a in hexapod.TRIPOD_A:
        for b in hexapod.TRIPOD_B:
            d = np.mod(femur_phase[a - 1] - femur_phase[b - 1], 2 * np.pi)
            assert d == pytest.approx(np.pi)
    assert np.all(amp[0::3] > 0) and np.all(amp[1::3] > 0)


def test_standing_is_initial_posture_without_motion():
    amp, _, offset = hexapod.decode(hexapod.standing())
    assert np.all(amp == 0)
    np.testing.assert_allclose(offset, hexapod.INITIAL_POSTURE, atol=1e-12)
    # Table II: theta1 = -60 deg except legs 3 and 4 (0 deg), theta2 = 30, theta3 = -125.
    deg = np.rad2deg(offset).reshape(6, 3)
    np.testing.assert_allclose(deg[:, 0], [-60, -60, 0, 0, -60, -60], atol=1e-9)
    np.testing.assert_allclose(deg[:, 1], 30, atol=1e-9)
    np.testing.assert_allclose(deg[:, 2], -125, atol=1e-9)


def test_sampling_is_seeded_bounded_and_centred_on_the_tripod():
    k = jax.random.PRNGKey(7)
    a = hexapod.sample(k, 500)
    np.testing.assert_array_equal(a, hexapod.sample(k, 500))
    assert not np.array_equal(a, hexapod.sample(jax.random.PRNGKey(8), 500))
    assert a.shape == (500, 54) and a.min() >= 0 and a.max() <= 1
    # Away from the box edges the mean is the template's.
    t = hexapod.tripod()
    inner = (t > 0.3) & (t < 0.7)
    inner[18:36] = False
    np.testing.assert_allclose(a.mean(0)[inner], t[inner], atol=0.03)
    u = hexapod.sample(k, 2000, mode="uniform")
    np.testing.assert_allclose(u.mean(), 0.5, atol=0.01)


def test_bad_arguments():
    with pytest.raises(ValueError, match="mode"):
        hexapod.sample(jax.random.PRNGKey(0), 3, mode="gaussian")
    with pytest.raises(ValueError, match="54"):
        hexapod.decode(np.zeros((2, 53)))
    with pytest.raises(ValueError, match="bounds"):
        hexapod.encode(np.full(18, 10.0), np.zeros(18), hexapod.INITIAL_POSTURE)
