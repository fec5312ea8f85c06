"""Replay a finished sweep's stored results into Rerun, without re-running the evolution.

    python -m experiments.replay runs/demo                        # spawn a viewer
    python -m experiments.replay runs/demo --rerun save:demo.rrd  # write a recording
    python -m experiments.replay runs/demo --cell 'E1/nsga2/*'    # only some cells
    python -m experiments.replay runs/demo --rerun save:demo.rrd --screenshot docs/img/demo.png

It reads the run folder that ``experiments.sweep`` writes (``cells/*.npz`` and ``source/*.npz``,
each with ``info`` JSON, the final ``X``/``F``, ``hist_<metric>`` per generation and ``pop_*``
metrics) and logs, per cell, what the live ``--rerun`` sink logs: every ``hist_*`` metric on the
``generation`` timeline (the same values, so a replay and a live recording agree), the front of
each generation when the file stores ``hist_F (G + 1, N, 2)`` (else only the final population's,
at the last generation), the terrain mesh, and the best gait: the successful individual with the
lowest f1 (fastest), else the lowest f1 under the penalty. Its torso trajectory is read from the
file (``best_pos (T, 3)``, ``best_quat (T, 4)`` wxyz, ``best_dt``) when present; otherwise one
episode of that stored gait is simulated with C MuJoCo (~0.2 s; ``--no-gait`` skips it).
"""

from __future__ import annotations

from trgo_jax.study import stop

if __name__ == "__main__":
    stop.install("stopping after the current cell")  # before anything starts (trgo_jax.study.stop)

import argparse
import fnmatch
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from trgo_jax.study import integrity
from trgo_jax.viz.rerun_sink import DEFAULT_PENALTY, RerunSink, ViewerUnavailable, cell_path, parse_mode


@dataclass(frozen=True)
class Cell:
    """One stored result file: its entity path, metadata and arrays (all numpy)."""

    path: str  # TERRAIN/ALGORITHM/STRATEGY/sSEED, as the sweep logs it
    file: Path
    info: dict
    arrays: dict

    @property
    def generations(self) -> np.ndarray:
        return np.asarray(self.arrays["hist_gen"], np.int64)

    def history(self) -> dict[str, np.ndarray]:
        """metric -> (G + 1,) values per generation (``hist_gen`` excluded)."""
        return {k[5:]: np.asarray(v) for k, v in self.arrays.items()
                if k.startswith("hist_") and k not in ("hist_gen", "hist_F")}


def read_cell(file: Path) -> Cell:
    with np.load(file) as z:
        arrays = {k: z[k] for k in z.files}
    info = json.loads(str(arrays.pop("info")))
    strategy = "source" if info.get("phase") == "source" else info["strategy"]
    return Cell(cell_path(info["terrain"], info["algorithm"], strategy, info["seed"]), file, info,
                arrays)


def find_cells(run_dir: Path, patterns: list[str] | None = None) -> list[Cell]:
    """The run's verified result files (source runs first), filtered by glob patterns on the
    cell path or on the file stem; each file that fails verification is named on stderr and
    left out."""
    run_dir = Path(run_dir)
    files = sorted((run_dir / "source").glob("*.npz")) + sorted((run_dir / "cells").glob("*.npz"))
    if not files:
        raise FileNotFoundError(f"no result files under {run_dir}/source or {run_dir}/cells "
                                f"(is this a sweep run folder?)")
    good = []
    for f in files:
        problem = integrity.verify(f, record=False)
        if problem is None:
            good.append(f)
        else:
            print(f"skipped {f.relative_to(run_dir)}, which {problem} (a sweep on this folder recomputes it)",
                  file=sys.stderr)
    files = good
    cells = [read_cell(f) for f in files]
    if patterns:
        cells = [c for c in cells if any(fnmatch.fnmatch(c.path, p) or fnmatch.fnmatch(c.file.stem, p)
                                         for p in patterns)]
        if not cells:
            raise ValueError(f"no cell matches {patterns}; cells: "
                             f"{', '.join(read_cell(f).path for f in files)}")
    return cells


