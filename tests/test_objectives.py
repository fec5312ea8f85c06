import jax
import jax.numpy as jnp
import numpy as np
import pytest

from trgo_jax import objectives

T = 5.0
S = 500
NO_TOUCH = jnp.zeros((S, 7))


def _episode(dx=1.0, dy=0.0, z=0.12, roll=0.0, acc_noise=0.0, seed=0, progress=None):
    s = np.linspace(0, 1, S)[:, None] if progress is None else np.asarray(progress, float)[:, None]
    pos = np.concatenate([s * dx, s * dy, np.full((S, 1), z)], axis=1)
    quat = np.tile([np.cos(roll / 2), np.sin(roll / 2), 0.0, 0.0], (S, 1))
    rng = np.random.default_rng(seed)
    acc = np.tile([0.0, 0.0, 9.81], (S, 1)) + acc_noise * rng.standard_normal((S, 3))
    return jnp.asarray(pos), jnp.asarray(quat), jnp.asarray(acc), jnp.asarray([0.0, 0.0, z])


def _eval(pos, quat, acc, p0, touch=NO_TOUCH, **kw):
    return objectives.evaluate_samples(pos, quat, acc, touch, p0, T, **kw)


def test_straight_walk_reference_values():
    m = _eval(*_episode(dx=1.0))
    # fs = 0.2 m/s, dtheta = 0, Wv = 0.5 * 0.2 + 0.5 * 1 = 0.6, f1 = 1/0.6.
    assert float(m.wv) == pytest.approx(0.6, rel=1e-5)
    assert float(m.f1) == pytest.approx(1 / 0.6, rel=1e-5)
    assert float(m.st) == pytest.approx(0.0, abs=1e-6)
    assert not bool(m.fell) and not bool(m.reversed) and bool(m.success)


def test_diagonal_walk_and_stability_reference():
    m = _eval(*_episode(dx=1.0, dy=1.0, roll=0.1, acc_noise=0.5))
    fs = np.sqrt(2) / T
    assert float(m.dtheta) == pytest.approx(np.pi / 4, rel=1e-5)
    assert float(m.wv) == pytest.approx(0.5 * fs + 0.5 * np.exp(-(np.pi / 4) ** 2), rel=1e-5)
    pos, quat, acc, p0 = _episode(dx=1.0, dy=1.0, roll=0.1, acc_noise=0.5)
    expect = np.asarray(acc).std(axis=0).sum() / 50 + 0.1
    assert float(m.st) == pytest.approx(expect, rel=1e-4)


def test_reversed_walk_gets_penalty_on_f1_only():
    m = _eval(*_episode(dx=-0.5), penalty=77.0)
    assert bool(m.reversed) and float(m.wv) == -1.0
    assert float(m.f1) == 77.0 and float(m.f2) < 1.0 and not bool(m.success)


def test_fall_is_a_tilt_past_the_threshold_not_a_low_torso():
    m = _eval(*_episode(roll=np.deg2rad(70)))
    assert bool(m.fell) and float(m.f1) == 100.0 and float(m.f2) == 100.0
    assert not bool(_eval(*_episode(roll=np.deg2rad(50))).fell)
    # the threshold is configurable
    assert bool(_eval(*_episode(roll=np.deg2rad(50)), fall_tilt_deg=45.0).fell)
    # a torso resting on the ground (all robot geoms collide) is physics, not a fall
    m = _eval(*_episode(z=0.04))
    assert not bool(m.fell) and bool(m.success)
    upside_down = _episode(roll=np.pi)
    assert bool(_eval(*upside_down).fell)


def test_stuck_reached_and_body_contact():
    # walks 0.6 m in the first 60 % of the episode, then stands still: reached, but stuck
    prog = np.minimum(np.linspace(0, 1, S) / 0.6, 1.0)
    m = _eval(*_episode(dx=0.6, progress=prog))
    assert bool(m.reached) and bool(m.success) and bool(m.stuck)
    m = _eval(*_episode(dx=0.6))
    assert bool(m.reached) and not bool(m.stuck)
    m = _eval(*_episode(dx=0.3))
    assert not bool(m.reached) and not bool(m.success) and not bool(m.stuck)
    # body contact: samples where the robot's contacts outnumber the feet's
    touch = np.zeros((S, 7))
    touch[:, 0] = touch[:, 1] = 1.0  # foot 1 touching
    touch[:100, 0] = 2.0  # one more contact, not a foot's, in the first 100 samples
    m = _eval(*_episode(), touch=jnp.asarray(touch))
    assert float(m.body_contact) == pytest.approx(100 / S)
    assert float(_eval(*_episode()).body_contact) == 0.0


def test_non_finite_samples_are_a_fall_without_nan():
    pos, quat, acc, p0 = _episode()
    pos = pos.at[100, 0].set(jnp.nan)
    acc = acc.at[200, 2].set(jnp.inf)
    m = _eval(pos, quat, acc, p0)
    assert bool(m.fell)
    for v in m:
        assert np.all(np.isfinite(np.asarray(v, np.float64)))


def test_vmaps_over_a_batch():
    eps = [_episode(dx=d) for d in (1.0, -1.0, 0.5)]
    pos, quat, acc = (jnp.stack([e[i] for e in eps]) for i in range(3))
    f = jax.vmap(lambda a, b, c: _eval(a, b, c, eps[0][3]))
    m = f(pos, quat, acc)
    assert m.f1.shape == (3,)
    np.testing.assert_array_equal(np.asarray(m.reversed), [False, True, False])
