"""End to end with the real native simulator at tiny size: kill -9 and resume, shards, charges.

Three runs of the same config: A is killed with SIGKILL once a target cell has finished and
another has a checkpoint, then restarted; B runs as two shards (--shard 0/2, --shard 1/2) in
parallel processes sharing one run folder. Every number except wall time must agree. A fourth,
C, differs only in checkpointing never on its own: it gets SIGINT (a graceful stop) once its
first unit has started, must leave a checkpoint of the generation it was in, and resume to A's
numbers.
The processes share a fresh JAX persistent compilation cache (compile once, not four times).
"""

import gzip
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
N, M, G = 8, 4, 3  # population, POP_S, generations
ES_POP, ES_GENS = 2, 1
CFG = {
    "name": "tiny", "seeds": [0], "backend": "native", "simulation": {"episode_s": 0.5},
    "source": {"terrain": "E0", "pop_size": N, "generations": 2, "pop_s": M},
    "targets": ["E1"], "algorithms": ["nsga2"], "strategies": ["random", "platdata", "trgo"],
    "pop_size": N, "generations": G, "benchmark_generation": 1, "checkpoint_every": 1,
    "transfer": {"solver": "es", "dim": 2, "solver_options": {"population_size": ES_POP, "generations": ES_GENS}},
}


RESUMED_CODE = "resumed-by-test"
CFG_C = dict(CFG, checkpoint_every=100)  # checkpoints come only from the initial population and the stop


