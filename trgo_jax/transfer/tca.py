"""Transfer Component Analysis (Pan et al. 2011) on objective vectors, paper Algorithm 1.

Source objectives ``Zs: (m, k)`` and target objectives ``Zt: (n, k)`` are pooled into
``Z: (N, k)``, ``N = m + n``. With the Gaussian kernel ``K_ij = exp(-gamma ||z_i - z_j||^2)``,
``L = e e^T`` (``e_i = 1/m`` on source rows, ``-1/n`` on target rows, so ``L`` has the blocks
``1/m^2``, ``1/n^2``, ``-1/(mn)`` of paper Eq. 3) and ``H = I - 11^T/N``, the transfer components
are the ``d`` leading eigenvectors of ``(KLK + mu I)^-1 KHK`` (paper Eq. 4, Algorithm 1). We solve
the equivalent symmetric-definite generalised problem ``KHK w = lambda (KLK + mu I) w`` by
Cholesky reduction ``B = C C^T``, ``eigh(C^-1 A C^-T)``, ``W = C^-T V``, so the columns satisfy
``W^T (KLK + mu I) W = I`` (the normalisation; the paper's constraint ``W^T KHK W = I`` differs
from it by the column scale ``sqrt(lambda)``, which would blow up on near-zero eigenvalues).
A new point is embedded by ``phi(z) = W^T k(z)`` with ``k(z)_i = kappa(z, z_i)`` against all ``N``
training samples (paper Algorithm 3, lines 6-7).

Scaling of the objectives before the kernel (``scale``):

- ``"standardize"`` (default): subtract the pooled mean and divide by the pooled standard
  deviation of each objective, computed on ``[Zs; Zt]`` and stored, so ``transform`` uses the same
  statistics. ``gamma`` is then in units of pooled standard deviations: ``gamma = 1`` gives a kernel
  width (``1/sqrt(2 gamma)``) of 0.71 pooled standard deviations.
- ``"log"``: natural log of each objective, then standardise as above. For the hexapod's f1 = 1/Wv
  (valid values ~1-24, penalty 100) and f2 = St (~0.1-5) this removes the long right tail; it
  requires strictly positive objectives.
- ``"none"``: raw objectives, the original code's ``exp(-||a - b||^2)`` with ``gamma = 1``.

Precision: ``tca`` validates its inputs on the host and runs a jit-compiled float64 solve inside
``jax.enable_x64(True)``, a scoped switch that leaves the process-wide float32 default (MJX) alone;
the returned arrays are float64. ``transform`` does the same. ``tca_fit`` and ``embed`` are the pure
functions underneath: they trace under ``jax.jit``/``vmap`` and compute in whatever precision the
caller runs (float64 only inside an ``enable_x64`` scope; under a float32 jit they run in float32).
"""

from __future__ import annotations

import dataclasses
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np

SCALES = ("standardize", "log", "none")


