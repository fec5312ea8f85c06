"""The two objectives, both minimised (paper Eqs. (wv) and (st1)-(st3)).

Inputs are the IMU/torso samples of one episode taken at 100 Hz, the same arrays for every
backend, so that the objectives themselves cannot differ between backends:

- ``pos (S, 3)``: torso (IMU site) position, world frame, metres;
- ``quat (S, 4)``: torso orientation (w, x, y, z);
- ``acc (S, 3)``: accelerometer reading in the IMU frame, m/s^2 (gravity included, as a real IMU);
- ``touch (S, 1 + feet)``: contact counts, every robot-terrain contact, then each foot's (a
  robot's ``sensors.touch``, :class:`trgo_jax.robots.SensorLayout`);
- ``p0 (3,)``: the torso position at t = 0.

Definitions:

- ``Wv = zeta_s * fs + zeta_q * fq`` if ``dX . V* > MIN_PROGRESS`` (1 mm), else ``-1`` (the paper's value for a
  reversed walk). ``dX`` is the horizontal displacement over the episode, ``fs = |dX| / T``,
  ``fq = exp(-dtheta^2)``, ``dtheta`` the angle between ``dX`` and ``V*``; ``zeta_s = zeta_q = 0.5``.
- ``f1 = 1 / Wv``; a reversed walk or a fall gets ``f1 = penalty`` (default 100: every valid
  ``1/Wv`` is below ``1 / (0.5 e^(-pi^2/4)) ~ 23.6``), since the paper's ``-1`` would be the best
  value under minimisation.
- ``St = (Fx + Fy + Fz) / 50 + G`` with ``Fk`` the standard deviation of the acceleration along
  IMU axis ``k`` and ``G = RMS(roll) + RMS(pitch)`` (radians). ``f2 = St``; a fall gets
  ``f2 = penalty``. A reversed (but upright) walk keeps its ``St``.
- A fall is the paper's "rolls over": the torso tilted more than ``fall_tilt_deg`` (default
  ``FALL_TILT_DEG`` = 60 deg) from upright at any sample, or a blow-up: a non-finite sample, or a
  torso jump of more than ``MAX_SAMPLE_JUMP`` between two samples (C MuJoCo resets a simulation
  that becomes unstable instead of returning NaN). Every robot geom collides with the terrain
  (:mod:`trgo_jax.robots`), so a torso resting on a rock is physics, not a fall: a high-centred
  robot simply makes no progress.
- ``reached``: ``dX . V* >= target_distance`` (default ``TARGET_SPEED * T`` = 0.5 m in 5 s), the
  paper's target point ahead; ``success`` = reached, not fallen and not reversed ("navigating
  through the terrain to the target point").
- ``stuck``: progress along ``V*`` over the last ``STUCK_WINDOW`` of the episode below
  ``STUCK_SPEED`` times that window's length (a robot caught on a rock or in a hollow).
- ``body_contact``: the fraction of samples at which a part other than a foot (torso, leg
  segments) touched the terrain (the robot's contact sensors: all robot contacts minus the feet's).

Everything is ``jax.numpy`` and vmaps over individuals; non-finite samples are replaced by zeros
before any arithmetic, so no NaN reaches the objectives.
"""

from __future__ import annotations

import dataclasses
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

ZETA_S = 0.5
ZETA_Q = 0.5
ST_SCALING = 50.0
DEFAULT_PENALTY = 100.0
FALL_TILT_DEG = 60.0  # deg, the default roll-over tilt (a robot may set its own)
TARGET_SPEED = 0.1  # m/s, default success distance per second of episode
# Progress along V* below this (m) counts as not walking forward: it keeps a robot that stands
# still from flipping between "forward" and "reversed" on round-off (the paper's dX . V* > 0).
MIN_PROGRESS = 1e-3
# A torso jump larger than this between two 10 ms samples (10 m/s) is not physics: it is C
# MuJoCo's instability guard resetting the state (mjWARN_BADQACC), which counts as a blow-up.
MAX_SAMPLE_JUMP = 0.1  # m
# stuck: less than STUCK_SPEED of progress along V* over the last STUCK_WINDOW of the episode
STUCK_WINDOW = 0.4  # fraction of the episode
STUCK_SPEED = 0.01  # m/s


class Metrics(NamedTuple):
    """Per-individual results; each field has the batch shape of the input."""

    f1: jax.Array
    f2: jax.Array
    wv: jax.Array
    fs: jax.Array
    dtheta: jax.Array
    dx: jax.Array
    dy: jax.Array
    displacement: jax.Array
    st: jax.Array
    fell: jax.Array
    reversed: jax.Array
    reached: jax.Array
    success: jax.Array
    stuck: jax.Array
    body_contact: jax.Array


BOOL_METRICS = ("fell", "reversed", "reached", "success", "stuck")
"""The flags among :class:`Metrics`' fields (the others are floats)."""

