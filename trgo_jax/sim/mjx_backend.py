"""``mjx`` backend: MuJoCo MJX (``impl='jax'``, or MuJoCo Warp with ``impl='warp'``), ``jit(vmap(scan(step)))`` over the population.

The sinusoidal controller runs inside the scan, so the whole evaluation is one pure function of
``X`` (``Evaluator.fn``) that composes with an algorithm's ask/tell into one compiled generation.
The scene (MJX model with its heightfield, initial state: :class:`Scene`) is an *argument* of the
compiled rollout, not a constant, so
switching terrain (same grid, same placement: :mod:`trgo_jax.robots.arena`) reuses the compiled program.
The population axis is sharded over all local devices (``jax.sharding``), padded to a multiple
of the device count.
"""

from __future__ import annotations

import dataclasses
import contextlib
import functools
import importlib.util
import io
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec as P

# Without warp-lang (a CPU install) MJX prints "Failed to import warp" as it loads; MuJoCo Warp is
# optional here (the warp extra), and asking for impl="warp" without it fails naming the extra
# (evaluator.pick_impl), so that message is held back.
_NO_WARP = importlib.util.find_spec("warp") is None
with contextlib.redirect_stdout(io.StringIO()) if _NO_WARP else contextlib.nullcontext():
    from mujoco import mjx

from trgo_jax import objectives
from trgo_jax.objectives import Evaluation
from trgo_jax.robots import DEFAULT_ROBOT, Robot, arena, get_robot


def _device_mesh() -> Mesh:
    """This process's devices (after ``jax.distributed.initialize`` each process has its own)."""
    return Mesh(np.array(jax.local_devices()), ("pop",))


@dataclasses.dataclass(frozen=True)
class Episode:
    """The static settings of one compiled rollout (hashable: a ``jit`` static argument).

    samples: IMU samples per episode (100 Hz); sub: physics steps per sample; omega: gait
    frequency (rad/s); episode_s: T (s); penalty: objectives of a failed gait; target_distance:
    m, or None for the default; robot: whose controller and sensor layout; fall_tilt_deg: tilt
    that counts as rolled over; unroll: loop unrolling (a speed study)."""

    samples: int
    sub: int
    omega: float
    episode_s: float
    penalty: float
    target_distance: float | None
    robot: Robot = dataclasses.field(default_factory=get_robot)
    fall_tilt_deg: float = objectives.FALL_TILT_DEG
    unroll: int = 1


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Scene:
    """What a rollout simulates, as a pytree of device arrays: the MJX model ``mx`` (its
    ``hfield_data`` holds the terrain), the initial state ``d0`` and the torso's start ``p0 (3,)``.

    Terrains of one grid differ only in ``mx.hfield_data`` and ``d0``/``p0`` (the start height),
    so scenes of several terrains stack along a leading axis (:func:`stack_terrains`)."""

    mx: Any
    d0: Any
    p0: jax.Array


@functools.partial(jax.jit, static_argnames=("episode",))
def rollout_metrics(scene: Scene, X, *, episode: Episode):
    """Evaluation of gaits ``X (N, D)``: one compiled program for every terrain of the grid."""
    sens = rollout_sensors(scene.mx, scene.d0, X, samples=episode.samples, sub=episode.sub,
                           omega=episode.omega, unroll=episode.unroll, robot=episode.robot)
    return metrics_of(sens, scene.p0, episode)


def metrics_of(sens, p0, episode: Episode) -> Evaluation:
    """:class:`~trgo_jax.objectives.Evaluation` of sensor samples ``sens (N, S, n_sensor)`` laid
    out as ``episode.robot.sensors`` (traceable)."""
    layout = episode.robot.sensors
    return Evaluation.of(jax.vmap(
        lambda s: objectives.evaluate_samples(
            s[:, layout.pos], s[:, layout.quat], s[:, layout.acc], s[:, layout.touch], p0,
            episode.episode_s, episode.penalty, target_distance=episode.target_distance,
            fall_tilt_deg=episode.fall_tilt_deg)
    )(sens))