def best_index(cell: Cell) -> int | None:
    """Row of the best gait of the final population: the fastest (lowest f1) successful one,
    else the fastest under the penalty; None if every row failed."""
    F = np.asarray(cell.arrays["F"], np.float64)
    penalty = float(cell.info.get("penalty", DEFAULT_PENALTY))
    ok = np.isfinite(F).all(axis=1) & (F < penalty).all(axis=1)
    success = np.asarray(cell.arrays.get("pop_success", np.zeros(len(F), bool)), bool) & ok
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
    done = []
    for cell in cells:
        if stop.requested():
            break
        done.append(cell)
        terrain = terrains.load(cell.info["terrain"])
        sink.log_terrain(cell.path, terrain)
        ref = cell.info.get("hv_ref")
        hist, gens = cell.history(), cell.generations
        hist_F = cell.arrays.get("hist_F")
        for i, g in enumerate(gens):
            metrics = {k: v[i] for k, v in hist.items()}
            if hist_F is not None:
                F = hist_F[i]
            elif i == len(gens) - 1:
                F = cell.arrays["F"]
            else:
                F = None
            sink.log_generation(cell.path, int(g), F, None, metrics, ref=ref)  # sink ranks F
        best = best_index(cell)
        if best is None:
            continue
        if "best_pos" in cell.arrays:
            pos, quat, dt = cell.arrays["best_pos"], cell.arrays["best_quat"], float(cell.arrays["best_dt"])
        elif simulate:
            pos, quat, dt = gait_trajectory(terrain, cell.arrays["X"][best], robot=cfg.get("robot", "hexapod"), **sim_kwargs)
        else:
            continue
        sink.log_trajectory(cell.path, pos, quat, dt)
    return done


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def screenshot(rrd: Path, png: Path, wait_s: float = 60.0, size=(1800, 1000)) -> Path:
    """Open ``rrd`` in Rerun's web viewer (served locally by the ``rerun`` CLI) in headless
    Chromium and save a PNG of the page after ``wait_s`` seconds (the wasm viewer and a
    software WebGL need that long). Needs ``chromium`` on PATH and the ``websockets`` package."""
    import asyncio
    import base64
    import os
    import shutil
    import signal
    import subprocess
    import tempfile
    import time
    import urllib.parse
    import urllib.request

    import websockets

    rerun_cli = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        raise FileNotFoundError("chromium not found on PATH (Debian: apt-get install chromium)")
    web_port, grpc_port, debug_port = _free_port(), _free_port(), _free_port()
    # Own process groups: the rerun wrapper and chromium start children that must go too.
    server = subprocess.Popen([rerun_cli, "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port",
                               str(web_port), "--port", str(grpc_port), str(rrd)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    profile = tempfile.mkdtemp(prefix="trgo-chromium-")
    browser = subprocess.Popen([chromium, "--headless=new", "--no-sandbox", "--enable-unsafe-swiftshader",
                                "--use-angle=swiftshader", "--ignore-gpu-blocklist",
                                f"--window-size={size[0]},{size[1]}", f"--remote-debugging-port={debug_port}",
                                f"--user-data-dir={profile}", "about:blank"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    proxy = urllib.parse.quote(f"rerun+http://127.0.0.1:{grpc_port}/proxy", safe="")
    url = f"http://127.0.0.1:{web_port}/?url={proxy}"

    async def capture(ws_url: str) -> bytes:
        async with websockets.connect(ws_url, max_size=2**28) as ws:
            counter = 0

            async def call(method, **params):
                nonlocal counter
                counter += 1
                await ws.send(json.dumps({"id": counter, "method": method, "params": params}))
                while True:
                    msg = json.loads(await ws.recv())
                    if msg.get("id") == counter:
                        return msg

            await call("Emulation.setDeviceMetricsOverride", width=size[0], height=size[1],
                       deviceScaleFactor=1, mobile=False)
            await call("Page.navigate", url=url)
            await asyncio.sleep(wait_s)
            return base64.b64decode((await call("Page.captureScreenshot", format="png"))["result"]["data"])

    try:
        deadline = time.monotonic() + 30
        while True:
            try:
                tabs = json.load(urllib.request.urlopen(f"http://127.0.0.1:{debug_port}/json"))
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.3)
        ws_url = next(t["webSocketDebuggerUrl"] for t in tabs if t["type"] == "page")
        png = Path(png)
        png.parent.mkdir(parents=True, exist_ok=True)
        png.write_bytes(asyncio.run(capture(ws_url)))
    finally:
        for p in (browser, server):
            try:
                os.killpg(p.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
            p.wait(timeout=10)
        shutil.rmtree(profile, ignore_errors=True)
    return png


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m experiments.replay", description=__doc__.split("\n\n")[0])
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
        print(f"screenshot: {screenshot(Path(target), Path(args.screenshot))}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
