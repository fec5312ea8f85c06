"""Rerun sink and replay: write recordings with save:PATH, read them back with Rerun's own
reader (rerun.chunk.RrdReader), and check entity paths, generations and values."""

import json
import uuid
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
import yaml

from test_pareto import brute_first_front as first_front
from trgo_jax import terrains
from trgo_jax.robots import hexapod
from trgo_jax.study.core.cell import read_cell
from trgo_jax.viz import replay
from trgo_jax.viz.rerun_mode import parse_mode
from trgo_jax.viz.rerun_sink import RerunSink, cell_path

PENALTY = 100.0
REPO = Path(__file__).resolve().parents[1]


# --------------------------------------------------------------------------- reading back

def read_rrd(path):
    """entity path -> {column: [values]} for the recording store, rows of all chunks merged and
    sorted by the ``generation`` or ``sim_time`` index when present; static rows under
    ``entity + ':static'``."""
    reader = rr.chunk.RrdReader(path)
    rows = defaultdict(list)
    for ch in reader.stream():
        rb = ch.to_record_batch()
        key = ch.entity_path + (":static" if ch.is_static else "")
        cols = [n for n in rb.schema.names if n not in ("rerun.controls.RowId", "log_time")]
        data = {n: rb.column(n).to_pylist() for n in cols}
        for i in range(rb.num_rows):
            rows[key].append({n: data[n][i] for n in cols})
    out = {}
    for key, rs in rows.items():
        index = next((t for t in ("generation", "sim_time") if t in rs[0]), None)
        if index is not None:
            rs = sorted(rs, key=lambda r: r[index])
        cols = {n for r in rs for n in r}
        out[key] = {n: [r.get(n) for r in rs] for n in cols}
    return out


def read_blueprint(path):
    """The last blueprint sent, as a tree: ('container', kind, name, shares, children, index of
    the active tab) or ('view', class, name, origin, contents); and the time panel's timeline."""
    import pyarrow as pa

    reader = rr.chunk.RrdReader(path)
    stores = reader.blueprints()
    assert stores, "no blueprint in the recording"

    def sent_at(store):  # each send_blueprint is a store of its own; the viewer shows the last
        return max(ch.to_record_batch().column("log_time").cast(pa.int64()).to_pylist()[-1]
                   for ch in reader.stream(store=store) if ch.entity_path == "/viewport")

    parts = defaultdict(dict)
    for ch in reader.stream(store=max(stores, key=sent_at)):
        rb = ch.to_record_batch()
        for n in rb.schema.names:
            if ":" in n:
                parts[ch.entity_path][n.split(":")[1]] = rb.column(n).to_pylist()[-1]

    def node(ref):
        p = parts["/" + ref]
        if ref.startswith("container/"):
            active = p.get("active_tab")
            return ("container", p["container_kind"][0], (p.get("display_name") or [None])[0],
                    p.get("col_shares"), [node(c) for c in p["contents"]],
                    p["contents"].index(active[0]) if active else None)
        q = parts["/" + ref + "/ViewContents"]["query"]
        return ("view", p["class_identifier"][0], p["display_name"][0], p["space_origin"][0], q)

    root = uuid.UUID(bytes=bytes(parts["/viewport"]["root_container"][0]))
    return node(f"container/{root}"), parts["/time_panel"]["timeline"][0]


# --------------------------------------------------------------------------- modes

@pytest.mark.parametrize("mode, parsed", [
    ("off", ("off", None)), ("spawn", ("spawn", None)), ("save:a/b.rrd", ("save", "a/b.rrd")),
    ("connect", ("connect", None)),
    ("connect:rerun+http://127.0.0.1:9876/proxy", ("connect", "rerun+http://127.0.0.1:9876/proxy")),
])
def test_parse_mode(mode, parsed):
    assert parse_mode(mode) == parsed


@pytest.mark.parametrize("mode, fragment", [
    ("save:", "save:PATH"), ("save", "save:PATH"), ("connect:localhost:9876", "rerun+http://"),
    ("file:x.rrd", "allowed: off | spawn | save:PATH"), ("spawn:now", "allowed"), (None, "string"),
])
def test_bad_modes_say_what_is_allowed(mode, fragment):
    with pytest.raises(ValueError, match="rerun") as e:
        RerunSink().open(mode)
    assert fragment in str(e.value)


