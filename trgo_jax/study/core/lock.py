"""Who computes into a run folder: each sweep holds a kernel lock, so that no two do by accident.

A holder creates ``locks/HOST__PID__TOKEN.json`` and keeps it open, with an exclusive ``flock``
on it, for as long as it runs. The file records the holder's PID (as its own PID namespace
numbers it), its host and PID namespace, its start time (UTC), its shard ``[K, N]``, whether it
runs ``--fresh`` and which command holds it (a sweep, or ``trgo publish``). Two holders may
share a folder only as different shards K of one N (disjoint blocks of cells); ``--fresh`` and
publish share it with nobody.

The kernel drops a flock when its process ends, however it ends: a lock file whose flock can be
taken is stale and is taken over with a note, and one whose flock is held belongs to a live
process, in this container or another, whatever PID it recorded. A flock belongs to an open
file description, so a second RunLock in the same process (another thread) is refused as
another process would be; an in-process registry does the same where a filesystem emulates
flock with per-process locks (NFS). A lock file recorded on another host whose flock is free
still counts as live (not every shared filesystem passes locks between hosts); the refusal names
the file to delete if that sweep is gone.

Locks are taken under an exclusive flock of ``locks/.mutex``, so two sweeps that start at once
cannot both pass the check; the last holder to leave removes ``locks/``.
"""

from __future__ import annotations

import datetime as _dt
import fcntl
import json
import os
import secrets
import socket
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

FOLDER = "locks"
MUTEX = ".mutex"

_HELD: set[tuple[int, int]] = set()  # (device, inode) of the lock files this process holds
_GUARD = threading.Lock()  # one thread of this process at a time under the mutex


class RunFolderLocked(RuntimeError):
    """Another live process holds the run folder in a way that excludes this one."""


def _pid_namespace() -> str | None:
    try:
        return os.readlink("/proc/self/ns/pid")
    except OSError:
        return None


@dataclass(frozen=True)
class Holder:
    pid: int
    host: str
    pid_namespace: str | None
    started: str
    shard: tuple[int, int]
    fresh: bool
    command: str
    file: Path

    def describe(self) -> str:
        k, n = self.shard
        what = ("publishing" if self.command == "publish" else "--fresh" if self.fresh
                else "the whole grid" if n == 1 else f"shard {k}/{n}")
        return f"PID {self.pid} on {self.host}, started {self.started} ({what})"


def _read(path: Path) -> Holder | None:
    try:
        d = json.loads(path.read_text())
        return Holder(int(d["pid"]), str(d["host"]), d.get("pid_namespace"), str(d["started"]),
                      (int(d["shard"][0]), int(d["shard"][1])), bool(d.get("fresh")),
                      str(d.get("command", "sweep")), path)
    except (OSError, ValueError, KeyError, TypeError, IndexError):
        return None


