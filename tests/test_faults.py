"""Fault injection on real sweeps (native MuJoCo, a tiny config; docs/reliability.md lists the faults).

One finished run folder is computed once and copied per test. The scenario then damages a copy
in every way a file can be damaged (truncated and garbage .npz, a truncated JSON, a garbage
config.yaml), starts a sweep on it (A) and freezes it (SIGSTOP) while it holds the folder: a
second sweep and a --fresh one must be refused. A is killed (kill -9), and a third sweep (C),
streaming to a viewer on a machine without a display, must take over A's stale lock, name and
quarantine every damaged file, recompute what they held to the undamaged run's numbers, and
write its report. Reports, comparisons and replays of a damaged folder name what they leave out;
signals are honoured while the sweep starts. The processes share a JAX compilation cache.
"""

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
CFG = {
    "name": "tiny", "seeds": [0], "backend": "native", "simulation": {"episode_s": 0.5},
    "source": {"terrain": "E0", "pop_size": 8, "generations": 2, "pop_s": 4},
    "targets": ["E1"], "algorithms": ["nsga2"], "strategies": ["random", "platdata", "trgo"],
    "pop_size": 8, "generations": 3, "benchmark_generation": 1, "checkpoint_every": 1,
    "transfer": {"solver": "es", "dim": 2, "solver_options": {"population_size": 2, "generations": 1}},
}
CELL = "E1__nsga2__{}__s0"
TIMEOUT = 300  # s: a sweep that hangs fails the test instead of the suite


def _env(cache: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET")}
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")  # the viewer executable
    env["JAX_COMPILATION_CACHE_DIR"] = str(cache)
    env["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"] = "0"
    return env


def _cmd(cfg: Path, out: Path, *extra) -> list[str]:
    return [sys.executable, "-m", "experiments.sweep", "--config", str(cfg), "--out", str(out), "--no-progress", *extra]


def _popen(cmd, env):
    return subprocess.Popen(cmd, cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _run(cmd, env):
    return subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=TIMEOUT)


def _wait_for(predicate, proc, what: str) -> None:
    deadline = time.monotonic() + TIMEOUT
    while not predicate():
        assert proc.poll() is None, f"the sweep ended before {what}: {proc.communicate()[1][-3000:]}"
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.01)


def numbers(folder: Path) -> dict:
    """Every array of every result file, except wall times and the info record (which holds them)."""
    out = {}
    for sub in ("source", "cells"):
        for p in sorted((folder / sub).glob("*.npz")):
            with np.load(p) as z:
                out[f"{sub}/{p.name}"] = {k: z[k] for k in z.files if k not in ("hist_wall_s", "info")}
    return out


def assert_same_numbers(a: Path, b: Path) -> None:
    na, nb = numbers(a), numbers(b)
    assert sorted(na) == sorted(nb)
    for name in na:
        assert sorted(na[name]) == sorted(nb[name]), name
        for k in na[name]:
            assert np.array_equal(na[name][k], nb[name][k]), (name, k)


def truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def trgo() -> str:
    """The installed ``trgo`` command of this environment."""
    exe = Path(sys.executable).with_name("trgo")
    assert exe.exists(), f"{exe} is missing: install the package (pip install -e .)"
    return str(exe)


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    """The undamaged run, computed by the installed ``trgo sweep`` in a directory outside the
    checkout, from a config that extends a built-in one by name (package data): its run folder is
    ./runs/NAME of that directory."""
    root = tmp_path_factory.mktemp("faults")
    cfg = root / "tiny.yaml"
    cfg.write_text(yaml.safe_dump({"extends": "demo", **CFG}))
    env = _env(root / "jax-cache")
    bare = {k: v for k, v in env.items() if k != "PYTHONPATH"}
    out = subprocess.run([trgo(), "sweep", "--config", "tiny.yaml", "--no-progress"], cwd=root, env=bare,
                         capture_output=True, text=True, timeout=TIMEOUT)
    assert out.returncode == 0, out.stderr[-3000:]
    run = root / "runs" / "tiny"
    assert f"report: {Path('runs') / 'tiny' / 'report.md'}" in out.stdout
    assert (run / "report.md").read_text().startswith("# Sweep report: tiny")
    return {"root": root, "cfg": cfg, "env": env, "run": run}