@dataclasses.dataclass(frozen=True)
class LatentMap:
    """What every latent map of Tr-GIGP shares (``TCA``, ``identity.IdentityMap``): the objective
    scaling ``(g(z) - shift) / scale`` (``g = log`` or identity) before the map, and the host
    ``transform``. Subclasses are registered dataclass pytrees that define ``embed_scaled``.

    Attributes:
      shift, scale: (k,) the scaling, fitted on the pooled source and valid target objectives.
      n_target: the number of valid target samples the map was fitted on (a scalar array, so that
        fits with different outlier counts share compiled code). n_source: m.
      log: whether objectives are log-transformed before standardising.
    """

    shift: jax.Array
    scale: jax.Array
    n_target: jax.Array
    n_source: int
    log: bool

    def scale_objectives(self, F):
        """(M, k) objectives -> (M, k) in the map's scaled space (pure, jit-able)."""
        F = jnp.log(F) if self.log else F
        return (F - self.shift) / self.scale

    def embed(self, F):
        """(M, k) objectives -> (M, d) latent points (pure, jit-able; caller's precision)."""
        return self.embed_scaled(self.scale_objectives(F))

    def transform(self, F) -> jax.Array:
        """Map new objective vectors ``F: (M, k)`` to the latent space, ``(M, d)`` float64.

        Validates shape and finiteness (host arrays; a tracer is embedded as is).
        """
        if isinstance(F, jax.core.Tracer):
            return self.embed(F)
        F = np.asarray(F, dtype=np.float64)
        k = self.shift.shape[0]
        if F.ndim != 2 or F.shape[1] != k:
            raise ValueError(f"transform expects objectives of shape (M, {k}), got {F.shape}")
        _check_finite(F, "transform input", self.log)
        with jax.enable_x64(True):
            return _embed_jit(self, jnp.asarray(F))

    def astype(self, dtype):
        """The same map with arrays cast to ``dtype`` (e.g. float32 for use inside MJX code)."""
        cast = lambda a: jnp.asarray(a, dtype) if jnp.issubdtype(jnp.asarray(a).dtype, jnp.floating) else a
        return jax.tree_util.tree_map(cast, self)


@partial(
    jax.tree_util.register_dataclass,
    data_fields=["shift", "scale", "n_target", "W", "eigenvalues", "Z", "valid", "gamma"],
    meta_fields=["n_source", "log"],
)
@dataclasses.dataclass(frozen=True)
class TCA(LatentMap):
    """A fitted TCA: ``phi(z) = W^T k(z)``, kernels against all m + n training samples (the
    scaling fields: ``LatentMap``).

    Attributes:
      W: (N, d) transfer components, columns ``W^T (KLK + mu I) W = I``, eigenvalues descending.
      eigenvalues: (d,) leading generalised eigenvalues of ``KHK w = lambda (KLK + mu I) w``.
      Z: (N, k) training samples ``[Zs; Zt]`` after scaling (the kernel centres).
      valid: (N,) 1.0 for the samples the fit uses, 0.0 for masked-out target rows (which then
        play no part: zero kernel, zero weight in L and H, zero rows in W).
      gamma: kernel parameter, ``kappa(a, b) = exp(-gamma ||a - b||^2)`` on scaled objectives.
    """

    W: jax.Array
    eigenvalues: jax.Array
    Z: jax.Array
    valid: jax.Array
    gamma: jax.Array

    @property
    def dim(self) -> int:
        return self.W.shape[1]

    def embed_scaled(self, S):
        """(M, k) already-scaled objectives -> (M, d) latent points (pure, jit-able)."""
        return (_gaussian(S, self.Z, self.gamma) * self.valid) @ self.W


def _gaussian(A, B, gamma):
    """(p, k), (q, k) -> (p, q) ``exp(-gamma ||a - b||^2)``, distances clipped at 0."""
    d2 = jnp.sum(A * A, 1)[:, None] + jnp.sum(B * B, 1)[None, :] - 2.0 * A @ B.T
    return jnp.exp(-gamma * jnp.maximum(d2, 0.0))


def fit_scaling(Z, valid, scale: str):
    """The objective scaling of ``scale`` (see module doc) fitted on the valid rows of the pooled
    ``Z: (N, k)`` (``valid``: (N,) 0/1 weights). Returns ``(S (N, k) scaled, shift (k,), scale (k,))``."""
    G = jnp.log(Z) if scale == "log" else Z
    if scale == "none":
        shift = jnp.zeros(Z.shape[1], Z.dtype)
        sd = jnp.ones(Z.shape[1], Z.dtype)
    else:
        w = valid[:, None] / jnp.sum(valid)
        shift = jnp.sum(w * G, 0)
        sd = jnp.sqrt(jnp.sum(w * (G - shift) ** 2, 0))
        # a constant objective carries no information; leave it unscaled instead of dividing by 0
        sd = jnp.where(sd > 0, sd, 1.0)
    return (G - shift) / sd, shift, sd


