"""The 54-parameter sinusoidal gait (SPEC section 2, paper Section III.A).

Joint ``j`` follows ``theta_j(t) = a_j * sin(omega * t + p_j) + d_j``, clipped to the joint range.
Algorithms work in the unit box ``[0, 1]^54``; :func:`decode` maps it to physical parameters.

Layout of a decision vector ``u`` (54,)::

    u[0:18]   amplitudes a_j   in [0, (hi_j - lo_j) / 2]   (radians)
    u[18:36]  phases p_j       in [0, 2 pi)                (radians)
    u[36:54]  offsets d_j      in [lo_j, hi_j]             (radians)

Joint ``j = 3 * (leg - 1) + k`` with ``k = 0`` coxa (theta1), ``1`` femur (theta2), ``2`` tibia
(theta3), legs numbered as in :mod:`trgo_jax.robot` (1 left front, 2 right front, 3 left middle,
4 right middle, 5 left rear, 6 right rear).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

N_LEGS = 6
N_JOINTS = 18
N_PARAMS = 3 * N_JOINTS

_DEG = np.pi / 180.0
# Paper Table II, per joint of one leg (coxa, femur, tibia), degrees.
JOINT_RANGE_DEG = np.array([[-60.0, 20.0], [-20.0, 40.0], [-140.0, -85.0]])
JOINT_LO = np.tile(JOINT_RANGE_DEG[:, 0], N_LEGS) * _DEG  # (18,) radians
JOINT_HI = np.tile(JOINT_RANGE_DEG[:, 1], N_LEGS) * _DEG  # (18,) radians
AMP_MAX = (JOINT_HI - JOINT_LO) / 2.0

# Initial posture (Table II): theta1 = -60 deg except the middle legs 3 and 4 (0 deg),
# theta2 = 30 deg, theta3 = -125 deg.
INITIAL_POSTURE = np.array(
    [[0.0 if leg in (3, 4) else -60.0, 30.0, -125.0] for leg in range(1, N_LEGS + 1)]
).reshape(-1) * _DEG

# Tripod groups: {front and rear of one side, middle of the other}, half a period apart.
TRIPOD_A = (1, 4, 5)
TRIPOD_B = (2, 3, 6)


def _check_unit(u: np.ndarray | jax.Array) -> None:
    if u.shape[-1] != N_PARAMS:
        raise ValueError(f"gait vectors must have {N_PARAMS} entries in the last axis, got shape {u.shape}")


def decode(u):
    """Unit-box vectors ``(..., 54)`` -> ``(amp, phase, offset)``, each ``(..., 18)`` in radians."""
    _check_unit(u)
    xp = jnp if isinstance(u, jax.Array) else np
    amp = u[..., 0:18] * AMP_MAX
    phase = u[..., 18:36] * (2.0 * np.pi)
    offset = JOINT_LO + u[..., 36:54] * (JOINT_HI - JOINT_LO)
    return xp.asarray(amp), xp.asarray(phase), xp.asarray(offset)


def encode(amp, phase, offset) -> np.ndarray:
    """Inverse of :func:`decode` (phases are wrapped into ``[0, 2 pi)``)."""
    amp, phase, offset = (np.asarray(v, dtype=np.float64) for v in (amp, phase, offset))
    u = np.concatenate(
        [
            amp / AMP_MAX,
            np.mod(phase, 2.0 * np.pi) / (2.0 * np.pi),
            (offset - JOINT_LO) / (JOINT_HI - JOINT_LO),
        ],
        axis=-1,
    )
    if np.any(u < -1e-9) or np.any(u > 1 + 1e-9):
        raise ValueError("gait parameters outside their bounds (amplitude in [0, half range], offset in range)")
    return np.clip(u, 0.0, 1.0)


def targets(amp, phase, offset, omega: float, t, xp=jnp):
    """``a sin(omega t + p) + d`` clipped to the joint range; ``t`` broadcasts against ``(..., 18)``."""
    theta = amp * xp.sin(omega * t + phase) + offset
    return xp.clip(theta, JOINT_LO, JOINT_HI)


def tripod(
    coxa_amp_deg: float = 20.0,
    femur_amp_deg: float = 15.0,
    coxa_mid_deg: float = -25.0,
    coxa_outer_deg: float = -35.0,
    femur_deg: float = 25.0,
    tibia_deg: float = -110.0,
) -> np.ndarray:
    """The alternating-tripod template as a unit-box vector ``(54,)``.

    Group A (legs 1, 4, 5) has phase 0, group B (legs 2, 3, 6) phase pi. The femur lifts while
    ``sin(omega t + group phase) > 0``; the coxa leads it by a quarter period so that the lifted
    foot swings forward (+x) and the planted foot pushes back. The coxa's sign convention (see
    :mod:`trgo_jax.robot`) makes negative theta1 swing the front and middle feet forward and the
    rear feet backward, hence the per-leg coxa phase.
    """
    amp = np.zeros(N_JOINTS)
    phase = np.zeros(N_JOINTS)
    offset = np.zeros(N_JOINTS)
    for leg in range(1, N_LEGS + 1):
        j = 3 * (leg - 1)
        group = 0.0 if leg in TRIPOD_A else np.pi
        # +1 where increasing theta1 moves the foot towards +x (rear legs), -1 otherwise.
        s = 1.0 if leg in (5, 6) else -1.0
        amp[j] = coxa_amp_deg * _DEG
        phase[j] = group - s * np.pi / 2.0
        offset[j] = (coxa_mid_deg if leg in (3, 4) else coxa_outer_deg) * _DEG
        amp[j + 1] = femur_amp_deg * _DEG
        phase[j + 1] = group
        offset[j + 1] = femur_deg * _DEG
        amp[j + 2] = 0.0
        phase[j + 2] = 0.0
        offset[j + 2] = tibia_deg * _DEG
    return encode(amp, phase, offset)


def standing() -> np.ndarray:
    """All amplitudes zero, offsets at the initial posture of Table II: the robot must stand still."""
    return encode(np.zeros(N_JOINTS), np.zeros(N_JOINTS), INITIAL_POSTURE)


def sample(key: jax.Array, n: int, mode: str = "tripod", sigma: float = 0.15) -> np.ndarray:
    """Seeded random gaits ``(n, 54)`` in the unit box.

    ``mode="tripod"``: the tripod template plus isotropic Gaussian noise of standard deviation
    ``sigma`` in unit-box coordinates; amplitudes and offsets are clipped to ``[0, 1]``, phases
    wrap around (they are periodic). ``mode="uniform"``: uniform in the box.
    """
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n}")
    if mode == "uniform":
        return np.asarray(jax.random.uniform(key, (n, N_PARAMS)), dtype=np.float64)
    if mode != "tripod":
        raise ValueError(f"unknown sampling mode {mode!r}; allowed: 'tripod', 'uniform'")
    if not (sigma >= 0.0 and np.isfinite(sigma)):
        raise ValueError(f"sigma must be a finite non-negative number, got {sigma}")
    noise = np.asarray(jax.random.normal(key, (n, N_PARAMS)), dtype=np.float64) * sigma
    u = tripod()[None, :] + noise
    u[:, 18:36] = np.mod(u[:, 18:36], 1.0)
    return np.clip(u, 0.0, 1.0)
