"""The evaluator interface shared by every backend."""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any, Callable

import jax
import numpy as np

from trgo_jax import objectives
from trgo_jax.objectives import Evaluation
from trgo_jax.robots import DEFAULT_ROBOT, Robot, get_robot
from trgo_jax.sim.backend import Backend
from trgo_jax.sim.episode import SAMPLE_HZ, Episode

BACKENDS = ("auto", "mjx", "native")
IMPLS = ("auto", "jax", "warp")  # MJX's implementations (backend mjx); see pick_impl
COLLIDERS = ("auto", "exact", "proxies")  # physics option collider; see pick_collider
# the shortest episode, two IMU samples: the objectives take standard deviations and the stuck
# test compares the last 40 % of the samples with the rest
MIN_EPISODE_S = 0.02
# Decision vectors within this of the unit box are clipped into it (float round-off of a
# variation operator, a float32 round trip), farther ones refused.
BOX_TOLERANCE = 1e-6

# Solver settings. MuJoCo's defaults (100 iterations, 50 line-search) are the reference physics.
# On a GPU, MJX pays for every iteration of every world (vmapped while loops run to the slowest),
# so its default is the cheapest setting whose objectives rank like the reference on every named
# terrain: Spearman of f1 and f2 over 256 random 5 s gaits, C MuJoCo
# (benchmarks/results/throughput-cpu-2core-solvers.md): 8 iterations give >= 0.9995 on E0, E1,
# E2; 4:8 drops to 0.89 (f1) on the rocks of E2, 2:4 to 0.73. The line search is a scan of
# exactly ls_iterations steps under vmap (its lax.cond becomes a select), so its cap is paid in
# full: 8:8 gives bit-identical objectives to 8:16 on E1 and E2 (128 random 5 s gaits; 8:5 still
# ranks them identically, 8:4 does not; benchmarks/results/fidelity-cpu-2core-mjx-settings.md).
REFERENCE_SOLVER = (100, 50)
MJX_GPU_SOLVER = (8, 8)