def _held(path: Path) -> bool | None:
    """Whether a live process holds the flock of lock file ``path`` (None: the file is gone)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except FileNotFoundError:
        return None
    try:
        st = os.fstat(fd)
        if (st.st_dev, st.st_ino) in _HELD:
            return True
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)  # shared: two probes never mistake each other
        return False
    except BlockingIOError:
        return True
    finally:
        os.close(fd)


def _live(path: Path) -> tuple[bool, Holder | None]:
    """(whether the lock file belongs to a live holder, its record or None if unreadable)."""
    held, holder = _held(path), _read(path)
    if held is None:
        return False, None
    foreign = holder is not None and holder.host != socket.gethostname()
    return bool(held or foreign), holder


def holders(root: Path) -> list[Holder]:
    """The live holders of a run folder whose lock files can be read."""
    out = []
    for path in sorted((Path(root) / FOLDER).glob("*.json")):
        live, holder = _live(path)
        if live and holder is not None:
            out.append(holder)
    return out


MUTEX_WAIT_S = 10.0  # the mutex is held for milliseconds; longer, its holder is stopped or hung


def _flock_within(fd: int, folder: Path) -> None:
    """An exclusive flock on ``fd`` (``folder``'s mutex), waiting at most MUTEX_WAIT_S: a
    process stopped while it held the mutex (Ctrl-Z, SIGSTOP) must not hang every later one."""
    deadline = time.monotonic() + MUTEX_WAIT_S
    while True:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return
        except BlockingIOError:
            if time.monotonic() > deadline:
                raise RunFolderLocked(
                    f"run folder {str(folder.parent)!r} is in use: another process has held {folder / MUTEX} for "
                    f"{MUTEX_WAIT_S:g} s, where it takes milliseconds, so it is stopped (Ctrl-Z, SIGSTOP) or hung; "
                    "resume or stop it, or use another folder") from None
            time.sleep(0.01)


@contextmanager
def _mutex(folder: Path):
    """Hold ``folder/.mutex`` exclusively (created with the folder where missing). The last
    holder to leave deletes both, so a mutex won is checked to be the one at the path."""
    with _GUARD:
        while True:
            folder.mkdir(parents=True, exist_ok=True)
            try:
                fd = os.open(folder / MUTEX, os.O_CREAT | os.O_RDWR, 0o644)
            except FileNotFoundError:  # the last holder removed the folder meanwhile
                continue
            try:
                _flock_within(fd, folder)
                now, mine = os.stat(folder / MUTEX), os.fstat(fd)
                if (now.st_ino, now.st_dev) == (mine.st_ino, mine.st_dev):
                    break
            except FileNotFoundError:
                pass
            except BaseException:
                os.close(fd)
                raise
            os.close(fd)
        try:
            yield
        finally:
            os.close(fd)


class RunLock:
    """``with RunLock(root, shard=(k, n), fresh=False).acquire(note):`` ... releases on exit.

    acquire raises RunFolderLocked (naming the holder and what to do) when a live holder
    conflicts; ``note(line)`` is told of each stale lock taken over. ``command="publish"``
    excludes every other holder, as ``fresh`` does.
    """

    def __init__(self, root: Path, shard: tuple[int, int] = (0, 1), *, fresh: bool = False, command: str = "sweep"):
        self.root = Path(root)
        self.shard = (int(shard[0]), int(shard[1]))
        self.fresh = bool(fresh) or command == "publish"
        self.command = command
        self.folder = self.root / FOLDER
        self.file = self.folder / f"{socket.gethostname()}__{os.getpid()}__{secrets.token_hex(4)}.json"
        self._fd: int | None = None
        self._key: tuple[int, int] | None = None

    def _conflicts(self, other: Holder | None) -> bool:
        if other is None or self.fresh or other.fresh:
            return True
        return other.shard[1] != self.shard[1] or other.shard[0] == self.shard[0]

    def _others(self):
        for path in sorted(self.folder.glob("*.json")):
            if path != self.file:
                yield path, *_live(path)

    def check(self) -> None:
        """Raise RunFolderLocked if a live holder conflicts, touching nothing (a quick refusal
        before the work of starting; :meth:`acquire` checks again under the mutex)."""
        for path, live, other in self._others():
            if live and other is not None and self._conflicts(other):
                raise RunFolderLocked(self._refusal(other))

    def acquire(self, note=print) -> RunLock:
        with _mutex(self.folder):
            for path, live, other in self._others():
                if not live:
                    if path.exists():
                        what = other.describe() if other is not None else f"{path.name} (unreadable)"
                        note(f"taking over the stale lock of {what}: that process is gone")
                        path.unlink(missing_ok=True)
                elif self._conflicts(other):
                    raise RunFolderLocked(self._refusal(other) if other is not None else
                                          f"run folder {str(self.root)!r} is in use: {path} is locked by a live "
                                          "process but cannot be read; wait for it to finish, or use another folder")
            fd = os.open(self.file, os.O_CREAT | os.O_EXCL | os.O_RDWR, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                me = {"pid": os.getpid(), "host": socket.gethostname(), "pid_namespace": _pid_namespace(),
                      "started": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC"),
                      "shard": list(self.shard), "fresh": self.fresh, "command": self.command}
                data = (json.dumps(me) + "\n").encode()
                while data:
                    data = data[os.write(fd, data):]
            except BaseException:
                self.file.unlink(missing_ok=True)
                os.close(fd)
                raise
            st = os.fstat(fd)
            self._fd, self._key = fd, (st.st_dev, st.st_ino)
            _HELD.add(self._key)
        return self

    def _refusal(self, other: Holder) -> str:
        doing = ("trgo publish would replace the files of" if self.command == "publish"
                 else "--fresh would delete the files of" if self.fresh else "refusing to compute beside")
        elsewhere = "another DEST" if self.command == "publish" else "another --out"
        if other.host != socket.gethostname():
            stop_it = (f"it runs on {other.host}: wait for it to finish or stop it there; if that process is "
                       f"gone, delete {other.file}")
        elif other.pid_namespace != _pid_namespace():
            stop_it = (f"its kernel lock on {other.file} is held, so it is running, in another container or PID "
                       f"namespace of this host (PID {other.pid} is its number there, not here): wait for it "
                       "to finish or stop it there")
        else:
            stop_it = f"wait for it to finish or stop it (Ctrl-C in its terminal, or kill PID {other.pid})"
        shards = not (self.fresh or other.fresh or other.shard[1] == 1 or self.shard[1] == 1)
        fix = (f"run a different shard K of the same N, or use {elsewhere}" if shards
               else f"{stop_it}, or use {elsewhere}")
        if shards and other.host != socket.gethostname():
            fix += f" (if that process is gone, delete {other.file})"
        what = "trgo publish" if other.command == "publish" else "sweep"
        return (f"run folder {str(self.root)!r} is in use: {doing} the {what} that holds it, "
                f"{other.describe()}; {fix}")

    def release(self) -> None:
        """Give the lock up; the last holder to leave removes ``locks/`` (without waiting: this
        also runs from a signal handler, which must never block on the mutex)."""
        if self._fd is None:
            return
        self.file.unlink(missing_ok=True)
        os.close(self._fd)
        self._fd = None
        _HELD.discard(self._key)
        self._tidy()

    def _tidy(self) -> None:
        if not _GUARD.acquire(blocking=False):
            return
        try:
            fd = os.open(self.folder / MUTEX, os.O_RDWR)
        except OSError:
            _GUARD.release()
            return
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            if not any(self.folder.glob("*.json")):
                (self.folder / MUTEX).unlink()
                self.folder.rmdir()
        except OSError:
            pass  # another holder is here, or is taking the mutex: it tidies
        finally:
            os.close(fd)
            _GUARD.release()

    def __enter__(self) -> RunLock:
        return self

    def __exit__(self, *exc) -> None:
        self.release()