@functools.partial(jax.jit, static_argnames=("samples", "sub", "omega", "unroll", "robot"))
def rollout_sensors_jit(mx, d0, X, *, samples, sub, omega, unroll=1, robot: str | Robot = DEFAULT_ROBOT):
    return rollout_sensors(mx, d0, X, samples=samples, sub=sub, omega=omega, unroll=unroll, robot=robot)


def rollout_sensors(mx, d0, X, *, samples, sub, omega, unroll=1, robot: str | Robot = DEFAULT_ROBOT):
    """Sensor samples ``(N, samples, n_sensor)`` at 100 Hz of ``robot``'s gaits ``X (N, D)``
    (traceable; vmapped over ``X``).

    ``unroll`` > 1 (a speed study): the substeps of a sample are unrolled and the scan over
    samples is unrolled ``unroll`` times; the physics is the same."""
    dt = mx.opt.timestep
    targets = get_robot(robot).targets

    def one(u):
        def sample(d, s):
            def substep(i, d):
                t = (s * sub + i) * dt
                d = d.replace(ctrl=targets(u, t, omega))
                return mjx.step(mx, d)

            d = jax.lax.fori_loop(0, sub, substep, d, unroll=unroll > 1)
            return d, d.sensordata

        _, sens = jax.lax.scan(sample, d0, jnp.arange(samples), unroll=unroll)
        return sens

    return jax.vmap(one)(X)


# Contact caps. Every robot geom collides with the terrain (contact "body"; the hexapod: 61 spheres
# with MJX-JAX's proxies, sim.pick_collider, else a box, 18 capsules and 6 sphere feet).
# - MJX-JAX emits 4 contact slots per heightfield pair (244 proxies, 100 exact) and keeps the
#   MJX_MAX_CONTACTS deepest (`max_contact_points`): at most 14 / 20 were active on E2 (docs/simulation.md).
# - MuJoCo Warp sizes its contact buffer over all worlds (WARP_CONTACTS_PER_WORLD a world) and its
#   constraint rows per world (WARP_NJMAX); a heightfield pair yields up to mjMAXCONPAIR (50)
#   contacts, as in C MuJoCo, and contacts past the buffer are dropped (Warp reports an overflow).
# What each cap drops is measured by `python -m benchmarks.contacts` (benchmarks/results/contacts-*).
MJX_MAX_CONTACTS = 24
WARP_CONTACTS_PER_WORLD = 96
WARP_NJMAX = 4 * WARP_CONTACTS_PER_WORLD + 64  # pyramidal rows of every contact + joint limits
# The most worlds of one Warp program in a pooled sweep (sim.pool.default_max_batch). Warp allocates
# its buffers outside the 75 % of GPU memory JAX preallocates: on an H100 (80 GB) a step of 65,535
# worlds failed to allocate in the convex narrowphase, and the rate saturates near 24,576 worlds
# (benchmarks/results/gpu/h100-tp_warp_batch.md).
WARP_MAX_BATCH = 24576
# MJX-JAX's default: its buffers are JAX's own, and 65,536 worlds fit an H100
JAX_MAX_BATCH = 65536


def _check_warp() -> None:
    import importlib.util

    if importlib.util.find_spec("warp") is None:
        raise ValueError("impl='warp' needs warp-lang (pip install -e '.[warp]'); allowed without it: impl='jax'")


