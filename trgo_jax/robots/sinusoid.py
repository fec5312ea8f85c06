"""Sinusoidal open-loop gaits over ``J`` hinge joints (paper Section III.A).

Joint ``j`` follows ``theta_j(t) = a_j * sin(omega * t + p_j) + d_j``, clipped to the joint range
``[lo_j, hi_j]``. Algorithms work in the unit box ``[0, 1]^(3 J)``; :meth:`SinusoidalGait.decode`
maps it to physical parameters. Layout of a decision vector ``u (3 J,)``::

    u[0:J]     amplitudes a_j   in [0, (hi_j - lo_j) / 2]   (radians)
    u[J:2J]    phases p_j       in [0, 2 pi)                (radians)
    u[2J:3J]   offsets d_j      in [lo_j, hi_j]             (radians)
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

SAMPLE_MODES = ("template", "uniform")


@dataclasses.dataclass(frozen=True, eq=False)
class SinusoidalGait:
    """The gait space of one robot: joint ranges ``lo, hi (J,)`` in radians, in actuator order."""

    lo: np.ndarray
    hi: np.ndarray

    @classmethod
    def per_leg(cls, range_deg, n_legs: int) -> SinusoidalGait:
        """The gait of ``n_legs`` legs alike: ``range_deg (K, 2)`` the (lo, hi) degrees of one
        leg's K joints, joint ``j = K * (leg - 1) + k`` in actuator order."""
        range_deg = np.asarray(range_deg, np.float64)
        deg = np.pi / 180.0
        return cls(np.tile(range_deg[:, 0], n_legs) * deg, np.tile(range_deg[:, 1], n_legs) * deg)

    @property
    def n_joints(self) -> int:
        return int(self.lo.shape[0])

    @property
    def n_params(self) -> int:
        return 3 * self.n_joints

    @property
    def amp_max(self) -> np.ndarray:
        return (self.hi - self.lo) / 2.0

    def check(self, u) -> None:
        if u.shape[-1] != self.n_params:
            raise ValueError(f"gait vectors must have {self.n_params} entries in the last axis, got shape {u.shape}")

    def decode(self, u):
        """Unit-box vectors ``(..., 3 J)`` -> ``(amp, phase, offset)``, each ``(..., J)`` in radians."""
        self.check(u)
        J = self.n_joints
        xp = jnp if isinstance(u, jax.Array) else np
        amp = u[..., 0:J] * self.amp_max
        phase = u[..., J:2 * J] * (2.0 * np.pi)
        offset = self.lo + u[..., 2 * J:3 * J] * (self.hi - self.lo)
        return xp.asarray(amp), xp.asarray(phase), xp.asarray(offset)

    def encode(self, amp, phase, offset) -> np.ndarray:
        """Inverse of :meth:`decode` (phases are wrapped into ``[0, 2 pi)``)."""
        amp, phase, offset = (np.asarray(v, dtype=np.float64) for v in (amp, phase, offset))
        u = np.concatenate(
            [amp / self.amp_max, np.mod(phase, 2.0 * np.pi) / (2.0 * np.pi), (offset - self.lo) / (self.hi - self.lo)],
            axis=-1,
        )
        if np.any(u < -1e-9) or np.any(u > 1 + 1e-9):
            raise ValueError("gait parameters outside their bounds (amplitude in [0, half range], offset in range)")
        return np.clip(u, 0.0, 1.0)

    def joint_targets(self, amp, phase, offset, omega: float, t, xp=jnp):
        """``a sin(omega t + p) + d`` clipped to the joint range; ``t`` broadcasts against ``(..., J)``."""
        theta = amp * xp.sin(omega * t + phase) + offset
        return xp.clip(theta, self.lo, self.hi)

    def targets(self, u, t, omega: float, xp=jnp):
        """Servo targets ``(..., J)`` of unit-box gaits ``u (..., 3 J)`` at times ``t`` (s), which
        broadcast against ``u``'s leading axes (numpy or jax.numpy, ``xp``)."""
        amp, phase, offset = self.decode(u)
        return self.joint_targets(amp, phase, offset, omega, xp.asarray(t)[..., None], xp=xp)

    def sample(self, key: jax.Array, n: int, template: np.ndarray, mode: str = "template",
               sigma: float = 0.15) -> np.ndarray:
        """Seeded random gaits ``(n, 3 J)`` in the unit box.

        ``mode="template"``: ``template`` plus isotropic Gaussian noise of standard deviation
        ``sigma`` in unit-box coordinates; amplitudes and offsets are clipped to ``[0, 1]``,
        phases wrap around (they are periodic). ``mode="uniform"``: uniform in the box."""
        if n < 0:
            raise ValueError(f"n must be >= 0, got {n}")
        if mode == "uniform":
            return np.asarray(jax.random.uniform(key, (n, self.n_params)), dtype=np.float64)
        if mode != "template":
            raise ValueError(f"unknown sampling mode {mode!r}; allowed: {', '.join(map(repr, SAMPLE_MODES))}")
        if not (sigma >= 0.0 and np.isfinite(sigma)):
            raise ValueError(f"sigma must be a finite non-negative number, got {sigma}")
        noise = np.asarray(jax.random.normal(key, (n, self.n_params)), dtype=np.float64) * sigma
        u = template[None, :] + noise
        J = self.n_joints
        u[:, J:2 * J] = np.mod(u[:, J:2 * J], 1.0)
        return np.clip(u, 0.0, 1.0)