def test_off_logs_nothing(tmp_path):
    sink = RerunSink().open("off")
    assert not sink.enabled
    sink.log_terrain("E1/nsga2/random/s0", terrains.load("E1"))
    sink.log_generation("E1/nsga2/random/s0", 0, np.ones((4, 2)), np.ones(4, bool), {"hv": 1.0})
    sink.log_trajectory("E1/nsga2/random/s0", np.zeros((3, 3)), np.tile([1.0, 0, 0, 0], (3, 1)), 0.01)
    sink.send_blueprint()
    sink.close()
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- sink round trip

@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    """Two cells on E1 and one on E2, 4 generations each, with failed rows; a trajectory."""
    path = tmp_path_factory.mktemp("rrd") / "sub" / "run.rrd"
    rng = np.random.default_rng(0)
    cells = [cell_path("E1", "nsga2", "random", 0), cell_path("E1", "nsga2", "trgo", 0),
             cell_path("E2", "nsga2", "platdata", 3)]
    logged = {}
    sink = RerunSink().open(f"save:{path}")
    sink.send_blueprint()  # before anything is logged, as the sweep does
    for c in cells:
        sink.log_terrain(c, terrains.load(c.split("/")[0]))
        for g in range(4):
            F = np.column_stack([rng.uniform(1, 20, 30), rng.uniform(0.1, 2, 30)])
            F[rng.random(30) < 0.2] = PENALTY
            mask = first_front(F)
            metrics = {"f1_mean": F[:, 0].mean(), "f2_mean": F[:, 1].mean(), "hv": 10.0 + g,
                       "success_rate": rng.random(), "evals": 30 * (g + 1)}
            # The E2 cell leaves the first front to the sink.
            sink.log_generation(c, g, F, None if c.startswith("E2") else mask, metrics,
                                ref=(25.0, 10.0))
            logged[c, g] = (F, mask, metrics)
    T = 50
    t = np.arange(T) * 0.01
    pos = np.column_stack([0.2 * t, 0.01 * np.sin(9 * t), 0.25 + 0.01 * np.cos(5 * t)])
    ang = 0.1 * np.sin(4 * t)
    quat = np.column_stack([np.cos(ang / 2), np.zeros(T), np.zeros(T), np.sin(ang / 2)])
    sink.log_trajectory(cells[0], pos, quat, 0.01)
    sink.close()
    return path, cells, logged, (pos, quat), read_rrd(path)


def test_entity_paths(synthetic):
    _, cells, _, _, data = synthetic
    expect = {"/fronts/E1", "/fronts/E2", "/world/E1/terrain:static", "/world/E2/terrain:static",
              f"/world/{cells[0]}/trajectory:static", f"/world/{cells[0]}/torso"}
    for c in cells:
        expect |= {f"/fronts/{c}/population", f"/fronts/{c}/front"}
        for m in ("f1_mean", "f2_mean", "hv", "success_rate", "evals"):
            expect |= {f"/curves/{m}/{c}", f"/curves/{m}/{c}:static"}
    assert set(data) - {"/__properties:static"} == expect