def test_trgo_report_rebuilds_a_run_folder_from_anywhere(base, tmp_path, monkeypatch, capsys):
    from trgo_jax import cli

    run = _copy(base, tmp_path / "run")
    (run / "report.md").unlink()
    (run / "summary.csv").unlink()
    monkeypatch.chdir(tmp_path)
    assert cli.main(["report", "run"]) == 0
    assert (run / "report.md").read_text().startswith("# Sweep report: tiny")
    rows = (run / "summary.csv").read_text().splitlines()
    assert len(rows) == 1 + 3 and rows[0].startswith("terrain,algorithm,strategy,seed")
    assert cli.main(["report", "nowhere"]) == 2
    assert "nowhere: no such run folder" in capsys.readouterr().err


def _copy(base, dest: Path) -> Path:
    shutil.copytree(base["run"], dest)
    return dest


# the damage the scenario does, file by file (the random cell is left unfinished with a checkpoint)
DAMAGED = {
    "config.yaml": "garbage YAML",
    "source/nsga2__s0.npz": "truncated source run",
    "checkpoints/source__nsga2__s0.npz": "garbage checkpoint",
    f"checkpoints/{CELL.format('random')}.npz": "truncated checkpoint",
    f"cells/{CELL.format('platdata')}.npz": "truncated finished cell",
    f"cells/{CELL.format('trgo')}.json": "truncated JSON",
}


@pytest.fixture(scope="module")
def scenario(base, tmp_path_factory):
    run = _copy(base, tmp_path_factory.mktemp("scenario") / "run")
    random_cell = run / "cells" / f"{CELL.format('random')}.npz"
    random_bytes = random_cell.read_bytes()
    random_cell.unlink()  # work for A
    random_cell.with_suffix(".json").unlink()
    cmd, env = _cmd(base["cfg"], run), base["env"]
    a = _popen(cmd, env)
    _wait_for(lambda: any((run / "locks").glob("*.json")), a, "it locked the folder")
    os.kill(a.pid, signal.SIGSTOP)  # a sweep that holds the folder, frozen while the others try
    try:
        second, fresh = _run(cmd, env), _run(cmd + ["--fresh"], env)
    finally:
        os.kill(a.pid, signal.SIGKILL)
        a.communicate()
    # the damage, done while no process runs there (A, killed, left its lock and what it wrote)
    (run / "checkpoints").mkdir(exist_ok=True)
    (run / "checkpoints" / f"{CELL.format('random')}.npz").write_bytes(random_bytes)  # an unfinished unit's
    (run / "config.yaml").write_bytes(b"name: tiny\n  - [: {\x00\xff garbage")
    (run / "checkpoints" / "source__nsga2__s0.npz").write_bytes(os.urandom(4096))
    for name, what in DAMAGED.items():
        if what.startswith("truncated"):
            truncate(run / name)
    c = _run(cmd + ["--rerun", "spawn"], env)
    return {"run": run, "a_pid": a.pid, "a_rc": a.returncode, "second": second, "fresh": fresh, "c": c}


def test_a_second_sweep_and_a_fresh_one_are_refused_while_one_runs(scenario):
    pid = scenario["a_pid"]
    for out, doing in ((scenario["second"], "refusing to compute beside"),
                       (scenario["fresh"], "--fresh would delete the files of")):
        assert out.returncode == 2, out.stderr[-2000:]
        assert re.search(rf"error: run folder .* is in use: {doing} the sweep that holds it, PID {pid} on ", out.stderr)
        assert "Traceback" not in out.stderr
    assert scenario["a_rc"] == -signal.SIGKILL