OBJECTIVES = ("f1", "f2")
"""The objectives, in the column order of :attr:`Evaluation.F`."""


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Evaluation:
    """What an evaluator returns for gaits ``X (N, D)``: objectives ``F (N, 2)`` (``f1, f2``,
    minimised) and ``metrics``, a dict of ``(N,)`` arrays (the other fields of :class:`Metrics`).

    One type for both paths: jax arrays from a traced evaluation (``Evaluator.fn``, a pytree that
    passes through ``jit``/``vmap``/``scan``), numpy from a host call (``Evaluator.__call__``; ``F``
    float64). It unpacks and indexes as the pair ``(F, metrics)``; ``evaluation.f1``,
    ``evaluation.fell``, ... read one objective column or metric."""

    F: Any
    metrics: dict

    @classmethod
    def of(cls, m: Metrics) -> "Evaluation":
        """The evaluation of per-individual :class:`Metrics` (traceable)."""
        d = m._asdict()
        return cls(jnp.stack([d.pop(k) for k in OBJECTIVES], axis=-1), d)

    def to_numpy(self) -> "Evaluation":
        """The same evaluation on the host: ``F`` float64, metrics numpy arrays."""
        return Evaluation(np.asarray(self.F, np.float64), {k: np.asarray(v) for k, v in self.metrics.items()})

    # the pair (F, metrics): unpacks and indexes like one
    def __iter__(self):
        return iter((self.F, self.metrics))

    def __len__(self) -> int:
        return 2

    def __getitem__(self, i):
        return (self.F, self.metrics)[i]

    def __getattr__(self, name: str):
        fields = self.__dict__
        if name in OBJECTIVES and "F" in fields:
            return fields["F"][..., OBJECTIVES.index(name)]
        if name in fields.get("metrics", ()):
            return fields["metrics"][name]
        raise AttributeError(f"{type(self).__name__!r} has no field, objective or metric {name!r}")


def roll_pitch(quat: jax.Array) -> tuple[jax.Array, jax.Array]:
    """Roll (about x) and pitch (about y) in radians from (w, x, y, z) quaternions (ZYX Euler)."""
    w, x, y, z = quat[..., 0], quat[..., 1], quat[..., 2], quat[..., 3]
    roll = jnp.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = jnp.arcsin(jnp.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    return roll, pitch


def evaluate_samples(
    pos: jax.Array,
    quat: jax.Array,
    acc: jax.Array,
    touch: jax.Array,
    p0: jax.Array,
    episode_s: float,
    penalty: float = DEFAULT_PENALTY,
    target_dir: tuple[float, float] = (1.0, 0.0),
    target_distance: float | None = None,
    fall_tilt_deg: float = FALL_TILT_DEG,
) -> Metrics:
    """Objectives and metrics of one episode (vmap it over individuals).

    ``pos (S, 3)``, ``quat (S, 4)``, ``acc (S, 3)`` as in the module doc; ``touch (S, 1 + feet)``:
    the contact counts (all robot contacts, then each foot's)."""
    finite = (jnp.all(jnp.isfinite(pos)) & jnp.all(jnp.isfinite(quat)) & jnp.all(jnp.isfinite(acc))
              & jnp.all(jnp.isfinite(touch)))
    pos = jnp.where(jnp.isfinite(pos), pos, 0.0)
    quat = jnp.where(jnp.isfinite(quat), quat, jnp.array([1.0, 0.0, 0.0, 0.0], pos.dtype))
    acc = jnp.where(jnp.isfinite(acc), acc, 0.0)
    touch = jnp.where(jnp.isfinite(touch), touch, 0.0)

    # Fall: the torso's z axis tilted past fall_tilt_deg (rolled over), or a blow-up.
    up_z = 1.0 - 2.0 * (quat[:, 1] ** 2 + quat[:, 2] ** 2)
    tilted = jnp.any(up_z < np.cos(np.deg2rad(fall_tilt_deg)))
    steps = jnp.diff(jnp.concatenate([p0[None, :], pos]), axis=0)
    jumped = jnp.any(jnp.linalg.norm(steps, axis=-1) > MAX_SAMPLE_JUMP)
    fell = tilted | ~finite | jumped

    # Walking velocity, Eq. (wv).
    v = jnp.asarray(target_dir, pos.dtype)
    v = v / jnp.linalg.norm(v)
    d_xy = pos[-1, :2] - p0[:2]
    dist = jnp.linalg.norm(d_xy)
    along = d_xy @ v
    fs = dist / episode_s
    cosang = jnp.clip(along / jnp.maximum(dist, 1e-12), -1.0, 1.0)
    dtheta = jnp.arccos(cosang)
    fq = jnp.exp(-dtheta**2)
    forward = along > MIN_PROGRESS
    wv = jnp.where(forward, ZETA_S * fs + ZETA_Q * fq, -1.0)
    valid = forward & ~fell
    f1 = jnp.where(valid, 1.0 / jnp.where(forward, wv, 1.0), penalty)

    # Stability, Eqs. (st1)-(st3): population standard deviation of each acceleration axis
    # (centred first: Eq. (st1)'s E[a^2] - E[a]^2 cancels catastrophically in float32 with gravity).
    f_acc = jnp.sqrt(jnp.mean((acc - jnp.mean(acc, axis=0)) ** 2, axis=0))
    roll, pitch = roll_pitch(quat)
    g = jnp.sqrt(jnp.mean(roll**2)) + jnp.sqrt(jnp.mean(pitch**2))
    st = jnp.sum(f_acc) / ST_SCALING + g
    f2 = jnp.where(fell, penalty, st)

    goal = TARGET_SPEED * episode_s if target_distance is None else target_distance
    reached = along >= goal
    n = pos.shape[0]
    w = max(1, int(round(STUCK_WINDOW * n)))  # samples in the window (static)
    start = pos[n - w - 1, :2] if w < n else p0[:2]
    stuck = (pos[-1, :2] - start) @ v < STUCK_SPEED * STUCK_WINDOW * episode_s
    body_contact = jnp.mean((touch[:, 0] - jnp.sum(touch[:, 1:], axis=1)) > 0.5)
    return Metrics(
        f1=f1, f2=f2, wv=wv, fs=fs, dtheta=dtheta, dx=d_xy[0], dy=d_xy[1], displacement=dist,
        st=st, fell=fell, reversed=~forward, reached=reached, success=valid & reached, stuck=stuck,
        body_contact=body_contact,
    )