def test_generations_and_values(synthetic):
    _, cells, logged, _, data = synthetic
    for c in cells:
        for m in ("f1_mean", "hv", "evals"):
            d = data[f"/curves/{m}/{c}"]
            assert d["generation"] == [0, 1, 2, 3]
            assert np.allclose([v[0] for v in d["Scalars:scalars"]],
                               [logged[c, g][2][m] for g in range(4)])
        assert data[f"/curves/hv/{c}:static"]["SeriesLines:names"] == [[f"{c} hv"]]
        front, pop = data[f"/fronts/{c}/front"], data[f"/fronts/{c}/population"]
        assert front["generation"] == pop["generation"] == [0, 1, 2, 3]
        for g in range(4):
            F, mask, _ = logged[c, g]
            ok = (F < PENALTY).all(axis=1)
            # x = St (f2), y = 1/Wv (f1), as in the paper's figures; failed rows left out.
            assert np.allclose(front["Points2D:positions"][g], F[mask & ok][:, ::-1], rtol=1e-6)
            assert np.allclose(pop["Points2D:positions"][g], F[~mask & ok][:, ::-1], rtol=1e-6)
    # Front axes scaled per generation by the spread over the terrain's cells (square aspect),
    # y up.
    frame = data["/fronts/E1"]
    for g in range(4):
        both = np.concatenate([logged[c, g][0] for c in cells[:2]])
        spread = np.ptp(both[(both < PENALTY).all(axis=1)], axis=0)
        last = max(i for i, t in enumerate(frame["generation"]) if t == g)  # the latest write
        assert np.allclose(frame["Transform3D:scale"][last], [1 / spread[1], -1 / spread[0], 1.0],
                           rtol=1e-6)


def test_terrain_mesh_matches_heights(synthetic):
    data = synthetic[4]
    t = terrains.load("E1")
    mesh = data["/world/E1/terrain:static"]
    V = np.asarray(mesh["Mesh3D:vertex_positions"][0])
    assert V.shape == (terrains.GRID ** 2, 3)
    assert np.allclose(V[:, 2], t.heights.ravel(), atol=1e-6)
    r, c = 10, 100  # vertex r * GRID + c sits at (x = -half + c cell, y = -half + r cell)
    assert np.allclose(V[r * terrains.GRID + c], [-3 + c * t.cell, -3 + r * t.cell, t.heights[r, c]],
                       atol=1e-5)
    assert np.asarray(mesh["Mesh3D:triangle_indices"][0]).shape == (2 * (terrains.GRID - 1) ** 2, 3)


def test_trajectory_and_pose(synthetic):
    _, cells, _, (pos, quat), data = synthetic
    strip = data[f"/world/{cells[0]}/trajectory:static"]["LineStrips3D:strips"][0][0]
    assert np.allclose(strip, pos, atol=1e-6)
    torso = data[f"/world/{cells[0]}/torso"]
    rows = [i for i, v in enumerate(torso["Transform3D:translation"]) if v is not None]
    assert len(rows) == len(pos)
    assert np.allclose([torso["Transform3D:translation"][i][0] for i in rows], pos, atol=1e-6)
    assert np.allclose([torso["Transform3D:quaternion"][i][0] for i in rows],
                       quat[:, [1, 2, 3, 0]], atol=1e-6)  # Rerun stores x y z w
    t = np.array([torso["sim_time"][i].total_seconds() for i in rows])
    assert np.allclose(t, np.arange(len(pos)) * 0.01, atol=1e-6)


def test_blueprint_fronts_curves_scene_side_by_side(synthetic):
    (kind, ckind, _, shares, cols, _), timeline = read_blueprint(synthetic[0])
    assert timeline == "generation"
    assert ckind == rr.blueprint.components.ContainerKind.Horizontal.value and len(cols) == 3
    assert [c[2] for c in cols] == ["fronts", "curves", "scene"]
    fronts, curves, scene = cols
    # The blueprint sent before logging was refreshed as terrains and metrics appeared.
    assert [(v[1], v[2], v[3], v[4]) for v in fronts[4]] == [
        ("2D", "front E1: x St, y 1/Wv", "/fronts", ["/fronts/E1/**"]),
        ("2D", "front E2: x St, y 1/Wv", "/fronts", ["/fronts/E2/**"])]
    assert [(v[1], v[3]) for v in curves[4]] == [("TimeSeries", f"/curves/{m}")
                                                 for m in ("f1_mean", "f2_mean", "hv", "success_rate")]
    assert [(v[1], v[3]) for v in scene[4]] == [("3D", "/world/E1"), ("3D", "/world/E2")]
    assert fronts[5] == scene[5] == 1  # the newest terrain's tabs are active


