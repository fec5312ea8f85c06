"""``native`` backend: C MuJoCo through ``mujoco.rollout``, multithreaded.

The gait is open-loop, so the whole control sequence ``(N, steps, nu)`` is computed in advance
with the robot's controller and the same time grid as the MJX rollout (``t_k = k * dt``, control ``k`` held
during step ``k``), and rolled out in chunks by a persistent thread pool.
"""

from __future__ import annotations

import dataclasses
import os
from typing import Callable

import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from trgo_jax.robots import DEFAULT_ROBOT, Robot, get_robot
from trgo_jax.sim.backend import Backend
from trgo_jax.sim.episode import Episode, samples_to_metrics


def initial_state(m: mujoco.MjModel, robot: str | Robot = DEFAULT_ROBOT) -> tuple[np.ndarray, np.ndarray]:
    """``(full physics state, torso position (3,))`` of ``robot`` at its start on ``m``."""
    robot = get_robot(robot)
    d = robot.initial_data(m)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    s = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, s, spec)
    return s, np.array(d.sensordata[robot.sensors.pos])


def controls(X: np.ndarray, *, omega: float, steps: int, dt: float, robot: str | Robot = DEFAULT_ROBOT) -> np.ndarray:
    """Servo targets ``(N, steps, nu)`` for ``robot``'s unit-box gaits ``X (N, D)`` at gait
    frequency ``omega`` (rad/s); control ``k`` is the target at ``t_k = k * dt`` (s)."""
    return get_robot(robot).targets(np.asarray(X)[:, None, :], np.arange(steps) * dt, omega, xp=np)


def make_backend(terrain, *, episode: Episode, solver: tuple[int, int], timestep: float, physics: dict,
                 nthread: int | None = None, chunk: int | None = None) -> Backend:
    """C MuJoCo's :class:`~trgo_jax.sim.backend.Backend` of ``episode.robot`` on ``terrain``:
    ``solver`` (iterations, line-search iterations), ``timestep`` (s), ``physics`` (the robot's
    ``build_model`` options), ``nthread`` (threads of ``mujoco.rollout``, default all cores),
    ``chunk`` (gaits per rollout call, default 256)."""
    robot = episode.robot
    m = robot.build_model(terrain, solver_iterations=solver[0], ls_iterations=solver[1], timestep=timestep,
                          **physics)
    samples, sub = episode.samples, episode.sub
    steps = samples * sub
    nthread = nthread or os.cpu_count() or 1
    chunk = chunk or 256
    s0, p0 = initial_state(m, robot)
    datas = [mujoco.MjData(m) for _ in range(nthread)]
    pool = mj_rollout.Rollout(nthread=nthread)
    to_metrics = samples_to_metrics(episode)
    p0j = jnp.asarray(p0, jnp.float32)
    # rollout writes the state and sensors of every step; its output buffers are kept between
    # calls (allocated afresh, their pages would fault in again every call)
    nstate = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    buffers: dict[str, np.ndarray] = {}

    def out(name: str, n: int, width: int) -> np.ndarray:
        if name not in buffers or buffers[name].shape[0] < n:
            buffers[name] = np.empty((n, steps, width))
        return buffers[name][:n]

    def sensors(X: np.ndarray) -> np.ndarray:
        """Sensor samples ``(N, samples, n_sensor)`` at 100 Hz, float64."""
        sens = np.empty((X.shape[0], samples, robot.sensors.n_sensor))
        for i in range(0, X.shape[0], chunk):
            xb = X[i:i + chunk]
            n = xb.shape[0]
            ctrl = controls(xb, omega=episode.omega, steps=steps, dt=m.opt.timestep, robot=robot)
            _, sd = pool.rollout(m, datas, np.tile(s0, (n, 1)), ctrl, nstep=steps,
                                 state=out("state", n, nstate), sensordata=out("sens", n, robot.sensors.n_sensor))
            # sensordata[k] is read after step k, i.e. at t = (k + 1) dt.
            sens[i:i + chunk] = sd[:, sub - 1::sub, :]
        return sens

    def run(X: np.ndarray):
        return to_metrics(sensors(X).astype(np.float32), p0j)

    scene = NativeScene(model=m, state0=s0, to_metrics=lambda sens: to_metrics(sens, p0j))
    return Backend(model=m, episode=episode, run=run, sensors=sensors, scene=scene)


@dataclasses.dataclass(frozen=True, eq=False)
class NativeScene:
    """What :func:`stack_native` needs of one terrain's backend: its model, the robot's initial
    state on it and its sensors-to-objectives map."""

    model: mujoco.MjModel
    state0: np.ndarray
    to_metrics: Callable


def stack_native(backends: list[Backend], *, nthread: int | None = None, chunk: int = 256) -> Callable:
    """Several terrains' C MuJoCo backends (one robot and episode, terrains of one heightfield
    size) as one rollout: ``run(parts) -> [Evaluation]`` for ``parts`` a list of (backend index,
    X (N_i, D)). Every row rolls out with its own terrain's model in ``mujoco.rollout`` calls of
    up to ``chunk`` rows whatever their terrain, so that many small calls fill the threads as one
    large one does; rows are independent, so each gets the numbers it gets alone."""
    scenes = [b.scene for b in backends]
    episode = backends[0].episode
    robot, samples, sub = episode.robot, episode.samples, episode.sub
    steps = samples * sub
    m0 = scenes[0].model
    nthread = nthread or os.cpu_count() or 1
    datas = [mujoco.MjData(m0) for _ in range(nthread)]
    pool = mj_rollout.Rollout(nthread=nthread)
    nstate = mujoco.mj_stateSize(m0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    state_buf = np.empty((chunk, steps, nstate))
    sens_buf = np.empty((chunk, steps, robot.sensors.n_sensor))

    def run(parts: list[tuple[int, np.ndarray]]) -> list:
        X = np.concatenate([np.asarray(x) for _, x in parts])
        which = np.concatenate([np.full(len(x), i) for i, x in parts])
        sens = np.empty((len(X), samples, robot.sensors.n_sensor))
        for lo in range(0, len(X), chunk):
            xb, wb = X[lo:lo + chunk], which[lo:lo + chunk]
            n = len(xb)
            ctrl = controls(xb, omega=episode.omega, steps=steps, dt=m0.opt.timestep, robot=robot)
            _, sd = pool.rollout([scenes[i].model for i in wb], datas, np.stack([scenes[i].state0 for i in wb]),
                                 ctrl, nstep=steps, state=state_buf[:n], sensordata=sens_buf[:n])
            sens[lo:lo + n] = sd[:, sub - 1::sub, :]
        out, lo = [], 0
        for i, x in parts:
            out.append(scenes[i].to_metrics(sens[lo:lo + len(x)].astype(np.float32)))
            lo += len(x)
        return out

    return run
