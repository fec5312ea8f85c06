"""Fault injection on real sweeps (native MuJoCo, a tiny config; docs/reliability.md lists the faults).

One finished run folder is computed once and copied per test. The scenario then damages a copy
in every way a file can be damaged (truncated and garbage .npz, a truncated JSON, a garbage
config.yaml), starts a sweep on it (A) and freezes it (SIGSTOP) while it holds the folder: a
second sweep and a --fresh one must be refused. A is killed (kill -9), and a third sweep (C),
streaming to a viewer on a machine without a display, must take over A's stale lock, name and
quarantine every damaged file, recompute what they held to the undamaged run's numbers, and
write its report. Reports, comparisons and replays of a damaged folder name what they leave out;
signals are honoured while the sweep starts. The processes share a JAX compilation cache.

Then the faults of the folder itself, each on a copy, each resumed to the undamaged numbers: a
config.yaml garbage or gone beside another config's sweep, a sweep in another PID namespace, a
publication over a run folder, a full disk (a small tmpfs), a repair beside a shard that finishes
units, a closed terminal and a signal while the report is written.
"""

import gzip
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from _helpers import assert_same_numbers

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


def _env() -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET")}
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")  # the viewer executable
    return env


def _cmd(cfg: Path, out: Path, *extra) -> list[str]:
    return [sys.executable, "-m", "experiments.sweep", "--config", str(cfg), "--out", str(out), "--no-progress", *extra]


def _popen(cmd, env):
    return subprocess.Popen(cmd, cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _run(cmd, env):
    return subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=TIMEOUT)


def _holds_the_folder(run: Path) -> bool:
    """A sweep's lock file is written and the lock files' mutex is free again (a sweep stopped
    inside it has the others refused for that instead: tests/test_lock.py)."""
    import fcntl

    from trgo_jax.study.core.lock import MUTEX

    if not [p for p in (run / "locks").glob("*.json") if p.stat().st_size > 0]:
        return False
    try:
        fd = os.open(run / "locks" / MUTEX, os.O_RDWR)
    except FileNotFoundError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return True
    except BlockingIOError:
        return False
    finally:
        os.close(fd)  # releases it


def _wait_for(predicate, proc, what: str) -> None:
    deadline = time.monotonic() + TIMEOUT
    while not predicate():
        assert proc.poll() is None, f"the sweep ended before {what}: {proc.communicate()[1][-3000:]}"
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.01)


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
    env = _env()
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
    _wait_for(lambda: _holds_the_folder(run), a, "it locked the folder")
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
    """Whether the process has installed its own SIGTERM handler (trgo_jax.study.run.stop.install)."""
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
    from trgo_jax.study.core import config
    from trgo_jax.study.analyse import report

    run = _copy(base, tmp_path / "run")
    truncate(run / "cells" / f"{CELL.format('random')}.npz")
    report.write_all(run, config.load(str(base["cfg"])))
    text = (run / "report.md").read_text()
    assert "2 of 3 target cells finished" in text
    assert re.search(rf"- `cells/{CELL.format('random')}.npz` fails its checksum", text)
    assert f"report: left out cells/{CELL.format('random')}.npz, which fails its checksum" in capsys.readouterr().err
    assert len((run / "summary.csv").read_text().strip().splitlines()) == 3


def test_compare_names_a_truncated_json(base, tmp_path, capsys):
    from trgo_jax.study.analyse import compare

    run = _copy(base, tmp_path / "run")
    truncate(run / "source" / "nsga2__s0.json")
    assert compare.main([str(run), str(base["run"])]) == 0
    assert f"compare: left out {run / 'source' / 'nsga2__s0.json'}, which fails its checksum" in capsys.readouterr().err