def test_the_killed_sweeps_lock_is_taken_over_and_a_headless_viewer_holds_nothing_up(scenario):
    c = scenario["c"]
    assert c.returncode == 0, c.stderr[-3000:]
    assert f"taking over the stale lock of PID {scenario['a_pid']} on " in c.stderr
    assert "--rerun spawn: no display here" in c.stderr and "save:PATH" in c.stderr
    assert (scenario["run"] / "report.md").exists() and (scenario["run"] / "summary.csv").exists()
    assert not list((scenario["run"] / "locks").glob("*.json"))  # C released its lock


def test_each_damaged_file_is_named_in_one_line_and_quarantined(scenario):
    run = scenario["run"]
    said = scenario["c"].stderr.splitlines()
    for name in DAMAGED:
        lines = [l for l in said if l.startswith(f"{name} ") and "moved to quarantine/" in l]
        assert len(lines) == 1, (name, said)
        assert re.match(rf"{re.escape(name)} (fails its checksum|is not a readable)", lines[0]), lines[0]
        assert "Traceback" not in scenario["c"].stderr
    moved = {str(p.relative_to(q)) for q in (run / "quarantine").iterdir() for p in q.rglob("*") if p.is_file()}
    assert moved == set(DAMAGED)  # and nothing else


def test_the_repaired_folder_holds_the_numbers_of_an_undamaged_run(scenario, base):
    assert_same_numbers(scenario["run"], base["run"])
    report = (scenario["run"] / "report.md").read_text()
    assert "3 of 3 target cells finished" in report and "Files left out" not in report
    assert yaml.safe_load((scenario["run"] / "config.yaml").read_text()) == yaml.safe_load(
        (base["run"] / "config.yaml").read_text())


def _handles_sigterm(pid: int) -> bool:
    """Whether the process has installed its own SIGTERM handler (trgo_jax.study.stop.install)."""
    status = Path(f"/proc/{pid}/status").read_text()
    caught = int(re.search(r"^SigCgt:\s*([0-9a-f]+)", status, re.M).group(1), 16)
    return bool(caught & (1 << (signal.SIGTERM - 1)))


@pytest.mark.parametrize("signals", [1, 2])
def test_sigint_while_the_sweep_starts(base, tmp_path, signals):
    """One SIGINT while JAX starts stops the sweep before any work (a KeyboardInterrupt raised in one
    of JAX's callbacks would be dropped, and the sweep run to the end); a second one exits at once;
    neither prints a traceback."""
    run = _copy(base, tmp_path / "run")
    for suffix in (".npz", ".json"):
        (run / "cells" / f"{CELL.format('random')}{suffix}").unlink()  # work it would do
    log = tmp_path / "stderr.txt"
    with open(log, "w") as f:
        p = subprocess.Popen(_cmd(base["cfg"], run), cwd=REPO, env=base["env"], stdout=subprocess.DEVNULL, stderr=f)
        _wait_for(lambda: _handles_sigterm(p.pid), p, "its signal handlers were installed")
        os.kill(p.pid, signal.SIGINT)
        if signals == 2:  # once the first is handled (two pending SIGINTs are delivered as one)
            _wait_for(lambda: "SIGINT: stopping" in log.read_text(), p, "the first SIGINT was handled")
            os.kill(p.pid, signal.SIGINT)
        p.wait(timeout=TIMEOUT)
    err = log.read_text()
    assert p.returncode == 130, err[-3000:]
    assert "Traceback" not in err and "SIGINT: stopping" in err
    assert ("SIGINT again: exiting now" in err) == (signals == 2)
    if signals == 1:
        assert re.search(r"stopped before any work|stopped: 0 unit\(s\) checkpointed, 1 not started", err), err
    assert not (run / "cells" / f"{CELL.format('random')}.npz").exists()
    assert not list((run / "locks").glob("*.json"))  # released, even on the way out at once