def test_a_generation_logs_each_row_once_and_compiles_nothing(tmp_path):
    """What keeps a generation's logging cheap beside its simulation (docs/rerun.md, "Cost"): per
    generation and cell one row per metric, per front part and for the front's transform; the
    series styles once, the blueprint again only when the layout changes; the first front found
    in numpy, no JAX program compiled. benchmarks/rerun_logging.py measures the time it takes."""
    import jax

    rng = np.random.default_rng(1)
    F = np.column_stack([rng.uniform(1, 20, 200), rng.uniform(0.1, 2, 200)])
    metrics = {f"m{i}": float(i) for i in range(10)}
    cell, path = "E1/a/b/s0", tmp_path / "cost.rrd"
    compiled = []

    def listener(event, *_, **__):
        if event.startswith("/jax/core/compile/"):
            compiled.append(event)

    jax.monitoring.register_event_duration_secs_listener(listener)
    try:
        with RerunSink().open(f"save:{path}") as sink:
            sink.send_blueprint()
            sink.log_terrain(cell, terrains.load("E1"))
            for g in range(51):
                sink.log_generation(cell, g, F, None, metrics)  # the first front left to the sink
    finally:
        jax.monitoring.unregister_event_duration_listener(listener)
    assert compiled == []
    rows = {key: len(next(iter(cols.values()))) for key, cols in read_rrd(path).items()}
    per_generation = {f"/fronts/{cell}/front", f"/fronts/{cell}/population", "/fronts/E1",
                      *(f"/curves/m{i}/{cell}" for i in range(10))}
    once = {"/world/E1/terrain:static", *(f"/curves/m{i}/{cell}:static" for i in range(10))}
    assert rows == {"/__properties:static": 1, **dict.fromkeys(per_generation, 51), **dict.fromkeys(once, 1)}
    # sent before logging, then on the new terrain and on the first metrics: never per generation
    assert len(rr.chunk.RrdReader(path).blueprints()) == 3


# --------------------------------------------------------------------------- replay

def write_run(root, episode_s=0.3):
    """A run folder as experiments.sweep writes it: config.yaml and cells/ID.npz with info,
    final X/F, hist_* per generation and pop_* metrics (trgo_jax.study.core.cell.write_cell)."""
    rng = np.random.default_rng(2)
    (root / "cells").mkdir(parents=True)
    (root / "source").mkdir()
    (root / "config.yaml").write_text(yaml.safe_dump({"simulation": {"episode_s": episode_s}}))
    G, N = 3, 12
    X = np.clip(hexapod.sample(__import__("jax").random.PRNGKey(0), N), 0, 1).astype(np.float32)
    X[0] = np.asarray(hexapod.tripod())
    F = np.column_stack([rng.uniform(2, 20, N), rng.uniform(0.2, 2, N)])
    F[0] = (1.5, 0.3)  # the tripod: fastest and successful
    F[1] = (1.0, PENALTY)  # faster on paper but failed
    hist = {"gen": np.arange(G + 1), "evals": N * np.arange(1, G + 2), "hv": rng.random(G + 1),
            "f1_mean": rng.uniform(5, 9, G + 1), "success_rate": rng.random(G + 1)}
    info = {"cell": "E1__nsga2__trgo__s4", "phase": "target", "terrain": "E1", "algorithm": "nsga2",
            "strategy": "trgo", "seed": 4, "penalty": PENALTY, "hv_ref": [25.0, 10.0]}
    success = np.zeros(N, bool)
    success[[0, 3]] = True
    np.savez(root / "cells" / "E1__nsga2__trgo__s4.npz", X=X, F=F, info=np.array(json.dumps(info)),
             pop_success=success, **{f"hist_{k}": v for k, v in hist.items()})
    src = dict(info, cell="nsga2__s4", phase="source", terrain="E0", strategy="random")
    hist_F = np.stack([F + g for g in range(G + 1)])  # per-generation fronts, when stored
    np.savez(root / "source" / "nsga2__s4.npz", X=X, F=F, info=np.array(json.dumps(src)),
             hist_F=hist_F, **{f"hist_{k}": v for k, v in hist.items()})
    return X, F, hist, hist_F