def _cmd(cfg_path, out, *extra):
    return [sys.executable, "-m", "experiments.sweep", "--config", str(cfg_path), "--out", str(out),
            "--no-progress", *extra]


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _drop_segments(path):
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays["meta"]))
    assert meta.pop("segments")[0]["from"] == -1
    arrays["meta"] = np.array(json.dumps(meta))
    np.savez(path, **arrays)
    (path.parent / "SHA256SUMS").unlink()  # as a folder written before it kept checksums


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("sweep")
    cfg_path = root / "tiny.yaml"
    cfg_path.write_text(yaml.safe_dump(CFG))
    cfg_c = root / "tiny_c.yaml"
    cfg_c.write_text(yaml.safe_dump(CFG_C))
    a, b, c = root / "A", root / "B", root / "C"
    kw = dict(cwd=REPO, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    stopped = subprocess.Popen(_cmd(cfg_c, c), **kw)
    victim = subprocess.Popen(_cmd(cfg_path, a), **kw)
    killed_with, interrupted = None, False
    deadline = time.time() + 240
    while time.time() < deadline and (victim.poll() is None or (stopped.poll() is None and not interrupted)):
        if killed_with is None and victim.poll() is None:
            done = list((a / "cells").glob("*.npz"))
            # a checkpoint of a unit still running (a finished unit's lasts until it is removed)
            ckpts = [p for p in (a / "checkpoints").glob("E1__*.npz") if p.name not in {d.name for d in done}]
            if done and ckpts:
                killed_with = {p.name: p.stat().st_mtime_ns for p in done}
                victim.send_signal(signal.SIGKILL)
        if not interrupted and stopped.poll() is None and (c / "checkpoints" / "source__nsga2__s0.npz").exists():
            stopped.send_signal(signal.SIGINT)  # C's first checkpoint: its initial population
            interrupted = True
        time.sleep(0.02)
    victim.wait()
    stopped_out = stopped.communicate(timeout=240)
    stopped_ckpts = sorted(p.name for p in (c / "checkpoints").glob("*.npz"))
    assert killed_with is not None, f"the run ended before it could be killed: {victim.communicate()[1][-2000:]}"
    assert "source__nsga2__s0.npz" in stopped_ckpts, stopped_out[1][-2000:]
    _drop_segments(c / "checkpoints" / "source__nsga2__s0.npz")  # as checkpoints written before them
    # shard 1 also streams to a Rerun file: the sink must not change any number
    rrd = root / "B1.rrd"
    shards = [subprocess.Popen(_cmd(cfg_path, b, "--shard", "0/2"), **kw),
              subprocess.Popen(_cmd(cfg_path, b, "--shard", "1/2", "--rerun", f"save:{rrd}"), **kw)]
    # C resumes as other code would: its results must say which generations each version computed
    resumed_c = subprocess.Popen(_cmd(cfg_c, c), **dict(kw, env=dict(kw["env"], TRGO_CODE_VERSION=RESUMED_CODE)))
    resumed = subprocess.run(_cmd(cfg_path, a), timeout=240, **kw)
    resumed_c_out = resumed_c.communicate(timeout=240)
    outs = [p.communicate(timeout=240) for p in shards]
    assert all(p.returncode == 0 for p in shards), [o[1][-2000:] for o in outs]
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    assert resumed_c.returncode == 0, resumed_c_out[1][-3000:]
    return {"A": a, "B": b, "C": c, "killed_with": killed_with, "resumed_stderr": resumed.stderr,
            "victim_rc": victim.returncode, "rrd": rrd, "stopped_rc": stopped.returncode,
            "stopped_stderr": stopped_out[1], "stopped_ckpts": stopped_ckpts, "resumed_c_stderr": resumed_c_out[1]}


def _cell(folder, name):
    with np.load(folder / "cells" / f"{name}.npz") as z:
        return {k: z[k] for k in z.files}


CELLS = [f"E1__nsga2__{s}__s0" for s in ("random", "platdata", "trgo")]


def test_killed_run_resumes_without_recomputing(runs):
    assert runs["victim_rc"] == -signal.SIGKILL
    a = runs["A"]
    # finished cells were skipped, not rewritten; an unfinished one resumed from its checkpoint
    for name, mtime in runs["killed_with"].items():
        assert (a / "cells" / name).stat().st_mtime_ns == mtime
    assert "resumed E1__nsga2__" in runs["resumed_stderr"]
    assert sorted(p.name for p in (a / "cells").glob("*.npz")) == sorted(f"{c}.npz" for c in CELLS)
    assert not list((a / "checkpoints").glob("*.npz"))  # finished units drop their checkpoints


def test_resumed_and_sharded_runs_agree_exactly(runs):
    for name in CELLS:
        ca, cb = _cell(runs["A"], name), _cell(runs["B"], name)
        assert set(ca) == set(cb)
        for k in ca:
            if k in ("hist_wall_s", "info"):
                continue
            assert np.array_equal(ca[k], cb[k]), (name, k)
        ia, ib = json.loads(str(ca["info"])), json.loads(str(cb["info"]))
        assert ia["init_evals"] == ib["init_evals"]
    with np.load(runs["A"] / "source" / "nsga2__s0.npz") as sa, np.load(runs["B"] / "source" / "nsga2__s0.npz") as sb:
        assert np.array_equal(sa["pop_s_X"], sb["pop_s_X"]) and np.array_equal(sa["F"], sb["F"])
    # the strategies really differ (keys are per cell): different initial populations
    X = [_cell(runs["A"], n)["X"] for n in CELLS]
    assert not np.array_equal(X[0], X[1]) and not np.array_equal(X[0], X[2])


def test_interrupted_run_stops_gracefully_and_resumes_to_the_same_numbers(runs):
    assert runs["stopped_rc"] == 130, runs["stopped_stderr"][-3000:]
    err = runs["stopped_stderr"]
    assert "SIGINT: stopping after the current generation" in err and "run the same command to resume" in err
    # units run concurrently in two phases: first the source run and Random (which needs no
    # source), then the transfer strategies. The signal came at the source's generation-0
    # checkpoint, so the source and Random checkpointed (with checkpoint_every=100 only the stop
    # writes a checkpoint past generation 0) and PlatData and Tr-GO did not start
    assert runs["stopped_ckpts"] == ["E1__nsga2__random__s0.npz", "source__nsga2__s0.npz"], runs["stopped_ckpts"]
    assert "2 unit(s) checkpointed, 2 not started" in err
    assert re.search(r"resumed source__nsga2__s0 at generation [01]\b", runs["resumed_c_stderr"])
    assert "3 of 3 target cells finished" in (runs["C"] / "report.md").read_text()
    for name in CELLS:
        ca, cc = _cell(runs["A"], name), _cell(runs["C"], name)
        for k in ca:
            if k not in ("hist_wall_s", "info"):
                assert np.array_equal(ca[k], cc[k]), (name, k)


def _segments(path):
    return json.loads(path.read_text())["segments"]


def _check_contiguous(segments, last):
    assert segments[0]["from"] == -1 and segments[-1]["to"] == last  # generation 0 .. last
    assert all(a["to"] == b["from"] for a, b in zip(segments, segments[1:]))
    assert all(s["to"] > s["from"] and s["machine"] for s in segments)


def test_results_record_which_code_computed_which_generations(runs):
    # C's source unit stopped in generation 0 or 1, its checkpoint lost its segments (as one
    # written before they were recorded), and it resumed under another code version
    first, second = _segments(runs["C"] / "source" / "nsga2__s0.json")
    assert first["from"] == -1 and first["to"] in (0, 1) and first["code"] is None and first["machine"] is None
    assert (second["from"], second["to"], second["code"]) == (first["to"], 2, RESUMED_CODE) and second["machine"]
    assert (second["backend"], second["impl"], second["solver"]) == ("native", "jax", "100:50")
    # Random ran beside the source and stopped with it: one part before the stop, by this code,
    # one after; the transfer strategies started after the resume; B's shards never stopped
    before, after = _segments(runs["C"] / "cells" / f"{CELLS[0]}.json")
    _check_contiguous([before, after], G)
    assert before["code"] != RESUMED_CODE and before["code"] and after["code"] == RESUMED_CODE
    for name in CELLS[1:]:
        assert [(s["from"], s["to"], s["code"]) for s in _segments(runs["C"] / "cells" / f"{name}.json")] == [
            (-1, G, RESUMED_CODE)]
    for name in CELLS:
        (only,) = _segments(runs["B"] / "cells" / f"{name}.json")
        _check_contiguous([only], G)
    # A's resumed unit: one part before the kill (up to its checkpoint), one after
    parts = [_segments(runs["A"] / "cells" / f"{name}.json") for name in CELLS]
    for seg in parts:
        _check_contiguous(seg, G)
    assert any(len(seg) == 2 for seg in parts), parts
    assert "(**mixed: cells were computed by different code versions**)" in (runs["C"] / "report.md").read_text()


def test_external_cells_are_skipped(runs, tmp_path):
    """A folder with the config, the source runs and external_cells.txt (cells finished in another
    copy of the folder, for a study split between machines) computes only the unlisted cell."""
    d = tmp_path / "D"
    (d / "source").mkdir(parents=True)
    shutil.copy(runs["A"] / "config.yaml", d / "config.yaml")
    for f in (runs["A"] / "source").iterdir():
        shutil.copy(f, d / "source" / f.name)
    (d / "external_cells.txt").write_text(f"{CELLS[0]}\n{CELLS[2]}\n")  # PlatData is left: no TCA to compile
    out = subprocess.run(_cmd(d / "config.yaml", d), cwd=REPO, env=_env(),
                         capture_output=True, text=True, timeout=240)
    assert out.returncode == 0, out.stderr[-3000:]
    assert "1 of 1 unit(s) finished" in out.stderr and "3 done before" in out.stderr  # + the source
    assert sorted(p.name for p in (d / "cells").glob("*.npz")) == [f"{CELLS[1]}.npz"]
    ca, cd = _cell(runs["A"], CELLS[1]), _cell(d, CELLS[1])
    for k in ca:
        if k not in ("hist_wall_s", "info"):
            assert np.array_equal(ca[k], cd[k]), k


def test_a_folder_is_not_resumed_with_other_physics(runs):
    """impl 'auto' and the solver default depend on the machine: a folder moved to another one must
    not mix, say, MJX-JAX's and Warp's objectives, or two solvers, in one study."""
    from trgo_jax.study.core import runfolder
    from trgo_jax.study.core.config import ConfigError

    run = runfolder.RunFolder(runs["A"])
    assert set(runfolder.recorded_simulations(run)) == {("native", "jax", "100:50")}
    runfolder.check_same_simulation(run, {"backend": "native", "impl": "jax", "solver": "100:50"})
    for other, needle in ((("mjx", "warp", "100:50"), "impl warp"), (("mjx", "jax", "8:8"), "solver 8:8")):
        with pytest.raises(ConfigError, match=rf"simulated with backend native, impl jax, solver 100:50 \(.*\.json\); "
                                              rf"this run would simulate with .*{needle}"):
            runfolder.check_same_simulation(run, dict(zip(("backend", "impl", "solver"), other)))


def test_rerun_recording_of_a_shard(runs):
    """Shard 1 of 2 ran the PlatData and Tr-GO cells: its recording holds their fronts and curves,
    one row a generation, and the terrain's mesh; not shard 0's Random cell."""
    from _helpers import rrd_rows

    rows = rrd_rows(runs["rrd"])
    for strategy in ("platdata", "trgo"):
        cell = f"E1/nsga2/{strategy}/s0"
        for entity in (f"/fronts/{cell}/front", f"/fronts/{cell}/population",
                       *(f"/curves/{m}/{cell}" for m in ("f1_mean", "f2_mean", "hv", "success_rate", "evals"))):
            assert rows.get(entity) == G + 1, (entity, rows)
    assert rows["/world/E1/terrain:static"] == 1
    assert not any("/random/" in entity for entity in rows), rows


def test_every_simulation_is_charged(runs):
    a = runs["A"]
    budget = {"random": N, "platdata": N, "trgo": (N - M) + M * ES_POP * ES_GENS}
    for s, init in budget.items():
        c = _cell(a, f"E1__nsga2__{s}__s0")
        info = json.loads(str(c["info"]))
        assert info["init_evals"] == init
        assert np.array_equal(c["hist_evals"], init + N * np.arange(G + 1))  # N offspring per generation
        assert np.array_equal(c["hist_gen"], np.arange(G + 1))
        w = c["hist_wall_s"]
        assert w[0] > 0 and np.all(np.diff(w) > 0)
        F = c["F"]
        assert F.shape == (N, 2) and np.all(np.isfinite(F)) and np.all(F > 0)
        assert np.allclose(c["hist_f1_mean"][-1], F[:, 0].mean(), rtol=1e-6)
        # population metrics follow the rows through selection: penalised rows are fallen or reversed
        fails = c["pop_fell"] | c["pop_reversed"]
        assert np.array_equal(fails, F[:, 0] >= 100.0)
        assert np.isclose(c["hist_success_rate"][-1], c["pop_success"].mean())
    with np.load(a / "source" / "nsga2__s0.npz") as z:
        assert np.array_equal(z["hist_evals"], N * np.arange(3) + N)
        assert z["pop_s_X"].shape == (M, 54)


def test_report_summary_and_plots(runs):
    a = runs["A"]
    text = (a / "report.md").read_text()
    assert "3 of 3 target cells finished" in text
    assert "Table III analogue" in text and "NSGA-II Tr-GO" in text
    lines = (a / "summary.csv").read_text().strip().splitlines()
    assert len(lines) == 4 and lines[0].startswith("terrain,algorithm,strategy,seed")
    trgo = [l for l in lines if ",trgo," in l][0].split(",")
    header = lines[0].split(",")
    assert float(trgo[header.index("init_evals")]) == (N - M) + M * ES_POP * ES_GENS
    # Tr-GO reaches its own benchmark by the benchmark generation, by definition
    assert float(trgo[header.index("gens_to_f1")]) <= 1 and float(trgo[header.index("gens_to_f2")]) <= 1
    from _helpers import plot_pixels, shows_colour
    from trgo_jax.viz.plots import COLORS

    for p in ("E1__nsga2__fronts.png", "E1__nsga2__curves.png"):  # Random and Tr-GO in their colours
        img = plot_pixels(a / "plots" / p)
        assert shows_colour(img, COLORS["random"]) and shows_colour(img, COLORS["trgo"]), p
    assert yaml.safe_load((a / "config.yaml").read_text())["generations"] == G
    from benchmarks.machine import cpu_model

    # the machine each result names (3 cells and 1 source run, all computed here)
    assert f"- computed on: {cpu_model()} ({os.cpu_count()} cores) (4);" in text


def test_report_only_uses_the_folders_own_config(runs, tmp_path):
    """--report-only --out F (no --config) reports on F as it was run; the default config would
    be refused (another config's folder)."""
    f = tmp_path / "copy"
    shutil.copytree(runs["A"], f)
    (f / "report.md").unlink()
    env = _env()
    out = subprocess.run([sys.executable, "-m", "experiments.sweep", "--out", str(f), "--report-only"],
                         cwd=REPO, env=env, capture_output=True, text=True, timeout=240)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "3 of 3 target cells finished" in (f / "report.md").read_text()
    refused = subprocess.run([sys.executable, "-m", "experiments.sweep", "--config", "demo", "--out", str(f),
                              "--report-only"], cwd=REPO, env=env, capture_output=True, text=True, timeout=240)
    assert refused.returncode == 2 and "holds results of another config" in refused.stderr


def test_report_from_the_json_alone(runs, tmp_path):
    """A committed results folder keeps each cell's JSON, not its .npz (``trgo publish``): its
    report rebuilds to the same summary and report from the JSON (histories and the final
    population's F and metrics)."""
    f = tmp_path / "json_only"
    publish = [sys.executable, "-m", "trgo_jax.cli", "publish", str(runs["A"]), str(f),
               "--keep-plot", "*__fronts.png"]
    out = subprocess.run(publish, cwd=REPO, env=_env(), capture_output=True, text=True, timeout=240)
    assert out.returncode == 0, out.stderr[-2000:]
    assert not list(f.rglob("*.npz")) and len(list((f / "cells").glob("*.json.gz"))) == 3
    assert (f / "config.yaml").read_bytes() == (runs["A"] / "config.yaml").read_bytes()
    assert (f / "summary.csv").read_text() == (runs["A"] / "summary.csv").read_text()
    drop = ("- written ",)  # when and where the report was written
    body = lambda p: [l for l in p.read_text().splitlines() if not l.startswith(drop)]
    assert body(f / "report.md") == body(runs["A"] / "report.md")
    from _helpers import plot_pixels, shows_colour
    from trgo_jax.viz.plots import COLORS

    assert sorted(p.name for p in (f / "plots").iterdir()) == ["E1__nsga2__fronts.png"]  # only the kept plot
    fronts = plot_pixels(f / "plots" / "E1__nsga2__fronts.png")  # drawn again from the JSON
    assert shows_colour(fronts, COLORS["random"]) and shows_colour(fronts, COLORS["trgo"])
    # a publication published again: the same files, byte for byte
    from trgo_jax.study.analyse.publish import publish as publish_folder

    again = {p.relative_to(tmp_path / "again") for p in publish_folder(f, tmp_path / "again")}
    assert again == {p.relative_to(f) for p in [f / "config.yaml", *f.glob("cells/*.json.gz"),
                                                *f.glob("source/*.json.gz"), *f.glob("throughput/*.json")]}
    assert all((tmp_path / "again" / p).read_bytes() == (f / p).read_bytes() for p in again)
    # a JSON written before it kept the final population (and before the folder kept checksums):
    # refused, and the report is kept
    packed = f / "cells" / f"{CELLS[0]}.json.gz"
    cell = packed.with_suffix("")
    cell.write_text(json.dumps({k: v for k, v in json.loads(gzip.decompress(packed.read_bytes())).items()
                                if k != "final"}))
    packed.unlink()
    (f / "cells" / "SHA256SUMS").unlink()
    before = (f / "report.md").read_text()
    out = subprocess.run([sys.executable, "-m", "experiments.sweep", "--out", str(f), "--report-only"],
                         cwd=REPO, env=_env(), capture_output=True, text=True, timeout=240)
    assert out.returncode == 2 and f"{CELLS[0]}.json, ...) have neither their .npz nor the final" in out.stderr
    assert (f / "report.md").read_text() == before


def test_publish_refuses_an_unfinished_study_before_writing(runs, tmp_path):
    run = tmp_path / "unfinished"
    shutil.copytree(runs["A"], run)
    shutil.copy(run / "source" / "nsga2__s0.npz", run / "checkpoints" / "E1__nsga2__trgo__s0.npz")
    from trgo_jax.study.analyse.publish import main

    dest = tmp_path / "dest"
    assert main([str(run), str(dest)]) == 2 and not dest.exists()
    assert main([str(tmp_path), str(dest)]) == 2 and not dest.exists()  # not a run folder
    # a sweep killed between writing a unit's cells and removing its checkpoint left it behind:
    # the next sweep removes it, and the study can be published
    cfg_path = tmp_path / "tiny.yaml"
    cfg_path.write_text(yaml.safe_dump(CFG))
    swept = subprocess.run(_cmd(cfg_path, run), cwd=REPO, env=_env(), capture_output=True, text=True, timeout=240)
    assert swept.returncode == 0, swept.stderr[-2000:]
    assert "checkpoints/E1__nsga2__trgo__s0.npz removed: its unit E1__nsga2__trgo__s0 has every cell" in swept.stderr
    assert not list((run / "checkpoints").glob("*.npz"))
    assert main([str(run), str(dest)]) == 0


def test_time_limit_stops_gracefully_and_resumes_to_the_same_numbers(runs, tmp_path):
    """--time-limit: the sweep stops by itself (exit status 3, every running unit checkpointed,
    no report), and the same command without it finishes with the numbers of run A."""
    cfg_path = tmp_path / "tiny.yaml"
    cfg_path.write_text(yaml.safe_dump(CFG))
    d = tmp_path / "D"
    kw = dict(cwd=REPO, env=_env(), capture_output=True, text=True, timeout=240)
    bad = subprocess.run(_cmd(cfg_path, d, "--time-limit", "0"), **kw)
    assert bad.returncode == 2 and "--time-limit" in bad.stderr and not d.exists()
    # one unit after another, so that the first starts within the limit (concurrent units start
    # once every terrain's physics is built, which can take longer); the rest runs concurrently
    first = subprocess.run(_cmd(cfg_path, d, "--time-limit", "0.5", "--sequential"), **kw)
    assert first.returncode == 3, first.stderr[-2000:]
    assert "time limit of 0.5 s reached" in first.stderr and not (d / "report.md").exists()
    assert list((d / "checkpoints").glob("*.npz")), "a stopped unit keeps its checkpoint"
    rest = subprocess.run(_cmd(cfg_path, d), **kw)
    assert rest.returncode == 0, rest.stderr[-2000:]
    for name in CELLS:
        ca, cd = _cell(runs["A"], name), _cell(d, name)
        for k in ("X", "F", "hist_evals", "hist_f1_mean", "hist_hv"):
            assert np.array_equal(ca[k], cd[k]), (name, k)


def test_throughput_records_count_every_simulation_once(runs):
    """C stopped gracefully and resumed: its two processes' records together simulated exactly
    the episodes its results charge (no resumed generation was lost, none counted twice)."""
    from trgo_jax.study.analyse import overview
    from trgo_jax.study.core import throughput

    c = runs["C"]
    recs = throughput.load(c)
    assert len(recs) == 2, [r["date"] for r in recs]
    charged = 0
    for folder in (c / "cells", c / "source"):
        for p in folder.glob("*.npz"):
            with np.load(p) as z:
                charged += int(z["hist_evals"][-1])
    assert sum(r["gaits"] for r in recs) == charged
    for r in recs:
        assert r["steps_per_episode"] == 100 and r["steps"] == 100 * r["gaits"]  # 0.5 s / 5 ms
        assert r["backend"] == "native" and r["wall_s"] > 0 and r["steps_per_s"] == r["steps"] / r["wall_s"]
    total = overview.totals(recs)
    assert len(total) == 1 and total[0]["processes"] == 2 and total[0]["gaits"] == charged
    assert "## Throughput" in (runs["A"] / "report.md").read_text()


def test_report_against_another_reference(runs, tmp_path):
    """trgo report --reference random: the paired tables with Random as the reference, Tr-GO and
    PlatData tested against it; an absent strategy is named, exit 2."""
    f = tmp_path / "ref"
    shutil.copytree(runs["A"], f, ignore=shutil.ignore_patterns("locks", "*.npz", "plots"))
    from trgo_jax.study.core import config
    from trgo_jax.study.analyse import report

    text = report.write_against(f, config.load(str(f / "config.yaml")), "random").read_text()
    assert text.startswith("# tiny: every strategy against Random")
    assert "cost to reach Random's benchmark" in text and "| Random | ratio, evaluations |" in text
    rows = [l for l in text.splitlines() if l.startswith("| NSGA-II |")]
    assert any("| Tr-GO |" in l for l in rows) and any("| PlatData |" in l for l in rows)
    table3 = text.split("### Table III, paired by seed: the same")[0]
    assert "| NSGA-II | stability (St) | Random |" not in table3  # the reference is not tested against itself
    assert report.main([str(tmp_path / "missing"), "--reference", "random"]) == 2
    with pytest.raises(ValueError, match="no finished cell of strategy 'best_of_k'; strategies here: random"):
        report.write_against(f, config.load(str(f / "config.yaml")), "best_of_k")