def tca_fit(Zs, Zt, dim: int = 20, mu: float = 0.5, gamma: float = 1.0, scale: str = "standardize",
            target_mask=None) -> TCA:
    """Pure TCA solve (no validation); jit with ``static_argnames=("dim", "scale")``.

    ``target_mask``: optional (n,) bool; False rows of ``Zt`` are left out of the fit exactly as if
    they were absent (their values must still be finite, and positive for ``scale="log"``), so one
    compiled solve serves any number of outliers. Computes in the dtype of its inputs under the
    caller's x64 setting. Use ``tca`` from host code.
    """
    m, n = Zs.shape[0], Zt.shape[0]
    Z = jnp.concatenate([Zs, Zt], 0)
    tmask = jnp.ones((n,), bool) if target_mask is None else jnp.asarray(target_mask, bool)
    v = jnp.concatenate([jnp.ones((m,), bool), tmask]).astype(Z.dtype)  # (N,) valid rows
    n_valid = jnp.sum(tmask).astype(Z.dtype)
    S, shift, sd = fit_scaling(Z, v, scale)
    N = m + n
    K = _gaussian(S, S, gamma) * v[:, None] * v[None, :]
    e = jnp.concatenate([jnp.full((m,), 1.0 / m, Z.dtype), tmask.astype(Z.dtype) / n_valid])
    e = e * jnp.concatenate([jnp.ones((m,), Z.dtype), -jnp.ones((n,), Z.dtype)])
    Ke = K @ e
    KLK = jnp.outer(Ke, Ke)  # K L K with L = e e^T
    Kv = K @ v
    KHK = K @ K - jnp.outer(Kv, Kv) / jnp.sum(v)  # H = I - v v^T / N_valid on the valid rows
    KHK = 0.5 * (KHK + KHK.T)
    B = KLK + mu * jnp.eye(N, dtype=K.dtype)
    C = jnp.linalg.cholesky(B)
    # M = C^-1 KHK C^-T, symmetric
    Y = jax.scipy.linalg.solve_triangular(C, KHK, lower=True)
    M = jax.scipy.linalg.solve_triangular(C, Y.T, lower=True)
    M = 0.5 * (M + M.T)
    lam, V = jnp.linalg.eigh(M)
    lam, V = lam[::-1][:dim], V[:, ::-1][:, :dim]
    W = jax.scipy.linalg.solve_triangular(C.T, V, lower=False) * v[:, None]
    # fix each column's sign (largest-magnitude entry positive) so fits are reproducible
    idx = jnp.argmax(jnp.abs(W), 0)
    W = W * jnp.sign(W[idx, jnp.arange(W.shape[1])])
    return TCA(
        W=W,
        eigenvalues=lam,
        Z=S,
        valid=v,
        shift=shift,
        scale=sd,
        gamma=jnp.asarray(gamma, K.dtype),
        n_source=m,
        n_target=jnp.sum(tmask, dtype=jnp.int32),
        log=scale == "log",
    )


_tca_jit = jax.jit(tca_fit, static_argnames=("dim", "scale"))
_embed_jit = jax.jit(lambda t, F: t.embed(F))


def _check_finite(Z, name, log):
    if not np.all(np.isfinite(Z)):
        raise ValueError(f"{name} contains non-finite values (NaN or inf)")
    if log and np.any(Z <= 0):
        raise ValueError(f"scale='log' needs strictly positive objectives; {name} has values <= 0")


