"""What a running unit streams to Rerun (``--rerun``, trgo_jax.viz.rerun_sink): each generation's
population as its history recorded it, and each finished cell's best gait. Host data only,
outside the timing; the results never depend on the viewer.
"""

from __future__ import annotations

from trgo_jax.pareto import first_front
from trgo_jax.study.core.cell import read_cell
from trgo_jax.study.core.console import say
from trgo_jax.study.core.grid import Unit
from trgo_jax.study.core.schema import terrain_name


def log(engine, fn, *args, **kw) -> None:
    """``fn(engine, *args, **kw)`` where the engine has a sink; a sink that fails is named once
    and dropped, and the sweep goes on without it."""
    if engine.sink is None:
        return
    try:
        fn(engine, *args, **kw)
    except Exception as err:  # noqa: BLE001 - whatever the viewer does, the sweep goes on
        sink, engine.sink = engine.sink, None
        if sink is not None:
            say(f"--rerun: logging failed ({type(err).__name__}: {err}); the sweep goes on without it")
            sink.close()


def log_terrains(engine, units: list[Unit]) -> None:
    """Each terrain of ``units`` once, in their order (the source's first, then the config's
    targets): the viewer's tabs follow the config, not which concurrent unit logs first."""
    from trgo_jax import terrains

    for t in dict.fromkeys(u.terrain for u in units):
        engine.sink.log_terrain(terrain_name(t), terrains.load(t))


def log_generation(engine, unit: Unit, *, population, progress, terrain: bool = False) -> None:
    """The generation just finished: each seed's valid objectives, their first front and the
    history's last values (and, with ``terrain``, the terrain first)."""
    from trgo_jax import terrains
    from trgo_jax.viz.rerun_sink import cell_path

    name = terrain_name(unit.terrain)
    ref = engine.cfg.hv_reference(name)
    for i, seed in enumerate(unit.seeds):
        path = cell_path(name, unit.algorithm, "source" if unit.phase == "source" else unit.strategy, seed)
        if terrain:
            engine.sink.log_terrain(path, terrains.load(unit.terrain))
        F = population.F[i][population.valid[i]]
        engine.sink.log_generation(path, progress.gen, F, first_front(F),
                                   {k: v[-1] for k, v in progress.hist[i].items() if k not in ("gen", "F")}, ref=ref)


def log_best_gaits(engine, unit: Unit) -> None:
    """Each finished cell's best gait (torso line strip and pose over simulated time),
    re-simulated once in C MuJoCo from the written result file (off the generation loop)."""
    from trgo_jax import terrains
    from trgo_jax.viz import replay

    ter = terrains.load(unit.terrain)
    for seed in unit.seeds:
        cell = read_cell(engine.run.result_path(unit.phase, unit.cell_id(seed)))
        best = replay.best_index(cell)
        if best is not None:
            pos, quat, dt = replay.gait_trajectory(ter, cell.X[best], robot=engine.cfg.robot, **engine.cfg.simulation)
            engine.sink.log_trajectory(replay.entity_path(cell), pos, quat, dt)