def test_replay_cli_round_trip(tmp_path):
    X, F, hist, hist_F = write_run(tmp_path / "run")
    rrd = tmp_path / "replay.rrd"
    assert replay.main([str(tmp_path / "run"), "--rerun", f"save:{rrd}"]) == 0
    data = read_rrd(rrd)
    tgt, src = "E1/nsga2/trgo/s4", "E0/nsga2/source/s4"
    for c in (tgt, src):
        for m in ("hv", "f1_mean", "evals", "success_rate"):
            d = data[f"/curves/{m}/{c}"]
            assert d["generation"] == [0, 1, 2, 3]
            assert np.allclose([v[0] for v in d["Scalars:scalars"]], hist[m])
    # Without hist_F only the final front is known: logged at the last generation.
    front = data[f"/fronts/{tgt}/front"]
    assert front["generation"] == [3]
    ok = (F < PENALTY).all(axis=1)
    assert np.allclose(front["Points2D:positions"][0], F[first_front(F) & ok][:, ::-1])
    # With hist_F every generation's front is logged.
    sfront = data[f"/fronts/{src}/front"]
    assert sfront["generation"] == [0, 1, 2, 3]
    for g in range(4):
        Fg = hist_F[g]
        okg = (Fg < PENALTY).all(axis=1)
        assert np.allclose(sfront["Points2D:positions"][g], Fg[first_front(Fg) & okg][:, ::-1])
    assert {"/world/E1/terrain:static", "/world/E0/terrain:static"} <= set(data)
    # Best gait = row 0 (fastest successful; row 1 failed): simulated, it walks like the
    # evaluator says.
    strip = np.asarray(data[f"/world/{tgt}/trajectory:static"]["LineStrips3D:strips"][0][0])
    pos, quat, dt = replay.gait_trajectory(terrains.load("E1"), X[0], episode_s=0.3)
    assert strip.shape == (31, 3) and dt == pytest.approx(0.01)
    assert np.allclose(strip, pos, atol=1e-5)
    from trgo_jax.sim import make_evaluator

    _, m = make_evaluator("E1", backend="native", episode_s=0.3, nthread=1)(X[:1])
    assert np.allclose(pos[-1, :2] - pos[0, :2], [m["dx"][0], m["dy"][0]], atol=1e-4)
    assert np.allclose(np.linalg.norm(quat, axis=1), 1.0, atol=1e-6)


def test_replay_cell_filter_and_errors(tmp_path, capsys):
    write_run(tmp_path / "run")
    rrd = tmp_path / "one.rrd"
    assert replay.main([str(tmp_path / "run"), "--cell", "E1/*", "--no-gait",
                        "--rerun", f"save:{rrd}"]) == 0
    data = read_rrd(rrd)
    assert not any("/source/" in k or "E0" in k for k in data)
    assert not any("trajectory" in k for k in data)
    assert replay.main([str(tmp_path / "run"), "--cell", "E3/*", "--rerun", f"save:{rrd}"]) == 2
    assert "no cell matches" in capsys.readouterr().err
    assert replay.main([str(tmp_path), "--rerun", f"save:{rrd}"]) == 2
    assert "no result files" in capsys.readouterr().err
    assert replay.main([str(tmp_path / "run"), "--rerun", "off"]) == 2


# --------------------------------------------------------------------------- through the sweep

TINY_SWEEP = {
    "name": "tiny", "seeds": [0], "backend": "native", "simulation": {"episode_s": 0.3},
    "source": {"terrain": "E0", "algorithm": "same", "pop_size": 8, "generations": 2, "pop_s": 4},
    "targets": ["E1"], "algorithms": ["nsga2"], "strategies": ["random", "platdata"],
    "pop_size": 8, "generations": 3, "benchmark_generation": 1, "checkpoint_every": 2,
}


