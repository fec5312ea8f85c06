"""The identity latent map: Tr-GIGP's ablation without TCA (plain objective matching).

``phi(z) = (g(z) - shift) / scale``: the latent space is the scaled objectives themselves, with
the same scaling TCA applies before its kernel (``scale`` of ``tca``: pooled standardisation over
``[Zs; Zt[kept]]`` by default, ``"log"`` then standardise, or ``"none"``), so that Tr-GIGP with
``map="identity"`` differs from ``map="tca"`` only in the kernel feature map and its components.
Latent dimension = number of objectives k; ``dim``, ``mu`` and ``gamma`` play no part.
"""

from __future__ import annotations

import dataclasses
from functools import partial

import jax
import jax.numpy as jnp

from .tca import LatentMap, check_objective_pair, fit_scaling


@partial(
    jax.tree_util.register_dataclass,
    data_fields=["shift", "scale", "n_target"],
    meta_fields=["n_source", "log"],
)
@dataclasses.dataclass(frozen=True)
class IdentityMap(LatentMap):
    """``phi(z) = (g(z) - shift) / scale`` (the fields: ``LatentMap``)."""

    @property
    def dim(self) -> int:
        return self.shift.shape[0]

    def embed_scaled(self, S):
        """(M, k) already-scaled objectives -> the same (M, k) latent points."""
        return S


def identity_map(Zs, Zt, scale: str = "standardize", target_mask=None) -> IdentityMap:
    """The identity map fitted on source objectives ``Zs: (m, k)`` and target objectives
    ``Zt: (n, k)`` (``target_mask``: optional (n,) bool, the target rows the scaling uses).
    Float64 arrays; the same input errors as ``tca``."""
    Zs, Zt, target_mask = check_objective_pair(Zs, Zt, scale, target_mask)
    keep = jnp.ones(Zt.shape[0], bool) if target_mask is None else jnp.asarray(target_mask)
    with jax.enable_x64(True):
        v = jnp.concatenate([jnp.ones(Zs.shape[0], bool), keep]).astype(jnp.float64)
        _, shift, sd = fit_scaling(jnp.concatenate([jnp.asarray(Zs), jnp.asarray(Zt)]), v, scale)
        return IdentityMap(shift=shift, scale=sd, n_target=jnp.sum(keep, dtype=jnp.int32),
                           n_source=Zs.shape[0], log=scale == "log")