def make_run(terrain, episode: Episode, solver, timestep, physics, chunk=None, impl="jax"):
    """The backend's ``run(X) -> Evaluation``, pure ``fn``, ``trajectory`` and steps per episode."""
    robot = episode.robot
    physics = dict(physics)
    if impl == "jax" and physics.get("contact", "body") == "body":
        physics.setdefault("max_contacts", MJX_MAX_CONTACTS)
    m = robot.build_model(terrain, solver_iterations=solver[0], ls_iterations=solver[1], timestep=timestep,
                          **physics)
    d = robot.initial_data(m)
    p0 = jnp.asarray(d.sensordata[robot.sensors.pos], jnp.float32)
    if impl == "warp":
        _check_warp()
        build = dict(solver_iterations=solver[0], ls_iterations=solver[1], timestep=timestep, **physics)
        return _make_run_warp(m, d, p0, episode, chunk, (terrain, build))
    mesh = _device_mesh()
    ndev = mesh.devices.size
    sharding = NamedSharding(mesh, P("pop"))
    # the model and the initial state are replicated on every device, gaits are split over them;
    # committed arrays, so the second call does not recompile (a fresh uncommitted array would)
    scene = jax.device_put(Scene(mjx.put_model(m, impl="jax"), mjx.put_data(m, d, impl="jax"), p0),
                           NamedSharding(mesh, P()))

    def fn(X):
        """Pure JAX ``X (N, D) -> Evaluation`` (usable inside jit/scan)."""
        return rollout_metrics(scene, jnp.asarray(X, jnp.float32), episode=episode)

    def run(X: np.ndarray):
        n = X.shape[0]
        step = chunk or n
        parts = []
        for i in range(0, n, step):
            xb = np.asarray(X[i:i + step], np.float32)
            pad = (-xb.shape[0]) % ndev
            if pad:
                xb = np.concatenate([xb, np.repeat(xb[-1:], pad, axis=0)])
            xb = jax.device_put(xb, sharding) if ndev > 1 else jnp.asarray(xb)
            out = rollout_metrics(scene, xb, episode=episode)
            parts.append(jax.tree.map(lambda a: np.asarray(a)[: xb.shape[0] - pad], out))
        return jax.tree.map(lambda *a: np.concatenate(a), *parts)

    def trajectory(X: np.ndarray) -> np.ndarray:
        """Sensor samples ``(N, samples, n_sensor)`` at 100 Hz."""
        out = rollout_sensors_jit(scene.mx, scene.d0, jnp.asarray(X, jnp.float32), samples=episode.samples,
                                  sub=episode.sub, omega=episode.omega, unroll=episode.unroll, robot=robot)
        return np.asarray(out, np.float64)

    run.model = m
    run.scene = scene
    run.episode = episode
    run.impl = "jax"
    return run, fn, trajectory, episode.samples * episode.sub


def _make_run_warp(m, d, p0, episode: Episode, chunk, build):
    """make_run for ``impl='warp'``: the same rollout and objectives on MuJoCo Warp's physics.

    Warp sizes its contact buffer over all worlds, so the initial state is made per batch size
    (``WARP_CONTACTS_PER_WORLD`` contacts a world): ``run.scene_for(n)`` is the scene of a batch
    of ``n`` worlds. One device: Warp runs on the default one."""
    mx = mjx.put_model(m, impl="warp")
    scenes: dict[int, Scene] = {}

    def scene_for(n: int) -> Scene:
        if n not in scenes:
            scenes[n] = Scene(mx, warp_data(m, d, n), p0)
        return scenes[n]

    def fn(X):
        X = jnp.asarray(X, jnp.float32)
        return rollout_metrics(scene_for(X.shape[0]), X, episode=episode)

    def run(X: np.ndarray):
        step = chunk or X.shape[0]
        parts = [jax.tree.map(np.asarray, fn(np.asarray(X[i:i + step], np.float32)))
                 for i in range(0, X.shape[0], step)]
        return jax.tree.map(lambda *a: np.concatenate(a), *parts)

    def trajectory(X: np.ndarray) -> np.ndarray:
        X = jnp.asarray(X, jnp.float32)
        sc = scene_for(X.shape[0])
        out = rollout_sensors_jit(sc.mx, sc.d0, X, samples=episode.samples, sub=episode.sub,
                                  omega=episode.omega, unroll=episode.unroll, robot=episode.robot)
        return np.asarray(out, np.float64)

    run.model = m
    run.scene_for = scene_for
    run.p0 = p0
    run.episode = episode
    run.impl = "warp"
    run.build = build  # (terrain, build_model kwargs): WarpTerrains builds its multi-terrain model from them
    return run, fn, trajectory, episode.samples * episode.sub


def warp_data(m, d, worlds: int):
    """MuJoCo Warp's initial state for a batch of ``worlds``, with the contact caps above."""
    return mjx.put_data(m, d, impl="warp", naconmax=worlds * WARP_CONTACTS_PER_WORLD, njmax=WARP_NJMAX)