def pick_backend(backend: str = "auto") -> str:
    """``auto``: MJX on an accelerator, C MuJoCo (``native``) on CPU, as measured by
    ``benchmarks.throughput`` (native is several times faster than MJX on CPU)."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; allowed: {', '.join(BACKENDS)}")
    if backend != "auto":
        return backend
    return "mjx" if jax.default_backend() in ("gpu", "cuda", "rocm", "tpu") else "native"


def pick_impl(impl: str = "auto", backend: str = "mjx", *, device_kind: str | None = None,
              warp_installed: bool | None = None) -> str:
    """MJX's implementation for ``backend``: ``"jax"`` or ``"warp"``.

    ``auto``: MuJoCo Warp on an NVIDIA GPU where ``warp-lang`` is installed (the ``warp`` extra),
    MJX-JAX everywhere else. Warp is the fastest measured there: 4.5x MJX-JAX on one terrain at
    batch 16384 on an H100, and about 4x in the pooled sweep of the failure study on an H200
    (``docs/simulation.md``); on a CPU, ``native`` is the backend ``auto`` picks, and MJX-JAX
    stays the ``mjx`` implementation. ``native`` has no implementation choice (``"jax"`` is
    returned, as cells record it). ``device_kind`` (default: JAX's first device's) and
    ``warp_installed`` (default: whether ``warp`` imports) let the choice be checked anywhere.
    """
    if impl not in IMPLS:
        raise ValueError(f"impl (mjx only) must be one of {', '.join(IMPLS)}, got {impl!r}")
    if backend == "native":
        if impl == "warp":
            raise ValueError("impl='warp' is an mjx implementation; backend 'native' has none (allowed: auto, jax)")
        return "jax"
    if impl != "auto":
        return impl
    if device_kind is None:
        dev = jax.devices()[0]
        device_kind = dev.device_kind if dev.platform == "gpu" else dev.platform
    if warp_installed is None:
        import importlib.util

        warp_installed = importlib.util.find_spec("warp") is not None
    return "warp" if warp_installed and "nvidia" in device_kind.lower() else "jax"


def pick_collider(collider: str = "auto", *, backend: str = "native", impl: str = "jax",
                  contact: str = "body") -> str:
    """Which geoms carry the robot's terrain contact (the physics option ``collider``): ``"exact"``,
    the robot's own, or ``"proxies"``, spheres in place of its capsules and boxes
    (:mod:`trgo_jax.robots.proxies`).

    ``auto``: proxies for MJX-JAX (``backend="mjx"``, ``impl="jax"``) with the whole body in
    contact, whose heightfield collider tests every prism of a geom's square subgrid, near the
    ground or not (what each costs and how it ranks gaits: docs/simulation.md); the exact geoms for
    C MuJoCo and MuJoCo Warp, which prune prisms by bounding box, and for the feet-only model (its
    feet are spheres already). An explicit choice is kept on every backend."""
    if collider not in COLLIDERS:
        raise ValueError(f"collider must be one of {', '.join(COLLIDERS)}, got {collider!r}")
    if collider != "auto":
        return collider
    return "proxies" if backend == "mjx" and impl == "jax" and contact == "body" else "exact"


@dataclasses.dataclass
class Evaluator:
    """``F, metrics = ev(X)``: an :class:`~trgo_jax.objectives.Evaluation` of gaits of ``robot``.

    ``X``: ``(N, n_params)`` in ``[0, 1]``. ``F``: ``(N, 2)`` float64, ``(f1, f2)`` minimised.
    ``metrics``: dict of ``(N,)`` arrays ``wv, fs, dtheta, dx, dy, displacement, st, fell,
    reversed, reached, success, stuck, body_contact`` (see :mod:`trgo_jax.objectives`).

    ``simulator``: the backend's :class:`~trgo_jax.sim.backend.Backend` (its batch, sensor rollout
    and pure function; calls through it are not counted).
    ``jittable``: when true, ``fn`` is a pure JAX function ``X -> Evaluation`` (jax arrays) of the
    same physics that can be used inside ``jit``/``scan`` (a whole generation as one program).
    ``n_evals`` counts the simulations run through ``__call__``; ``sim_seconds`` their wall time.
    """

    terrain: Any
    backend: str
    episode_s: float
    omega: float
    penalty: float
    solver: tuple[int, int]
    simulator: Backend
    robot: Robot = dataclasses.field(default_factory=get_robot)
    n_evals: int = 0
    sim_seconds: float = 0.0
    impl: str = "jax"  # mjx: MJX's implementation ("jax" or "warp")
    collider: str = "exact"  # which geoms carry the terrain contact: "exact" or "proxies" (pick_collider)

    @property
    def fn(self) -> Callable[[jax.Array], Evaluation] | None:
        return self.simulator.fn

    @property
    def model(self):
        """The compiled ``mujoco.MjModel``."""
        return self.simulator.model

    @property
    def episode(self) -> Episode:
        """The static episode settings."""
        return self.simulator.episode

    @property
    def steps_per_episode(self) -> int:
        return self.simulator.episode.steps

    @property
    def jittable(self) -> bool:
        return self.fn is not None

    @property
    def n_params(self) -> int:
        """Decision vector length of the robot's gaits."""
        return self.robot.n_params

    def validate(self, X) -> np.ndarray:
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != self.n_params:
            raise ValueError(f"decision vectors must have shape (N, {self.n_params}), got {X.shape}")
        if X.shape[0] == 0:
            raise ValueError("decision vectors: empty batch (N = 0)")
        if not np.all(np.isfinite(X)):
            bad = np.argwhere(~np.isfinite(X))[0]
            raise ValueError(f"decision vectors must be finite; X[{bad[0]}, {bad[1]}] = {X[tuple(bad)]}")
        lo, hi = X.min(), X.max()
        if lo < -BOX_TOLERANCE or hi > 1.0 + BOX_TOLERANCE:
            i, j = np.unravel_index(np.argmax(np.maximum(-X, X - 1.0)), X.shape)
            raise ValueError(f"decision vectors must lie in the unit box [0, 1] (to within {BOX_TOLERANCE:g}); "
                             f"X[{i}, {j}] = {X[i, j]:.9g}")
        return np.clip(X, 0.0, 1.0) if lo < 0.0 or hi > 1.0 else X

    def trajectory(self, X) -> dict[str, np.ndarray]:
        """Torso samples of gaits ``X (N, n_params)`` at 100 Hz: ``t (S,)`` s, ``pos (N, S, 3)`` m,
        ``quat (N, S, 4)`` (w, x, y, z), ``acc (N, S, 3)`` m/s^2. Not counted in ``n_evals``
        (used for replay, plots and backend parity)."""
        X = self.validate(X)
        s = self.simulator.sensors(X)
        t = (np.arange(s.shape[1]) + 1) / SAMPLE_HZ
        layout = self.robot.sensors
        return {"t": t, "pos": s[..., layout.pos], "quat": s[..., layout.quat], "acc": s[..., layout.acc]}

    def __call__(self, X) -> Evaluation:
        X = self.validate(X)
        t0 = time.perf_counter()
        out = self.simulator.run(X).to_numpy()
        self.sim_seconds += time.perf_counter() - t0
        self.n_evals += X.shape[0]
        return out


