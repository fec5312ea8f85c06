"""trgo_jax.study: atomic writes with recorded digests, verification, quarantine, run-folder locks."""

import json
import os
import socket
import subprocess
import threading

import numpy as np
import pytest

from trgo_jax.study import integrity
from trgo_jax.study.lock import RunFolderLocked, RunLock, holders


def test_writes_are_atomic_recorded_and_verified(tmp_path):
    p = tmp_path / "a.npz"
    integrity.savez(p, {"x": np.arange(3)})
    integrity.savez(p, {"x": np.arange(4)})
    assert np.array_equal(np.load(p)["x"], np.arange(4))
    assert sorted(q.name for q in tmp_path.iterdir()) == [".SHA256SUMS.lock", "SHA256SUMS", "a.npz"]
    assert integrity.verify(p) is None
    assert len(integrity.recorded(tmp_path)["a.npz"]) == 2  # both versions, until compacted
    integrity.compact(tmp_path)
    assert integrity.recorded(tmp_path) == {"a.npz": [integrity.file_digest(p)]}
    # the format of sha256sum: the standard tool checks the folder
    out = subprocess.run(["sha256sum", "-c", "SHA256SUMS"], cwd=tmp_path, capture_output=True, text=True)
    assert out.returncode == 0 and "a.npz: OK" in out.stdout


@pytest.mark.parametrize("damage", ["truncate", "garbage", "flip"])
def test_a_damaged_file_fails_verification_with_the_reason(tmp_path, damage):
    p, j = tmp_path / "a.npz", tmp_path / "a.json"
    integrity.savez(p, {"x": np.arange(1000)})
    integrity.write_text(j, json.dumps({"v": [1.25, 2.5]}))
    for f in (p, j):
        data = f.read_bytes()
        if damage == "truncate":
            f.write_bytes(data[: len(data) // 2])
        elif damage == "garbage":
            f.write_bytes(os.urandom(len(data)))
        else:  # still parses: only the digest tells
            f.write_bytes(data.replace(b"2.5", b"2.6") if f.suffix == ".json" else data[:-1] + bytes([data[-1] ^ 1]))
        problem = integrity.verify(f)
        assert problem is not None and problem.startswith("fails its checksum (SHA256SUMS)"), problem
        assert "\n" not in problem


def test_a_file_without_a_recorded_digest_is_read_whole_then_recorded(tmp_path):
    good, bad = tmp_path / "copied.npz", tmp_path / "cut.json"
    np.savez(good, x=np.arange(5))  # written by another tool: no digest
    bad.write_text('{"history": {"hv": [1.0, ')
    assert integrity.verify(good, record=False) is None and "copied.npz" not in integrity.recorded(tmp_path)
    assert integrity.verify(good) is None and "copied.npz" in integrity.recorded(tmp_path)
    assert integrity.verify(bad).startswith("is not a readable JSON file (JSONDecodeError")
    garbage = tmp_path / "g.npz"
    garbage.write_bytes(b"\x80\x04garbage" * 50)  # what np.load would offer to unpickle
    assert integrity.verify(garbage) == ("is not a readable NPZ file (it holds pickled objects or garbage, which are "
                                        "never unpickled)")


def test_quarantine_keeps_the_place_of_the_file(tmp_path):
    (tmp_path / "cells").mkdir()
    p = tmp_path / "cells" / "c.npz"
    p.write_bytes(b"x")
    moved = integrity.quarantine(p, tmp_path)
    assert not p.exists() and moved.read_bytes() == b"x"
    assert moved.relative_to(tmp_path).parts[0] == "quarantine" and moved.relative_to(tmp_path).parts[-2:] == (
        "cells", "c.npz")
    lines = []
    q = tmp_path / "cells" / "d.json"
    q.write_text("{")
    assert integrity.repair(tmp_path, [tmp_path / "cells"], ("*.json",), lines.append) == [q]
    assert len(lines) == 1 and lines[0].startswith("cells/d.json is not a readable JSON file") and "quarantine/" in lines[0]


def _fake_lock(root, pid, host=None, shard=(0, 1), fresh=False):
    """A lock file as a sweep writes it, with no process holding its flock."""
    (root / "locks").mkdir(parents=True, exist_ok=True)
    host = host or socket.gethostname()
    (root / "locks" / f"{host}__{pid}__0.json").write_text(json.dumps(
        {"pid": pid, "host": host, "started": "2026-01-01 00:00:00 UTC", "shard": list(shard), "fresh": fresh}))


def test_lock_refuses_a_second_sweep_and_allows_disjoint_shards(tmp_path):
    me = os.getpid()
    with RunLock(tmp_path, (0, 2)).acquire():  # a second RunLock in this process is refused as another's
        with RunLock(tmp_path, (1, 2)).acquire():  # the other shard of the same N: fine
            assert len(holders(tmp_path)) == 2
        for shard, fresh in (((0, 2), False), ((0, 1), False), ((1, 3), False), ((1, 2), True)):
            with pytest.raises(RunFolderLocked, match=rf"in use: .*PID {me} on {socket.gethostname()}, started "
                                                      r".* UTC \(shard 0/2\)"):
                RunLock(tmp_path, shard, fresh=fresh).acquire()
        assert [h.pid for h in holders(tmp_path)] == [me]  # refusals leave nothing behind
    assert not (tmp_path / "locks").exists()  # the last holder to leave removes locks/


def test_a_lock_is_refused_to_another_thread_of_the_same_process(tmp_path):
    held, go, seen = threading.Event(), threading.Event(), []

    def holder():
        with RunLock(tmp_path).acquire():
            held.set()
            go.wait(30)

    t = threading.Thread(target=holder)
    t.start()
    try:
        assert held.wait(30)
        for fresh in (False, True):
            with pytest.raises(RunFolderLocked, match=rf"PID {os.getpid()} on .*\(the whole grid\); wait for it"):
                RunLock(tmp_path, fresh=fresh).acquire()
        worker = threading.Thread(target=lambda: seen.append(_refused(tmp_path)))
        worker.start()
        worker.join(30)
        assert seen == [True]
    finally:
        go.set()
        t.join(30)
    RunLock(tmp_path).acquire().release()  # and free once the holder has left


def _refused(root) -> bool:
    try:
        RunLock(root).acquire().release()
    except RunFolderLocked:
        return True
    return False


def test_a_lock_file_nobody_holds_is_stale_whatever_its_pid_and_a_foreign_one_names_its_file(tmp_path):
    live = os.getppid()  # a live PID (another program's, say, after the sweep died): the kernel lock decides
    _fake_lock(tmp_path, live)
    notes = []
    lock = RunLock(tmp_path).acquire(notes.append)
    assert len(notes) == 1 and f"taking over the stale lock of PID {live}" in notes[0]
    assert [h.pid for h in holders(tmp_path)] == [os.getpid()]
    lock.release()
    assert holders(tmp_path) == []
    _fake_lock(tmp_path, live, host="elsewhere.example")  # cannot be checked from here: live
    with pytest.raises(RunFolderLocked, match=r"it runs on elsewhere\.example: .*if that process is gone, delete "
                                              r".*elsewhere\.example__"):
        RunLock(tmp_path).acquire()
