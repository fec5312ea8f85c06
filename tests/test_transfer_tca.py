"""TCA (trgo_jax.transfer.tca): float64 reference, latent MMD property, bad input."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg as sl
from hypothesis import example, given, settings, strategies as st

from trgo_jax.transfer import TCA, mmd2, tca, tca_fit

M, N_T, DIM = 30, 25, 6


def reference(Zs, Zt, dim, mu, gamma, scale="standardize"):
    """The paper's formula: d leading eigenvectors of (KLK + mu I)^-1 KHK, numpy/scipy float64."""
    Z = np.vstack([Zs, Zt]).astype(np.float64)
    G = np.log(Z) if scale == "log" else Z
    S = (G - G.mean(0)) / G.std(0) if scale != "none" else G
    K = np.exp(-gamma * ((S[:, None] - S[None]) ** 2).sum(-1))
    m, n = len(Zs), len(Zt)
    L = np.block([[np.full((m, m), 1 / m**2), np.full((m, n), -1 / (m * n))],
                  [np.full((n, m), -1 / (m * n)), np.full((n, n), 1 / n**2)]])
    H = np.eye(m + n) - np.ones((m + n, m + n)) / (m + n)
    w, V = sl.eig(np.linalg.solve(K @ L @ K + mu * np.eye(m + n), K @ H @ K))
    order = np.argsort(-w.real)[:dim]
    return w.real[order], V.real[:, order], K, L, H


def data(seed, shift=1.0, k=2):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(M, k)) + 3.0, rng.normal(size=(N_T, k)) * 1.5 + 3.0 + shift


@pytest.fixture(scope="module")
def jitted():
    return jax.jit(tca_fit, static_argnames=("dim", "scale"))


@pytest.mark.parametrize("scale,gamma,mu", [("standardize", 1.0, 0.5), ("none", 0.3, 0.1), ("log", 2.0, 1.0)])
def test_matches_scipy_reference_under_jit(jitted, scale, gamma, mu):
    Zs, Zt = data(1)
    w_ref, V_ref, *_ = reference(Zs, Zt, DIM, mu, gamma, scale)
    with jax.enable_x64(True):
        out = jitted(jnp.asarray(Zs), jnp.asarray(Zt), dim=DIM, mu=mu, gamma=gamma, scale=scale)
    assert out.W.dtype == jnp.float64
    lam = np.asarray(out.eigenvalues)
    np.testing.assert_allclose(lam, w_ref, rtol=1e-8)
    assert np.max(sl.subspace_angles(V_ref, np.asarray(out.W))) < 1e-6
    # the public entry point (host validation + scoped float64) gives the same fit
    pub = tca(Zs, Zt, dim=DIM, mu=mu, gamma=gamma, scale=scale)
    np.testing.assert_allclose(np.asarray(pub.eigenvalues), w_ref, rtol=1e-8)
    assert np.max(sl.subspace_angles(V_ref, np.asarray(pub.W))) < 1e-6


def test_float64_from_float32_code_and_normalisation():
    assert not jax.config.jax_enable_x64  # the suite runs float32 by default, as MJX does
    Zs, Zt = data(2)
    Zs = Zs.astype(np.float32)
    fit = tca(jnp.asarray(Zs), Zt, dim=DIM)
    assert isinstance(fit, TCA) and fit.W.dtype == jnp.float64 and fit.W.shape == (M + N_T, DIM)
    assert not jax.config.jax_enable_x64  # the scope did not leak
    _, _, K, L, _ = reference(Zs.astype(np.float64), Zt, DIM, 0.5, 1.0)
    W = np.asarray(fit.W)
    np.testing.assert_allclose(W.T @ (K @ L @ K + 0.5 * np.eye(M + N_T)) @ W, np.eye(DIM), atol=1e-8)
    # transform of the training samples is W^T k(z_i), i.e. the rows of K W, in float64
    lat = fit.transform(np.vstack([Zs, Zt]))
    assert lat.dtype == jnp.float64
    np.testing.assert_allclose(np.asarray(lat), K @ W, rtol=1e-7, atol=1e-9)
    assert np.all(np.diff(np.asarray(fit.eigenvalues)) <= 0)


@settings(max_examples=15, deadline=None)
@given(shift=st.floats(0.5, 4.0), seed=st.integers(0, 10_000), angle=st.floats(0, 2 * np.pi))
@example(shift=0.5, seed=565, angle=0.0)  # the case a fresh CI run found (ratio 0.91)
def test_latent_mmd_smaller_than_raw_kernel_features(shift, seed, angle):
    """On shifted distributions, the share of the total scatter that separates the domains is
    smaller in the latent space than in the raw kernel feature space (MMD^2 / total variance).
    The ratio latent / raw is not bounded away from 1 at small shifts: a fresh hypothesis run found
    0.91 (shift 0.5, seed 565, angle 0), and 300 draws at shift 0.5 gave up to 0.90, so a margin
    like 0.9 is not a property of TCA; being smaller is."""
    Zs, _ = data(seed)
    Zt = np.random.default_rng(seed + 1).normal(size=(N_T, 2)) + 3.0
    Zt = Zt + shift * np.array([np.cos(angle), np.sin(angle)])
    fit = tca(Zs, Zt, dim=DIM)
    lat = np.asarray(fit.transform(np.vstack([Zs, Zt])))
    ls, lt = lat[:M], lat[M:]
    latent_ratio = float(mmd2(ls, lt)) / np.sum(np.var(lat, 0))
    _, _, K, L, H = reference(Zs, Zt, DIM, 0.5, 1.0)
    # RKHS features: MMD^2 = tr(KL), total variance = tr(KH) / (m + n)
    raw_ratio = np.trace(K @ L) / (np.trace(K @ H) / (M + N_T))
    assert np.trace(K @ L) > 0
    assert latent_ratio < raw_ratio