def _positive(name: str, value, unit: str) -> float:
    """``value`` as a positive finite float, or a ValueError naming ``name``."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if not ok or not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a positive number of {unit}, got {value!r}")
    return float(value)


def make_evaluator(
    terrain,
    *,
    backend: str = "auto",
    episode_s: float = 5.0,
    omega: float = 2.0 * math.pi,
    penalty: float = objectives.DEFAULT_PENALTY,
    solver_iterations: int | None = None,
    ls_iterations: int | None = None,
    target_distance: float | None = None,
    nthread: int | None = None,
    chunk: int | None = None,
    timestep: float | None = None,
    physics: dict | None = None,
    unroll: int = 1,
    impl: str = "auto",
    fall_tilt_deg: float | None = None,
    robot: str | Robot = DEFAULT_ROBOT,
) -> Evaluator:
    """An evaluator of ``robot``'s gaits on ``terrain`` (a name, a path or a :class:`Terrain`).

    ``robot``: a registered name (:func:`trgo_jax.robots.robot_names`, default the hexapod) or a
    :class:`trgo_jax.robots.Robot`; the decision vectors are its (``Evaluator.n_params``).

    ``episode_s``: episode length T (s); ``omega``: gait frequency (rad/s, default 1 Hz);
    ``penalty``: objectives of failed individuals. Solver iterations default to MuJoCo's
    (100, 50) for ``native`` and on CPU, and to ``MJX_GPU_SOLVER`` for ``mjx`` on an accelerator.
    ``target_distance``: m along +x that counts as reaching the target (default 0.1 m/s x T).
    ``fall_tilt_deg``: torso tilt (deg) that counts as rolled over (default: the robot's, 60 for
    the hexapod).
    ``nthread`` (native): threads of ``mujoco.rollout`` (default: all cores).
    ``chunk``: individuals per rollout call (bounds memory). ``timestep``: physics step (s,
    default the robot's); it must divide the 10 ms sampling period. ``physics``: extra options of
    the robot's ``build_model`` (its ``physics_options``; the hexapod's: ``contact`` "body" or
    "feet", ``collider`` "auto", "exact" or "proxies" (:func:`pick_collider`; default auto:
    sphere proxies on MJX-JAX, the exact geoms elsewhere), ``solver``, ``cone``, ``joint_limits``,
    ``foot_radius``, ``max_contacts``) for speed and fidelity studies. ``unroll`` (``mjx``): loop unrolling of the
    rollout, a speed study.
    ``impl`` (``mjx``): MJX's implementation, ``"jax"``, ``"warp"`` (MuJoCo Warp through MJX:
    NVIDIA GPUs or the CPU; needs ``warp-lang``, the ``warp`` extra) or ``"auto"`` (default: Warp
    on an NVIDIA GPU where it is installed, JAX otherwise; :func:`pick_impl`). Warp's solver stops
    each world at convergence, like C MuJoCo, so its default iterations are MuJoCo's (100, 50).
    """
    from trgo_jax import terrains

    if isinstance(terrain, str) or hasattr(terrain, "__fspath__"):
        terrain = terrains.load(terrain)
    if not (hasattr(terrain, "heights") and hasattr(terrain, "half_size")):
        raise ValueError("terrain must be a terrain name, a path to a terrain YAML file or a "
                         f"trgo_jax.terrains.Terrain, got {terrain!r}")
    robot = get_robot(robot)
    backend = pick_backend(backend)
    timestep = robot.timestep if timestep is None else timestep
    fall_tilt_deg = robot.fall_tilt_deg if fall_tilt_deg is None else fall_tilt_deg
    episode_s = _positive("episode_s", episode_s, "seconds")
    if episode_s < MIN_EPISODE_S:
        raise ValueError(f"episode_s must be at least {MIN_EPISODE_S} seconds ({int(MIN_EPISODE_S * SAMPLE_HZ)} "
                         f"IMU samples at {SAMPLE_HZ:g} Hz), got {episode_s!r}")
    omega = _positive("omega", omega, "rad/s")
    penalty = _positive("penalty", penalty, "objective units")
    timestep = _positive("timestep", timestep, "seconds")
    if target_distance is not None:
        target_distance = _positive("target_distance", target_distance, "metres")
    fall_tilt_deg = _positive("fall_tilt_deg", fall_tilt_deg, "degrees")
    if fall_tilt_deg >= 180.0:
        raise ValueError(f"fall_tilt_deg must be below 180 degrees, got {fall_tilt_deg}")
    impl = pick_impl(impl, backend)
    if backend == "mjx" and impl == "jax" and jax.default_backend() != "cpu":
        default = MJX_GPU_SOLVER
    else:
        default = REFERENCE_SOLVER
    solver = (solver_iterations or default[0], ls_iterations or default[1])
    if not all(isinstance(k, (int, np.integer)) and not isinstance(k, bool) and k >= 1 for k in solver):
        raise ValueError(f"solver_iterations and ls_iterations must be positive integers, got {solver}")
    if abs(round(1.0 / (SAMPLE_HZ * timestep)) * timestep * SAMPLE_HZ - 1.0) >= 1e-9:
        raise ValueError(f"timestep must be a positive divisor of {1 / SAMPLE_HZ} s, got {timestep}")
    if not (isinstance(unroll, int) and unroll >= 1) or (backend == "native" and unroll != 1):
        raise ValueError(f"unroll (mjx only) must be a positive integer, got {unroll!r} for backend {backend!r}")
    physics = dict(physics or {})
    unknown = set(physics) - set(robot.physics_options)
    if unknown:
        raise ValueError(f"unknown physics options {sorted(unknown)} for robot {robot.name!r}; "
                         f"allowed: {', '.join(robot.physics_options)}")
    collider = "exact"
    if "collider" in robot.physics_options:
        collider = pick_collider(physics.get("collider", "auto"), backend=backend, impl=impl,
                                 contact=physics.get("contact", "body"))
        physics["collider"] = collider
    episode = Episode(samples=int(round(episode_s * SAMPLE_HZ)), sub=int(round(1.0 / (SAMPLE_HZ * timestep))),
                      omega=omega, episode_s=episode_s, penalty=penalty, target_distance=target_distance,
                      robot=robot, fall_tilt_deg=fall_tilt_deg, unroll=int(unroll))
    common = dict(terrain=terrain, episode=episode, solver=solver, timestep=timestep, physics=physics,
                  chunk=chunk)
    if backend == "native":
        from trgo_jax.sim import native

        simulator = native.make_backend(nthread=nthread, **common)
    elif impl == "warp":
        from trgo_jax.sim import warp

        simulator = warp.make_backend(**common)
    else:
        from trgo_jax.sim import mjx_jax

        simulator = mjx_jax.make_backend(**common)
    return Evaluator(terrain=terrain, backend=backend, episode_s=episode_s, omega=omega, penalty=penalty,
                     solver=solver, simulator=simulator, robot=robot, impl=impl, collider=collider)
