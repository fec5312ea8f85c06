"""Who computes into a run folder: one lock file per sweep process, so that no two do by accident.

``locks/HOST__PID.json`` holds the holder's PID, host, start time (UTC), the kernel's start
time of that PID (``/proc/PID/stat``: a PID reused by another program is not mistaken for the
sweep), its shard ``[K, N]`` and whether it runs ``--fresh``. Two holders may share a folder only
as different shards K of one N (disjoint blocks of cells); ``--fresh`` shares it with nobody.

A lock whose PID is gone on this host is stale (the sweep was killed) and is taken over with a
note. A lock from another host cannot be checked and counts as live; the refusal says which file
to delete if that sweep is gone. Locks are taken under an exclusive ``flock`` of
``locks/.mutex``, so two sweeps that start at once cannot both pass the check.
"""

from __future__ import annotations

import datetime as _dt
import fcntl
import json
import os
import socket
from dataclasses import dataclass
from pathlib import Path

from trgo_jax.study.integrity import write_text

FOLDER = "locks"


class RunFolderLocked(RuntimeError):
    """Another live sweep holds the run folder in a way that excludes this one."""


def _process_start(pid: int) -> str | None:
    """Field 22 of /proc/PID/stat (start time in clock ticks since boot), None where unknown."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rsplit(")", 1)[-1].split()[19]


@dataclass(frozen=True)
class Holder:
    pid: int
    host: str
    started: str
    process_start: str | None
    shard: tuple[int, int]
    fresh: bool
    file: Path

    def describe(self) -> str:
        k, n = self.shard
        what = "--fresh" if self.fresh else ("the whole grid" if n == 1 else f"shard {k}/{n}")
        return f"PID {self.pid} on {self.host}, started {self.started} ({what})"

    def alive(self) -> bool:
        """False only when this host can tell the process is gone (or its PID reused)."""
        if self.host != socket.gethostname():
            return True
        try:
            os.kill(self.pid, 0)
        except ProcessLookupError:
            return False
        except PermissionError:
            pass  # another user's process: alive
        now = _process_start(self.pid)
        return self.process_start is None or now is None or now == self.process_start


def _read(path: Path) -> Holder | None:
    try:
        d = json.loads(path.read_text())
        return Holder(int(d["pid"]), str(d["host"]), str(d["started"]), d.get("process_start"),
                      (int(d["shard"][0]), int(d["shard"][1])), bool(d.get("fresh")), path)
    except (OSError, ValueError, KeyError, TypeError, IndexError):
        return None


def holders(root: Path) -> list[Holder]:
    """The lock files of a run folder that can be read (live or not)."""
    return [h for h in (_read(p) for p in sorted((Path(root) / FOLDER).glob("*.json"))) if h is not None]


class RunLock:
    """``with RunLock(root, shard=(k, n), fresh=False).acquire(note):`` ... releases on exit.

    acquire raises RunFolderLocked (naming the holder and what to do) when a live holder
    conflicts; ``note(line)`` is told of each stale lock taken over.
    """

    def __init__(self, root: Path, shard: tuple[int, int] = (0, 1), fresh: bool = False):
        self.root = Path(root)
        self.shard = (int(shard[0]), int(shard[1]))
        self.fresh = bool(fresh)
        self.file = self.root / FOLDER / f"{socket.gethostname()}__{os.getpid()}.json"
        self.held = False

    def _conflicts(self, other: Holder) -> bool:
        if self.fresh or other.fresh:
            return True
        return other.shard[1] != self.shard[1] or other.shard[0] == self.shard[0]

    def check(self) -> None:
        """Raise RunFolderLocked if a live holder conflicts, touching nothing (a quick refusal
        before the work of starting; :meth:`acquire` checks again under the mutex)."""
        for other in holders(self.root):
            if other.file != self.file and self._conflicts(other) and other.alive():
                raise RunFolderLocked(self._refusal(other))

    def acquire(self, note=print) -> RunLock:
        folder = self.root / FOLDER
        folder.mkdir(parents=True, exist_ok=True)
        fd = os.open(folder / ".mutex", os.O_CREAT | os.O_RDWR, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
            for path in sorted(folder.glob("*.json")):
                if path == self.file:
                    continue
                other = _read(path)
                if other is None:  # lock files are written atomically: this one is not ours
                    note(f"{path}: not a readable lock file; removed")
                    path.unlink(missing_ok=True)
                elif not other.alive():
                    note(f"taking over the stale lock of {other.describe()}: that process is gone")
                    path.unlink(missing_ok=True)
                elif self._conflicts(other):
                    raise RunFolderLocked(self._refusal(other))
            me = {"pid": os.getpid(), "host": socket.gethostname(),
                  "started": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC"),
                  "process_start": _process_start(os.getpid()), "shard": list(self.shard), "fresh": self.fresh}
            write_text(self.file, json.dumps(me) + "\n", record=False)
            self.held = True
        finally:
            os.close(fd)
        return self

    def _refusal(self, other: Holder) -> str:
        doing = "--fresh would delete the files of" if self.fresh else "refusing to compute beside"
        fix = ("wait for it to finish or stop it (Ctrl-C, or kill PID " f"{other.pid}), or use another --out"
               if self.fresh or other.fresh or other.shard[1] == 1 or self.shard[1] == 1
               else "run a different shard K of the same N, or another --out")
        gone = (f"; if that process is gone, delete {other.file}" if other.host != socket.gethostname() else "")
        return (f"run folder {str(self.root)!r} is in use: {doing} the sweep that holds it, "
                f"{other.describe()}; {fix}{gone}")

    def release(self) -> None:
        if self.held:
            self.file.unlink(missing_ok=True)
            self.held = False

    def __enter__(self) -> RunLock:
        return self

    def __exit__(self, *exc) -> None:
        self.release()