def test_latent_mmd_smaller_than_kernel_pca():
    """mu -> infinity turns TCA into kernel PCA; the finite-mu fit must separate domains less."""
    Zs, Zt = data(3, shift=2.0)
    lat = lambda f: np.asarray(f.transform(np.vstack([Zs, Zt])))
    ratio = lambda L: float(mmd2(L[:M], L[M:])) / np.sum(np.var(L, 0))
    assert ratio(lat(tca(Zs, Zt, dim=2, mu=0.5))) < 0.5 * ratio(lat(tca(Zs, Zt, dim=2, mu=1e6)))


@pytest.mark.parametrize(
    "Zs,Zt,kw,match",
    [
        (np.zeros((0, 2)), np.ones((5, 2)), {}, "empty"),
        (np.ones((5, 2)), np.zeros((0, 2)), {}, "empty"),
        (np.ones((5, 2)), np.ones((5, 3)), {}, "objective dimensions differ"),
        (np.ones(5), np.ones((5, 2)), {}, "2-D"),
        (np.random.rand(5, 2), np.random.rand(6, 2), {"dim": 11}, "dim must be"),
        (np.random.rand(5, 2), np.random.rand(6, 2), {"dim": 0}, "dim must be"),
        (np.random.rand(5, 2), np.random.rand(6, 2), {"dim": 2, "mu": 0.0}, "mu must be"),
        (np.random.rand(5, 2), np.random.rand(6, 2), {"dim": 2, "gamma": -1.0}, "gamma must be"),
        (np.random.rand(5, 2), np.full((6, 2), np.nan), {"dim": 2}, "non-finite"),
        (np.random.rand(5, 2) - 1, np.random.rand(6, 2), {"dim": 2, "scale": "log"}, "strictly positive"),
        (np.random.rand(5, 2), np.random.rand(6, 2), {"dim": 2, "scale": "minmax"}, "scale must be"),
    ],
)
def test_bad_input_raises(Zs, Zt, kw, match):
    with pytest.raises(ValueError, match=match):
        tca(Zs, Zt, **kw)


def test_transform_rejects_bad_shape_and_nan():
    Zs, Zt = data(4)
    fit = tca(Zs, Zt, dim=DIM)
    with pytest.raises(ValueError, match="shape"):
        fit.transform(np.ones((3, 3)))
    with pytest.raises(ValueError, match="non-finite"):
        fit.transform(np.array([[np.nan, 1.0]]))


def test_constant_objective_gives_finite_fit():
    """A constant objective has zero pooled std; it must not turn into NaN."""
    Zs, Zt = data(5)
    Zs[:, 1] = 2.0
    Zt[:, 1] = 2.0
    fit = tca(Zs, Zt, dim=DIM)
    assert np.all(np.isfinite(np.asarray(fit.W))) and np.all(np.isfinite(np.asarray(fit.transform(Zs))))


def test_target_mask_equals_fit_without_the_masked_rows():
    """Tr-GIGP passes its outlier mask instead of slicing (one compiled solve for any count)."""
    Zs, Zt = data(6)
    mask = np.random.default_rng(6).random(N_T) > 0.3
    Zt_bad = Zt.copy()
    Zt_bad[~mask] = 100.0  # penalty objectives of fallen gaits must not influence the fit
    masked = tca(Zs, Zt_bad, dim=DIM, target_mask=mask)
    plain = tca(Zs, Zt[mask], dim=DIM)
    assert int(masked.n_target) == int(mask.sum()) == int(plain.n_target)
    np.testing.assert_allclose(np.asarray(masked.eigenvalues), np.asarray(plain.eigenvalues), rtol=1e-9)
    Znew = np.random.default_rng(7).normal(size=(9, 2)) + 3.0
    np.testing.assert_allclose(np.asarray(masked.transform(Znew)), np.asarray(plain.transform(Znew)),
                               rtol=1e-7, atol=1e-10)
    rows = np.concatenate([np.ones(M, bool), mask])
    assert np.all(np.asarray(masked.W)[~rows] == 0)
    with pytest.raises(ValueError, match="selects no target sample"):
        tca(Zs, Zt, dim=DIM, target_mask=np.zeros(N_T, bool))


def test_float32_copy_embeds_inside_a_float32_jit():
    """The compiled es search embeds simulator objectives with fit.astype(float32)."""
    Zs, Zt = data(8)
    fit = tca(Zs, Zt, dim=DIM)
    F = np.vstack([Zs[:5], Zt[:5]]) + 0.1
    lat32 = jax.jit(lambda f, F: f.transform(F))(fit.astype(jnp.float32), jnp.asarray(F, jnp.float32))
    assert lat32.dtype == jnp.float32
    lat64 = np.asarray(fit.transform(F))
    np.testing.assert_allclose(np.asarray(lat32), lat64, rtol=1e-4, atol=1e-5 * np.abs(lat64).max())