def stack_terrains(runs) -> "StackedTerrains":
    """One pure function for several terrains of one grid: ``(X (T, R, D), idx (T,)) -> Evaluation
    (T, R)``, block ``t`` simulated on terrain ``runs[idx[t]]``.

    The terrains' MJX models may differ in ``hfield_data`` only (same grid, placement and
    physics: checked), so the model is vmapped over the terrain axis with every other field
    shared, and gaits of different terrains run in one program. The gait axis ``R`` is sharded
    over all local devices (``R`` must be a multiple of their count).
    """
    impls = {r.impl for r in runs}
    if len(impls) > 1 or any(r.episode != runs[0].episode for r in runs):
        raise ValueError("stack_terrains: the terrains' models differ in impl or episode settings")
    if impls == {"warp"}:
        return WarpTerrains(runs)
    mx0 = runs[0].scene.mx
    leaves0, tree0 = jax.tree_util.tree_flatten_with_path(mx0)
    for r in runs[1:]:
        leaves, tree = jax.tree_util.tree_flatten_with_path(r.scene.mx)
        if tree != tree0:
            raise ValueError("stack_terrains: the terrains' models differ in structure or episode settings")
        for (path, a), (_, b) in zip(leaves0, leaves):
            if jax.tree_util.keystr(path) != ".hfield_data" and not (
                    np.shape(a) == np.shape(b) and np.array_equal(np.asarray(a), np.asarray(b))):
                raise ValueError(f"stack_terrains: models differ in {jax.tree_util.keystr(path)} (only "
                                 "the heightfield may differ: same grid, placement and physics)")
    stacked = jax.tree.map(lambda *a: jnp.stack(a), *[r.scene for r in runs])
    return StackedTerrains(mx0, stacked.mx.hfield_data, stacked.d0, stacked.p0, runs[0].episode)


@functools.partial(jax.jit, static_argnames=("episode",))
def _stacked_rollout(mx0, hf, d0, p0, X, idx, episode):
    X = jax.lax.with_sharding_constraint(jnp.asarray(X, jnp.float32), NamedSharding(_device_mesh(), P(None, "pop")))
    take = lambda a: jnp.take(a, idx, axis=0)

    def one(hf_t, d0_t, p0_t, x):
        return rollout_metrics(Scene(mx0.replace(hfield_data=hf_t), d0_t, p0_t), x, episode=episode)

    return jax.vmap(one)(take(hf), jax.tree.map(take, d0), take(p0), X)


# compiled programs, shared by every StackedTerrains of the same model structure and shapes
_EXECUTABLES: dict[tuple, Any] = {}


class StackedTerrains:
    """See :func:`stack_terrains`. The model and terrains are arguments of the compiled program,
    so pools over other terrains of the same grid and physics reuse it."""

    def __init__(self, mx0, hf, d0, p0, episode: Episode):
        self.args = jax.device_put((mx0, hf, d0, p0), NamedSharding(_device_mesh(), P()))  # replicated
        self.episode = episode
        self.n_devices = _device_mesh().devices.size

    def compiled(self, X, idx):
        """(executable, seconds spent compiling it now: 0 if it was compiled before)."""
        import time

        mx0, hf, d0, _ = self.args
        key = (jax.tree_util.tree_structure(mx0), jax.tree_util.tree_structure(d0), hf.shape, tuple(X.shape),
               str(X.dtype), tuple(idx.shape), self.episode, self.n_devices)
        if key in _EXECUTABLES:
            return _EXECUTABLES[key], 0.0
        t0 = time.perf_counter()
        exe = _stacked_rollout.lower(*self.args, X, idx, episode=self.episode).compile()
        _EXECUTABLES[key] = exe
        return exe, time.perf_counter() - t0

    def __call__(self, X, idx):
        X, idx = jnp.asarray(X, jnp.float32), jnp.asarray(idx, jnp.int32)
        return self.compiled(X, idx)[0](*self.args, X, idx)