def test_sweep_streams_to_a_recording_that_matches_its_result_files(tmp_path):
    from trgo_jax import cli

    cfg = tmp_path / "tiny.yaml"
    cfg.write_text(yaml.safe_dump(TINY_SWEEP))
    run, rrd = tmp_path / "run", tmp_path / "live.rrd"
    assert cli.sweep(["--config", str(cfg), "--out", str(run), "--rerun", f"save:{rrd}",
                       "--no-progress"]) == 0
    data = read_rrd(rrd)
    files = sorted((run / "cells").glob("*.npz")) + sorted((run / "source").glob("*.npz"))
    assert len(files) == 3  # the source run and two target cells
    walked = 0
    for f in files:
        cell = read_cell(f)
        path = replay.entity_path(cell)
        src = cell.phase == "source"
        G = TINY_SWEEP["source"]["generations"] if src else TINY_SWEEP["generations"]
        hist = json.loads(f.with_suffix(".json").read_text())["history"]
        for m in ("f1_mean", "f2_mean", "hv", "success_rate", "evals"):
            d = data[f"/curves/{m}/{path}"]
            assert d["generation"] == list(range(G + 1)) == hist["gen"]
            assert np.allclose([v[0] for v in d["Scalars:scalars"]], hist[m])
        front = data[f"/fronts/{path}/front"]
        assert front["generation"] == list(range(G + 1))
        F = np.asarray(cell.F, np.float64)
        ok = (F < cell.penalty).all(axis=1)
        assert np.allclose(front["Points2D:positions"][-1], F[first_front(F) & ok][:, ::-1], rtol=1e-6)
        hist_F = cell.hist_F
        for g in range(G + 1):
            Fg = np.asarray(hist_F[g], np.float64)
            okg = (Fg < cell.penalty).all(axis=1)
            assert np.allclose(front["Points2D:positions"][g], Fg[first_front(Fg) & okg][:, ::-1],
                               rtol=1e-6)
        # The best gait's torso path: re-simulated from the result file, it is what was logged.
        best = replay.best_index(cell)
        if best is not None:
            strip = np.asarray(data[f"/world/{path}/trajectory:static"]["LineStrips3D:strips"][0][0])
            pos, _, _ = replay.gait_trajectory(terrains.load(cell.terrain), cell.X[best],
                                               **TINY_SWEEP.get("simulation", {}))
            assert np.allclose(strip, pos, atol=1e-5)
            assert f"/world/{path}/torso" in data
            walked += 1
    assert walked >= 1
    assert {"/world/E0/terrain:static", "/world/E1/terrain:static"} <= set(data)
    (_, _, _, _, cols, _), _ = read_blueprint(rrd)
    assert [v[2].split(":")[0] for v in cols[0][4]] == ["front E0", "front E1"]

    # The replay of the run folder logs the same curves and fronts under the same paths.
    again = tmp_path / "replay.rrd"
    assert replay.main([str(run), "--no-gait", "--rerun", f"save:{again}"]) == 0
    redo = read_rrd(again)
    for key, d in data.items():
        if key.startswith(("/curves/", "/fronts/")) and not key.endswith(":static"):
            for col in ("Scalars:scalars", "Points2D:positions"):
                if col in d:
                    assert redo[key]["generation"] == d["generation"]
                    assert np.allclose(np.concatenate([np.ravel(v) for v in redo[key][col]]),
                                       np.concatenate([np.ravel(v) for v in d[col]]))


def test_closing_a_sink_nobody_receives_is_bounded(tmp_path):
    """A viewer or server that never takes the data (here: nothing listens on the port) must not
    hold the caller up: close() gives up after its timeout, says so, and the process exits."""
    import socket
    import subprocess
    import sys

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    code = (
        "import numpy as np\n"
        "from trgo_jax.viz.rerun_sink import RerunSink\n"
        f"sink = RerunSink().open('connect:rerun+http://127.0.0.1:{port}/proxy')\n"
        "sink.log_generation('E1/nsga2/trgo/s0', 0, np.ones((4, 2)), None, {'hv': 1.0})\n"
        "print('delivered' if sink.close(timeout_s=1.0) else 'dropped', flush=True)\n"
        "import os; os._exit(0)\n")  # the exit's own wait for the server is rerun's, and bounded too
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "dropped"
    assert f"rerun connect:rerun+http://127.0.0.1:{port}/proxy: the recording was not delivered within 1 s" in out.stderr
