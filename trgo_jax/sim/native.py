"""``native`` backend: C MuJoCo through ``mujoco.rollout``, multithreaded.

The gait is open-loop, so the whole control sequence ``(N, steps, nu)`` is computed in advance
with the robot's controller and the same time grid as the MJX rollout (``t_k = k * dt``, control ``k`` held
during step ``k``), and rolled out in chunks by a persistent thread pool.
"""

from __future__ import annotations

import os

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

    return Backend(model=m, episode=episode, run=run, sensors=sensors)
