"""trgo_jax.study.core.lock: run-folder locks the kernel holds (flock) for a sweep's life."""

import json
import os
import socket
import threading

import pytest

from trgo_jax.study.core.lock import RunFolderLocked, RunLock, holders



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


def test_a_process_stopped_inside_the_mutex_gets_a_refusal_not_a_hang(tmp_path, monkeypatch):
    """A sweep stopped (Ctrl-Z, SIGSTOP) while it held locks/.mutex, which it does for
    milliseconds: the next one is refused after MUTEX_WAIT_S, naming the mutex, and leaves no
    lock file of its own."""
    import fcntl

    from trgo_jax.study.core import lock

    monkeypatch.setattr(lock, "MUTEX_WAIT_S", 0.3)
    folder = tmp_path / "locks"
    folder.mkdir()
    fd = os.open(folder / lock.MUTEX, os.O_CREAT | os.O_RDWR, 0o644)
    fcntl.flock(fd, fcntl.LOCK_EX)  # another open file description: as another process's
    try:
        with pytest.raises(RunFolderLocked, match=r"has held .*\.mutex for 0\.3 s.*stopped \(Ctrl-Z, SIGSTOP\)"):
            RunLock(tmp_path).acquire()
        assert not list(folder.glob("*.json"))
    finally:
        os.close(fd)
    RunLock(tmp_path).acquire().release()  # once it is free, the lock is taken at once