def test_the_report_leaves_out_and_names_what_it_cannot_read(base, tmp_path, capsys):
    from trgo_jax.study import config, report

    run = _copy(base, tmp_path / "run")
    truncate(run / "cells" / f"{CELL.format('random')}.npz")
    report.write_all(run, config.load(str(base["cfg"])))
    text = (run / "report.md").read_text()
    assert "2 of 3 target cells finished" in text
    assert re.search(rf"- `cells/{CELL.format('random')}.npz` fails its checksum", text)
    assert f"report: left out cells/{CELL.format('random')}.npz, which fails its checksum" in capsys.readouterr().err
    assert len((run / "summary.csv").read_text().strip().splitlines()) == 3


def test_compare_names_a_truncated_json(base, tmp_path, capsys):
    from trgo_jax.study import compare

    run = _copy(base, tmp_path / "run")
    truncate(run / "source" / "nsga2__s0.json")
    assert compare.main([str(run), str(base["run"])]) == 0
    assert f"compare: left out {run / 'source' / 'nsga2__s0.json'}, which fails its checksum" in capsys.readouterr().err


def test_replay_without_a_display_says_so_and_skips_a_damaged_cell(base, tmp_path, capsys, monkeypatch):
    from trgo_jax.study import replay

    for var in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"):
        monkeypatch.delenv(var, raising=False)
    run = _copy(base, tmp_path / "run")
    assert replay.main([str(run)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "error: no display here" in err and "save:PATH" in err
    truncate(run / "cells" / f"{CELL.format('random')}.npz")
    assert replay.main([str(run), "--rerun", f"save:{tmp_path / 'r.rrd'}", "--no-gait"]) == 0
    err = capsys.readouterr().err
    assert f"skipped cells/{CELL.format('random')}.npz, which fails its checksum" in err
    assert "replayed 3 cell(s)" in err
    from _helpers import rrd_rows

    rows = rrd_rows(tmp_path / "r.rrd")  # the source run and the two undamaged cells, every generation
    replayed = {"E0/nsga2/source/s0": CFG["source"]["generations"],
                **{f"E1/nsga2/{s}/s0": CFG["generations"] for s in ("platdata", "trgo")}}
    for cell, generations in replayed.items():
        for entity in (f"/fronts/{cell}/front", f"/curves/f1_mean/{cell}", f"/curves/hv/{cell}"):
            assert rows.get(entity) == generations + 1, (entity, rows)
    assert rows["/world/E0/terrain:static"] == rows["/world/E1/terrain:static"] == 1
    assert not any("/random/" in entity for entity in rows), rows


@pytest.mark.parametrize("simulation, needle", [
    ({"episode_s": 0.5, "solver_iterations": "lots"},
     "config field 'simulation.solver_iterations': got 'lots'; allowed: an integer (or null for the default)"),
    ({"episode_s": "5"}, "config field 'simulation.episode_s': got '5'"),
    ({"episode_s": 0.5, "timestep": 0.0031}, "config field 'simulation': timestep"),
])
def test_a_config_that_fails_validation_writes_nothing(tmp_path, capsys, simulation, needle):
    from trgo_jax.study import sweep

    cfg = tmp_path / "bad.yaml"
    cfg.write_text(yaml.safe_dump(dict(CFG, simulation=simulation)))
    assert sweep.main(["--config", str(cfg), "--out", str(tmp_path / "out"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1
    assert not (tmp_path / "out").exists()  # so the corrected config is not refused there


def test_a_garbage_config_file_is_named_in_one_line(tmp_path, capsys):
    from trgo_jax.study import sweep

    cfg = tmp_path / "garbage.yaml"
    cfg.write_bytes(b"name: x\n  - [: {\x00\xff")
    assert sweep.main(["--config", str(cfg), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: config file {str(cfg)!r}") and err.count("\n") == 1