def test_replay_without_a_display_says_so_and_skips_a_damaged_cell(base, tmp_path, capsys, monkeypatch):
    from trgo_jax.viz import replay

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
    from trgo_jax import cli

    cfg = tmp_path / "bad.yaml"
    cfg.write_text(yaml.safe_dump(dict(CFG, simulation=simulation)))
    assert cli.sweep(["--config", str(cfg), "--out", str(tmp_path / "out"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1
    assert not (tmp_path / "out").exists()  # so the corrected config is not refused there


def test_a_garbage_config_file_is_named_in_one_line(tmp_path, capsys):
    from trgo_jax import cli

    cfg = tmp_path / "garbage.yaml"
    cfg.write_bytes(b"name: x\n  - [: {\x00\xff")
    assert cli.sweep(["--config", str(cfg), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: config file {str(cfg)!r}") and err.count("\n") == 1


# --------------------------------------------------------------------------- faults of the folder itself

def _unfinish(run: Path) -> Path:
    """Remove the Random cell (the cheapest unit): work for the next sweep."""
    for suffix in (".npz", ".json"):
        (run / "cells" / f"{CELL.format('random')}{suffix}").unlink()
    return run


def _files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and "locks" not in p.parts}


def _in_process(cfg: Path, out: Path, *extra) -> int:
    from trgo_jax import cli

    return cli.sweep(["--config", str(cfg), "--out", str(out), "--no-progress", *extra])


def test_a_lost_config_is_never_taken_for_no_config(base, tmp_path, capsys):
    """Another config's sweep is refused whether config.yaml is intact, garbage or gone: every
    result records the config fields that made it. Results that record none are refused while
    config.yaml is lost; with the config that made them, the folder is adopted, nothing recomputed."""
    other = tmp_path / "other.yaml"  # longer episodes, fewer generations
    other.write_text(yaml.safe_dump({"extends": "demo", **CFG, "generations": 2, "simulation": {"episode_s": 1.0}}))
    run = _copy(base, tmp_path / "run")
    for damage in ("intact", "garbage", "removed"):
        if damage == "garbage":
            (run / "config.yaml").write_text("%%% garbage\n")
        elif damage == "removed":
            (run / "config.yaml").unlink()
        before = _files(run)
        assert _in_process(other, run) == 2, damage
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "holds results of another config" in err, err
        assert re.search(r"fields differ: generations, simulation\)|\(source/nsga2__s0\.json records other values of "
                         r"the fields generations, simulation\); restore config\.yaml", err), err
        assert _files(run) == before, damage  # nothing written, nothing moved
    import json

    from trgo_jax.study.core import integrity

    bare = _copy(base, tmp_path / "bare")  # results written before they recorded their config
    (bare / "config.yaml").unlink()
    for p in [*(bare / "cells").glob("*.json"), *(bare / "source").glob("*.json")]:
        info = json.loads(p.read_text())
        del info["protocol"]
        integrity.write_text(p, json.dumps(info))
    assert _in_process(base["cfg"], bare) == 2
    err = capsys.readouterr().err
    assert "its config.yaml is missing and 4 of them (source/nsga2__s0.json, ...) do not record the config" in err
    assert "restore config.yaml" in err and "--fresh" in err
    assert _in_process(base["cfg"], run) == 0
    err = capsys.readouterr().err
    assert "config.yaml is missing; written again from this run's config, which the 4 result(s) here record" in err
    assert "0 of 0 unit(s) finished" in err and "4 done before" in err
    assert (run / "config.yaml").read_bytes() == (base["run"] / "config.yaml").read_bytes()
    assert_same_numbers(run, base["run"])


def _unshare_works() -> bool:
    try:
        return subprocess.run(["unshare", "--pid", "--fork", "--mount-proc", "true"], capture_output=True,
                              timeout=30).returncode == 0
    except (OSError, subprocess.SubprocessError):
        return False


@pytest.mark.skipif(not _unshare_works(), reason="unshare --pid needs root or user namespaces, not permitted here")
def test_a_sweep_in_another_pid_namespace_holds_the_folder(base, tmp_path, capsys):
    """Sweep A runs as PID 1 of a PID namespace of its own and is frozen while it holds the folder:
    a second sweep, a --fresh one and a publication into it are refused, naming PID 1 and the other
    namespace, and nothing is touched. Killed, A's kernel lock goes with it: the next sweep takes
    the folder over."""
    import socket

    from trgo_jax.study.analyse import publish

    run = _copy(base, tmp_path / "run")
    a = subprocess.Popen(["unshare", "--pid", "--fork", "--mount-proc", "--kill-child", *_cmd(base["cfg"], run)],
                         cwd=REPO, env=base["env"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _wait_for(lambda: any((run / "locks").glob(f"{socket.gethostname()}__1__*.json")) and _holds_the_folder(run),
                  a, "A locked the folder")
        (inner,) = map(int, Path(f"/proc/{a.pid}/task/{a.pid}/children").read_text().split())
        os.kill(inner, signal.SIGSTOP)
        before = _files(run)
        for extra, doing in (((), "refusing to compute beside"), (("--fresh",), "--fresh would delete the files of")):
            assert _in_process(base["cfg"], run, *extra) == 2
            err = capsys.readouterr().err
            assert re.search(rf"in use: {doing} the sweep that holds it, PID 1 on {socket.gethostname()}, ", err), err
            assert "in another container or PID namespace of this host (PID 1 is its number there" in err
            assert "kill" not in err  # PID 1 here is init
        assert publish.main([str(base["run"]), str(run), "--force"]) == 2
        assert "trgo publish would replace the files of the sweep that holds it, PID 1" in capsys.readouterr().err
        assert _files(run) == before
        os.kill(inner, signal.SIGKILL)  # as kill -9 or a power cut would
        a.wait(TIMEOUT)  # unshare reaps it and exits
    finally:
        if a.poll() is None:
            a.kill()  # --kill-child: A goes with it
            a.wait(TIMEOUT)
    assert _in_process(base["cfg"], run) == 0
    assert re.search(r"taking over the stale lock of PID 1 on .*: that process is gone", capsys.readouterr().err)
    assert not (run / "locks").exists()
    assert_same_numbers(run, base["run"])


def test_publish_never_deletes_a_run_folders_results(base, tmp_path, capsys):
    """A DEST that holds a run folder is refused and left as it was; --force replaces every result
    of it (none of DEST's own cells is left beside RUN's); a DEST that is a file is one line."""
    from trgo_jax.study.analyse import publish

    dest = _copy(base, tmp_path / "dest")
    for suffix in (".npz", ".json"):  # a cell RUN does not have
        shutil.copy(dest / "cells" / f"{CELL.format('random')}{suffix}", dest / "cells" / f"E1__x__random__s7{suffix}")
    (dest / "NOTES.md").write_text("mine\n")
    before = _files(dest)
    assert publish.main([str(base["run"]), str(dest)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "holds a run folder (4 cells/*.npz, 1 source/*.npz)" in err and "--force" in err
    assert _files(dest) == before
    (tmp_path / "file").write_text("x")
    for target in (tmp_path / "file", tmp_path / "file" / "sub"):
        assert publish.main([str(base["run"]), str(target)]) == 2
        assert capsys.readouterr().err == (f"error: DEST {str(target)!r}: {str(tmp_path / 'file')!r} is a file, not a "
                                           "folder; give a folder to write (it is created where missing)\n")
    copied = publish.publish(base["run"], dest, force=True)
    kept = {str(p.relative_to(dest)) for p in dest.rglob("*") if p.is_file() and not p.name.startswith(".")}
    published = {str(p.relative_to(dest)) for p in copied}
    assert kept - published == {"NOTES.md", "SHA256SUMS", "cells/SHA256SUMS", "source/SHA256SUMS",
                                "throughput/SHA256SUMS"}, kept
    assert {f"cells/{CELL.format(s)}.json.gz" for s in ("random", "platdata", "trgo")} | {"config.yaml"} <= published
    for name in published:  # the cells' JSON compressed, every other file as it is
        if name.endswith(".gz"):
            assert gzip.decompress((dest / name).read_bytes()) == (base["run"] / name[:-3]).read_bytes(), name
        else:
            assert (dest / name).read_bytes() == (base["run"] / name).read_bytes(), name
    assert not (dest / "checkpoints").exists() and not (dest / "locks").exists()


@pytest.fixture
def small_disk(tmp_path):
    disk = tmp_path / "disk"
    disk.mkdir()
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", "size=4m", "tmpfs", str(disk)],
                                           capture_output=True).returncode != 0:
        pytest.skip("mounting a small tmpfs needs root (mount -t tmpfs), not permitted here")
    try:
        yield disk
    finally:
        subprocess.run(["umount", "-l", str(disk)], check=False)


def test_a_full_disk_stops_the_sweep_in_one_line_and_the_resume_is_exact(base, small_disk):
    """The run folder lies on a filesystem with room for the lock but not for a checkpoint: one
    line names the folder and the bytes the write needed, status 2, the lock released, no file
    half-written and no digest line torn. With space freed, the same command finishes the run."""
    from trgo_jax.study.core import integrity

    run = _unfinish(_copy(base, small_disk / "run"))
    st = os.statvfs(small_disk)
    filler = small_disk / "filler"
    filler.write_bytes(b"\0" * (st.f_bavail * st.f_frsize - 3 * 4096))
    out = _run(_cmd(base["cfg"], run), base["env"])
    errors = [l for l in out.stderr.splitlines() if l.startswith("error:")]
    assert out.returncode == 2 and len(errors) == 1 and "Traceback" not in out.stderr, out.stderr[-3000:]
    assert re.match(rf"error: no space left on the device of {re.escape(str(run))}(/\w+)? \(writing [\w.]+ needs "
                    r"[\d,]+ bytes; [\d,]+ bytes free\); free space there and run the same command", errors[0]), errors
    assert not (run / "locks").exists()
    assert not list(run.rglob(".*.tmp"))
    for sums in run.rglob("SHA256SUMS"):
        assert all(re.fullmatch(r"[0-9a-f]{64}  \S+", l) for l in sums.read_text().splitlines()), sums
    for p in [*run.glob("*/*.npz"), *run.glob("*/*.json")]:
        assert integrity.verify(p, record=False) is None, p
    filler.unlink()
    out = _run(_cmd(base["cfg"], run), base["env"])
    assert out.returncode == 0, out.stderr[-3000:]
    assert_same_numbers(run, base["run"])


def test_repair_beside_a_shard_that_finishes_units(base, tmp_path):
    """A writer thread plays a live shard: it writes checkpoints and removes them (as a unit that
    finishes does) while repair runs again and again; only the one damaged file is moved."""
    import threading

    from trgo_jax.study.core import integrity
    from trgo_jax.study.core.runfolder import RunFolder

    run = _copy(base, tmp_path / "run")
    data = (run / "cells" / f"{CELL.format('random')}.npz").read_bytes()
    damaged = run / "cells" / f"{CELL.format('trgo')}.json"
    truncate(damaged)
    done, errors, moved = threading.Event(), [], []

    def shard():
        i = 0
        while not done.is_set():
            ck = run / "checkpoints" / f"E1__nsga2__random__s{i % 4}.npz"
            integrity.write_bytes(ck, data)
            time.sleep(0.0005 * (i % 5))  # a unit's last generation, then its cell is written
            ck.unlink()
            i += 1

    writer = threading.Thread(target=shard)
    writer.start()
    try:
        deadline = time.monotonic() + 3
        while time.monotonic() < deadline:
            try:
                moved += RunFolder(run).repair()
            except Exception as err:  # noqa: BLE001 - counted, then failed on
                errors.append(err)
    finally:
        done.set()
        writer.join()
    assert not errors, f"{len(errors)} errors, the first: {errors[0]!r}"
    assert moved == [damaged]
    assert [p.name for p in (run / "quarantine").rglob("*") if p.is_file()] == [damaged.name]


@pytest.mark.slow  # two more sweeps, each in a process of its own
def test_closing_the_terminal_stops_the_sweep_as_sigterm_does(base, tmp_path):
    """The sweep runs in a terminal of its own (a pty, its controlling terminal), closed once the
    unit has its first checkpoint: the kernel's SIGHUP stops it after its generation, checkpointed
    (status 130, the lock released; its output to the dead terminal fails no write), and the same
    command resumes to the undisturbed numbers."""
    import fcntl
    import pty
    import termios

    run = _unfinish(_copy(base, tmp_path / "run"))
    master, slave = pty.openpty()
    a = subprocess.Popen(_cmd(base["cfg"], run), cwd=REPO, env=base["env"], stdin=slave, stdout=slave, stderr=slave,
                         start_new_session=True, preexec_fn=lambda: fcntl.ioctl(0, termios.TIOCSCTTY, 0))
    os.close(slave)
    os.set_blocking(master, False)
    shown: list[str] = []
    ck = run / "checkpoints" / f"{CELL.format('random')}.npz"
    try:
        _wait_for(lambda: _drain(master, shown) or ck.exists(), a, "its first checkpoint")
    finally:
        os.close(master)  # the terminal goes away
    assert a.wait(TIMEOUT) == 130, "".join(shown)[-3000:]
    assert ck.exists() and not (run / "cells" / f"{CELL.format('random')}.npz").exists()
    assert not (run / "locks").exists()
    out = _run(_cmd(base["cfg"], run), base["env"])
    assert out.returncode == 0, out.stderr[-3000:]
    assert re.search(rf"resumed {CELL.format('random')} at generation [0-3]\b", out.stderr)
    assert_same_numbers(run, base["run"])


def _drain(fd: int, into: list) -> None:
    """Read what the terminal shows so far (a sweep never blocks on a full terminal)."""
    try:
        while chunk := os.read(fd, 4096):
            into.append(chunk.decode(errors="replace"))
    except OSError:  # nothing more to read now
        pass


def test_sighup_is_handled_as_sigterm_unless_ignored(capsys):
    from trgo_jax.study.run import stop

    old = signal.signal(signal.SIGHUP, signal.SIG_DFL)  # the test may itself run under nohup
    try:
        with stop.handling("stopping after the current generation"):
            os.kill(os.getpid(), signal.SIGHUP)
            assert stop.requested()
        assert capsys.readouterr().err == ("SIGHUP: stopping after the current generation; send it again to "
                                           "exit at once\n")
        signal.signal(signal.SIGHUP, signal.SIG_IGN)  # as under nohup
        with stop.handling():
            assert signal.getsignal(signal.SIGHUP) == signal.SIG_IGN
    finally:
        signal.signal(signal.SIGHUP, old)


def test_a_signal_while_the_report_is_written_lets_it_finish_and_says_so(base, tmp_path, capsys):
    """Every unit is finished; SIGTERM comes once summary.csv is written: the line says the report
    is being finished (not that the sweep resumes), the report is written, status 0."""
    import threading

    from trgo_jax.study.run import stop

    run = _copy(base, tmp_path / "run")
    for name in ("summary.csv", "report.md"):
        (run / name).unlink()

    def signal_when_reporting():
        deadline = time.monotonic() + TIMEOUT
        while not (run / "summary.csv").exists() and time.monotonic() < deadline:
            time.sleep(0.002)
        os.kill(os.getpid(), signal.SIGTERM)

    watcher = threading.Thread(target=signal_when_reporting)
    with stop.handling():  # the handler stays in place until the watcher is done
        watcher.start()
        status = _in_process(base["cfg"], run)
        watcher.join()
    err = capsys.readouterr().err
    assert status == 0, err
    assert "SIGTERM: every unit is finished: writing the report, then exiting as a finished sweep does" in err
    assert "resume" not in err
    assert (run / "report.md").read_text().startswith("# Sweep report: tiny")