class WarpTerrains:
    """:func:`stack_terrains` for ``impl='warp'``. MuJoCo Warp cannot vary ``hfield_data`` over
    worlds, but it can vary ``geom_pos``: one model holds every terrain of the pool as its own
    heightfield (the robot's ``build_model`` with ``terrains``), and each world moves its terrain's
    heightfield into place and parks the others far below (:func:`trgo_jax.robots.arena.terrain_slots`).
    So gaits of different terrains run in one program, as in the JAX pool: ``(X (T, R, D),
    idx (T,)) -> Evaluation (T, R)``, and the model and terrains are arguments of the program."""

    n_devices = 1
    args = ()  # the pool calls compiled(X, idx)[0](*args, X, idx): the state is sized per batch

    def __init__(self, runs):
        (terrain, build), builds = runs[0].build, [r.build[1] for r in runs]
        models = [r.model for r in runs]
        if any(b != build for b in builds) or any(
                (mm.hfield_nrow[0], mm.hfield_ncol[0]) != (models[0].hfield_nrow[0], models[0].hfield_ncol[0])
                or not np.array_equal(mm.hfield_size, models[0].hfield_size) for mm in models):
            raise ValueError("stack_terrains: the terrains' models differ in grid, placement or physics")
        robot = runs[0].episode.robot
        m = robot.build_model(terrain, terrains=len(runs), **build)
        for k, mm in enumerate(models):
            arena.set_slot_heights(m, k, mm.hfield_data)
        self.model = m
        self.mx = mjx.put_model(m, impl="warp")
        self.d = robot.initial_data(m)
        pos = arena.terrain_slots(m)
        xpos = np.repeat(self.d.geom_xpos[None], len(runs), axis=0)  # world geoms: geom_xpos = geom_pos
        static = np.asarray(m.geom_bodyid) == 0
        xpos[:, static] = pos[:, static]
        p0 = np.stack([np.asarray(r.p0) for r in runs])
        self.slots = (jnp.asarray(pos, jnp.float32), jnp.asarray(xpos, jnp.float32),
                      jnp.asarray(np.stack([robot.initial_qpos(mm) for mm in models]), jnp.float32),
                      jnp.asarray(p0, jnp.float32))
        self.episode = runs[0].episode
        self._states: dict[int, Any] = {}
        self._exe: dict[tuple, Any] = {}

    def _d0(self, worlds: int):
        if worlds not in self._states:
            self._states[worlds] = warp_data(self.model, self.d, worlds)
        return self._states[worlds]

    def compiled(self, X, idx):
        """(callable ``(X, idx) -> Evaluation``, seconds spent compiling now: 0 if compiled before)."""
        import time

        shape = (tuple(X.shape), tuple(np.shape(idx)))
        d0 = self._d0(int(X.shape[0] * X.shape[1]))
        spent = 0.0
        if shape not in self._exe:
            t0 = time.perf_counter()
            self._exe[shape] = _warp_terrains_rollout.lower(
                self.mx, d0, *self.slots, jax.ShapeDtypeStruct(X.shape, jnp.float32),
                jax.ShapeDtypeStruct(np.shape(idx), jnp.int32), episode=self.episode).compile()
            spent = time.perf_counter() - t0
        exe = self._exe[shape]
        return (lambda X, idx: exe(self.mx, d0, *self.slots, jnp.asarray(X, jnp.float32),
                                   jnp.asarray(idx, jnp.int32))), spent

    def __call__(self, X, idx):
        X = jnp.asarray(X, jnp.float32)
        return self.compiled(X, idx)[0](X, idx)


@functools.partial(jax.jit, static_argnames=("episode",))
def _warp_terrains_rollout(mx, d0, geom_pos, geom_xpos, qpos, p0, X, idx, episode):
    """:class:`WarpTerrains`' program: block ``t`` of ``X`` on terrain slot ``idx[t]``."""
    take = lambda a: jnp.take(a, idx, axis=0)

    def one(gp, gx, q, p, x):
        # MuJoCo Warp places the world body's (static) geoms once, in put_data, and keeps their
        # geom_xpos; geom_pos is set too, for an implementation that would place them every step
        return rollout_metrics(Scene(mx.replace(geom_pos=gp), d0.replace(qpos=q, geom_xpos=gx), p), x,
                               episode=episode)

    return jax.vmap(one)(take(geom_pos), take(geom_xpos), take(qpos), take(p0), X)
