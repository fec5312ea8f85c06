"""Replay a finished sweep's stored results into Rerun, without re-running the evolution.

    trgo replay runs/demo                        # spawn a viewer (python -m experiments.replay)
    trgo replay runs/demo --rerun save:demo.rrd  # write a recording
    trgo replay runs/demo --cell 'E1/nsga2/*'    # only some cells
    trgo replay runs/demo --rerun save:demo.rrd --screenshot docs/img/demo.png

It reads the run folder that ``trgo sweep`` writes (``cells/*.npz`` and ``source/*.npz``,
each with ``info`` JSON, the final ``X``/``F``, ``hist_<metric>`` per generation and ``pop_*``
metrics) and logs, per cell, what the live ``--rerun`` sink logs: every ``hist_*`` metric on the
``generation`` timeline (the same values, so a replay and a live recording agree), the front of
each generation when the file stores ``hist_F (G + 1, N, 2)`` (else only the final population's,
at the last generation), the terrain mesh, and the best gait: the successful individual with the
lowest f1 (fastest), else the lowest f1 under the penalty, whose torso trajectory is one episode
of that stored gait simulated with C MuJoCo (~0.2 s; ``--no-gait`` skips it). The files are read
as trgo_jax.study.core.cell reads them.
"""

from __future__ import annotations

import argparse
import fnmatch
import sys
from pathlib import Path

import numpy as np
import yaml

from trgo_jax.objectives import DEFAULT_PENALTY
from trgo_jax.study.core.cell import Cell, read_cell, verified
from trgo_jax.study.run import stop
from trgo_jax.viz.rerun_mode import ViewerUnavailable, parse_mode
from trgo_jax.viz.rerun_sink import RerunSink, cell_path


def entity_path(cell: Cell) -> str:
    """TERRAIN/ALGORITHM/STRATEGY/sSEED, the cell's path as the sweep logs it (a source run's
    strategy reads "source")."""
    return cell_path(cell.terrain, cell.algorithm, "source" if cell.phase == "source" else cell.strategy, cell.seed)


def find_cells(run_dir: Path, patterns: list[str] | None = None) -> list[Cell]:
    """The run's verified result files (source runs first), filtered by glob patterns on the
    cell path or on the file stem; each file that fails verification is named on stderr and
    left out."""
    run_dir = Path(run_dir)
    files = sorted((run_dir / "source").glob("*.npz")) + sorted((run_dir / "cells").glob("*.npz"))
    if not files:
        raise FileNotFoundError(f"no result files under {run_dir}/source or {run_dir}/cells "
                                f"(is this a sweep run folder?)")
    skipped: list = []
    every = [read_cell(f) for f in verified(run_dir, files, skipped)]
    for name, problem in skipped:
        print(f"skipped {name}, which {problem} (a sweep on this folder recomputes it)", file=sys.stderr)
    cells = every
    if patterns:
        cells = [c for c in every if any(fnmatch.fnmatch(entity_path(c), p) or fnmatch.fnmatch(c.file.stem, p)
                                         for p in patterns)]
        if not cells:
            raise ValueError(f"no cell matches {patterns}; cells: {', '.join(entity_path(c) for c in every)}")
    return cells


def _penalty(cell: Cell) -> float:
    """The cell's failure penalty (the evaluator's default where it does not record one)."""
    return float(DEFAULT_PENALTY if cell.penalty is None else cell.penalty)


def best_index(cell: Cell) -> int | None:
    """Row of the best gait of the final population: the fastest (lowest f1) successful one,
    else the fastest under the penalty; None if every row failed."""
    F = np.asarray(cell.F, np.float64)
    ok = np.isfinite(F).all(axis=1) & (F < _penalty(cell)).all(axis=1)
    success = np.asarray(cell.pop.get("success", np.zeros(len(F), bool)), bool) & ok
    pool = success if success.any() else ok
    if not pool.any():
        return None
    return int(np.flatnonzero(pool)[np.argmin(F[pool, 0])])