def check_objective_pair(Zs, Zt, scale: str, target_mask=None):
    """Host validation of the inputs of a latent-map fit: source ``Zs: (m, k)`` and target
    ``Zt: (n, k)`` objectives, ``scale`` and the (n,) bool ``target_mask``. Returns float64
    ``Zs``, ``Zt`` and the mask as numpy arrays (mask None stays None)."""
    Zs = np.asarray(Zs, dtype=np.float64)
    Zt = np.asarray(Zt, dtype=np.float64)
    for name, Z in (("Zs (source)", Zs), ("Zt (target)", Zt)):
        if Z.ndim != 2:
            raise ValueError(f"{name} must be a 2-D array (samples, objectives), got shape {Z.shape}")
        if Z.shape[0] == 0:
            raise ValueError(f"{name} is empty: TCA needs at least one sample per domain")
    if Zs.shape[1] != Zt.shape[1]:
        raise ValueError(
            f"source and target objective dimensions differ: Zs has {Zs.shape[1]} objectives, "
            f"Zt has {Zt.shape[1]}"
        )
    if scale not in SCALES:
        raise ValueError(f"scale must be one of {SCALES}, got {scale!r}")
    if target_mask is not None:
        target_mask = np.asarray(target_mask)
        if target_mask.dtype != bool or target_mask.shape != (Zt.shape[0],):
            raise ValueError(f"target_mask must be a ({Zt.shape[0]},) bool array, got {target_mask.dtype} {target_mask.shape}")
        if not target_mask.any():
            raise ValueError("target_mask selects no target sample: TCA needs at least one per domain")
    _check_finite(Zs, "Zs (source)", scale == "log")
    _check_finite(Zt, "Zt (target)", scale == "log")
    return Zs, Zt, target_mask


def tca(Zs, Zt, dim: int = 20, mu: float = 0.5, gamma: float = 1.0, scale: str = "standardize",
        target_mask=None) -> TCA:
    """Fit TCA on source objectives ``Zs: (m, k)`` and target objectives ``Zt: (n, k)``.

    Args:
      dim: latent dimension d (paper: 20); needs ``d < m + n`` (``KHK`` has rank at most m+n-1).
      mu: trade-off coefficient (paper: 0.5), must be > 0.
      gamma: Gaussian kernel parameter on the scaled objectives, > 0.
      scale: ``"standardize"`` (default), ``"log"`` or ``"none"`` (paper's raw kernel); see module doc.
      target_mask: optional (n,) bool, the target rows to use (the rest are ignored exactly, with
        the same compiled solve for any count; Tr-GIGP passes its non-outlier mask here).

    Returns a ``TCA`` with float64 arrays. Raises ``ValueError`` for empty inputs, mismatched
    objective dimensions, non-finite values, ``dim`` out of range or bad parameters.
    """
    Zs, Zt, target_mask = check_objective_pair(Zs, Zt, scale, target_mask)
    n_t = Zt.shape[0] if target_mask is None else int(target_mask.sum())
    N = Zs.shape[0] + n_t
    if not (isinstance(dim, (int, np.integer)) and 1 <= dim < N):
        raise ValueError(
            f"dim must be an integer with 1 <= dim < m + n = {N} (m={Zs.shape[0]} source, "
            f"n={n_t} target samples), got {dim!r}"
        )
    if not mu > 0:
        raise ValueError(f"mu must be > 0 (it makes KLK + mu I positive definite), got {mu}")
    if not gamma > 0:
        raise ValueError(f"gamma must be > 0, got {gamma}")
    with jax.enable_x64(True):
        mask = None if target_mask is None else jnp.asarray(target_mask)
        out = _tca_jit(jnp.asarray(Zs), jnp.asarray(Zt), dim=int(dim), mu=float(mu), gamma=float(gamma),
                       scale=scale, target_mask=mask)
        if not bool(jnp.all(jnp.isfinite(out.W))):
            raise FloatingPointError("TCA produced non-finite components (ill-conditioned kernel)")
    return out


def mmd2(latent_source, latent_target):
    """Squared MMD between two embedded samples: ``||mean(phi_s) - mean(phi_t)||^2`` (pure)."""
    return jnp.sum((jnp.mean(latent_source, 0) - jnp.mean(latent_target, 0)) ** 2)