def gait_trajectory(terrain, x: np.ndarray, robot="hexapod", **simulation):
    """One episode of gait ``x (D,)`` of ``robot`` on ``terrain`` in C MuJoCo, with a run's
    ``simulation`` settings (episode, frequency, timestep, physics and solver, as the sweep's
    config holds them): torso positions (T + 1, 3) m and orientations (T + 1, 4) wxyz from t = 0
    at 100 Hz, and the sample interval dt (s); the model, start state and controls are the
    ``native`` evaluator's."""
    from trgo_jax.sim import make_evaluator

    keep = {k: v for k, v in simulation.items() if k not in ("impl", "unroll", "chunk", "nthread")}
    ev = make_evaluator(terrain, backend="native", robot=robot, nthread=1, **keep)
    tr = ev.trajectory(np.asarray(x, np.float64)[None])
    start = ev.robot.initial_data(ev.model).sensordata  # t = 0
    layout = ev.robot.sensors
    pos = np.concatenate([np.asarray(start[layout.pos])[None], tr["pos"][0]])
    quat = np.concatenate([np.asarray(start[layout.quat])[None], tr["quat"][0]])
    return pos, quat, float(tr["t"][1] - tr["t"][0])


def replay(run_dir: Path, sink: RerunSink, patterns: list[str] | None = None,
           simulate: bool = True) -> list[Cell]:
    """Log the selected cells of a run folder to an open sink; returns the cells logged."""
    from trgo_jax import terrains

    run_dir = Path(run_dir)
    cfg_file = run_dir / "config.yaml"
    cfg = yaml.safe_load(cfg_file.read_text()) if cfg_file.exists() else {}
    sim_kwargs = dict(cfg.get("simulation") or {})
    cells = find_cells(run_dir, patterns)
    sink.penalty = _penalty(cells[0])  # the run's, as the live sink had it
    done = []
    for cell in cells:
        if stop.requested():
            break
        done.append(cell)
        path = entity_path(cell)
        terrain = terrains.load(cell.terrain)
        sink.log_terrain(path, terrain)
        gens = np.asarray(cell.history["gen"], np.int64)
        hist = {k: np.asarray(v) for k, v in cell.history.items() if k != "gen"}
        for i, g in enumerate(gens):
            metrics = {k: v[i] for k, v in hist.items()}
            if cell.hist_F is not None:
                F = cell.hist_F[i]
            elif i == len(gens) - 1:
                F = cell.F
            else:
                F = None
            sink.log_generation(path, int(g), F, None, metrics, ref=cell.hv_ref)  # sink ranks F
        best = best_index(cell)
        if best is not None and simulate:
            pos, quat, dt = gait_trajectory(terrain, cell.X[best], robot=cfg.get("robot", "hexapod"), **sim_kwargs)
            sink.log_trajectory(path, pos, quat, dt)
    return done


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="trgo replay", description=__doc__.split("\n\n")[0])
    p.add_argument("run_dir", help="a sweep run folder (with cells/ and source/)")
    p.add_argument("--cell", action="append", default=None, metavar="GLOB",
                   help="only cells whose path (TERRAIN/ALGORITHM/STRATEGY/sSEED) or file stem "
                        "matches; repeatable (default: all)")
    p.add_argument("--rerun", default="spawn", help="spawn (default) | save:PATH | connect[:URL]")
    p.add_argument("--no-gait", action="store_true",
                   help="do not simulate the best gait when the file stores no trajectory")
    p.add_argument("--screenshot", default=None, metavar="PNG",
                   help="with --rerun save:PATH: also save a PNG of the recording in the web viewer")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    with stop.handling("stopping after the current cell"):
        try:
            kind, target = parse_mode(args.rerun)
            if kind == "off":
                raise ValueError("--rerun off would replay into nothing; use spawn, save:PATH or connect")
            if args.screenshot and kind != "save":
                raise ValueError("--screenshot needs --rerun save:PATH")
            sink = RerunSink().open(args.rerun)
            with sink:
                cells = replay(Path(args.run_dir), sink, args.cell, simulate=not args.no_gait)
        except (ValueError, FileNotFoundError, ViewerUnavailable) as err:
            print(f"error: {err}", file=sys.stderr)
            return 2
        if stop.requested():
            print(f"stopped after {len(cells)} cell(s)", file=sys.stderr)
            return stop.EXIT_STATUS
    print(f"replayed {len(cells)} cell(s) from {args.run_dir}", file=sys.stderr)
    if args.screenshot:
        from trgo_jax.viz.screenshot import screenshot

        print(f"screenshot: {screenshot(Path(target), Path(args.screenshot))}", file=sys.stderr)
    return 0

