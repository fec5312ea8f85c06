"""Files that cannot be corrupted silently: atomic writes with a recorded SHA-256, verification
and quarantine.

Every result, source run, checkpoint and recorded config of a run folder is written by
:func:`write_bytes` (or :func:`savez`, :func:`write_text`): into a temporary file in the same
folder, fsync'd; then its SHA-256 is appended to the folder's ``SHA256SUMS`` (the format of
``sha256sum``, so ``sha256sum -c SHA256SUMS`` checks a folder by hand once it is compacted); then
the file is renamed over its name. A crash at any point leaves at the name either the old file
or the new one, each with its digest recorded; the digest is recorded before the rename, so a
reader in another process that sees the new file also finds its digest. A write that fails
(a full disk raises :class:`OutOfSpace`, which names the folder and the bytes it needed) removes
its temporary file, and cuts off a digest line it could not append whole.

:func:`verify` accepts a file whose digest was recorded for its name ("finished" means
verified, not present). A file that has no digest recorded for its name (copied in from
another folder without that folder's ``SHA256SUMS``, or written before the folder kept one) is
read whole instead (an ``.npz`` member by member, each checked against its zip CRC-32; JSON and
YAML parsed) and, if it reads, recorded. Anything else fails verification with a one-line reason;
:func:`quarantine` moves such a file aside into the run folder's ``quarantine/``, where nothing
reads it, so that its unit is computed again.

Appends to ``SHA256SUMS`` take an exclusive ``flock`` on ``.SHA256SUMS.lock`` (processes
sharing a folder, such as shards, never interleave a line); :func:`compact` drops the digests
of files that were replaced or deleted.
"""

from __future__ import annotations

import errno
import fcntl
import gzip
import hashlib
import io
import json
import os
import shutil
import string
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import yaml

SUMS = "SHA256SUMS"
QUARANTINE = "quarantine"
_HEX = set(string.hexdigits.lower())


def digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def file_digest(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@contextmanager
def _locked(folder: Path):
    """An exclusive flock on the folder's SHA256SUMS (a separate file, since compact() replaces
    SHA256SUMS itself)."""
    fd = os.open(Path(folder) / f".{SUMS}.lock", os.O_CREAT | os.O_RDWR, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock


def recorded(folder: Path) -> dict[str, list[str]]:
    """name -> digests recorded for it, oldest first. Lines that are not ``<64 hex>  <name>``
    (a line cut off by a crash, say) are ignored: their file is then checked by reading it."""
    try:
        text = (Path(folder) / SUMS).read_text(errors="replace")
    except (FileNotFoundError, NotADirectoryError):
        return {}
    out: dict[str, list[str]] = {}
    for line in text.splitlines():
        h, sep, name = line.partition("  ")
        if sep and name and len(h) == 64 and set(h) <= _HEX:
            out.setdefault(name, []).append(h)
    return out


def _record(folder: Path, name: str, h: str) -> None:
    """Append one digest line. A line that cannot be written whole (a full disk) is cut off
    again, so SHA256SUMS never holds a torn line that the next append would run into."""
    with _locked(folder):
        fd = os.open(Path(folder) / SUMS, os.O_RDWR | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            end = os.lseek(fd, 0, os.SEEK_END)
            # a line cut off by a crash is ended first, so that it spoils no other line
            line = ("\n" if end and os.pread(fd, 1, end - 1) != b"\n" else "") + f"{h}  {name}\n"
            try:
                data = line.encode()
                while data:
                    data = data[os.write(fd, data):]
                os.fsync(fd)
            except OSError:
                os.ftruncate(fd, end)
                raise
        finally:
            os.close(fd)


class OutOfSpace(OSError):
    """A write found its filesystem full (ENOSPC, EDQUOT). Its message names the folder, the file
    and the bytes the write needed; nothing of the write is left behind."""

    def __init__(self, path: Path, needed: int, err: OSError):
        folder = Path(path).parent
        try:
            free = f"{shutil.disk_usage(folder).free:,} bytes free"
        except OSError:
            free = "free space unknown"
        super().__init__(err.errno, f"no space left on the device of {folder} (writing {Path(path).name} "
                                    f"needs {needed:,} bytes; {free})", str(path))

    def __str__(self) -> str:
        return self.strerror


NO_SPACE = (errno.ENOSPC, errno.EDQUOT)


def out_of_space(err: BaseException) -> bool:
    """Whether ``err`` says a filesystem is full (write_bytes raises OutOfSpace; other writers,
    a plot's, raise OSError ENOSPC)."""
    return isinstance(err, OSError) and err.errno in NO_SPACE


def no_space(err: OSError, root: Path) -> int:
    """A command's answer to a full disk: one line naming the folder (and the bytes a write
    needed), status 2. Every write is atomic, so the folder holds what the last checkpoints
    wrote; an error other than a full disk goes on up."""
    if not out_of_space(err):
        raise err
    what = str(err) if isinstance(err, OutOfSpace) else (
        f"no space left on the device of {Path(err.filename).parent if err.filename else root}")
    print(f"error: {what}; free space there and run the same command: it resumes from the last checkpoints",
          file=sys.stderr)
    return 2


def write_bytes(path: Path, data: bytes, record: bool = True) -> None:
    """Write ``data`` to ``path`` atomically (temporary file, fsync, rename); with ``record``,
    its SHA-256 goes to the folder's SHA256SUMS first. A write that fails removes its temporary
    file; a full filesystem raises :class:`OutOfSpace`."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{threading.get_ident()}.tmp")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        if record:
            _record(path.parent, path.name, digest(data))
        os.replace(tmp, path)
    except OSError as err:
        tmp.unlink(missing_ok=True)
        if out_of_space(err) and not isinstance(err, OutOfSpace):
            raise OutOfSpace(path, len(data), err) from None
        raise


def write_text(path: Path, text: str, record: bool = True) -> None:
    write_bytes(path, text.encode(), record)


def savez(path: Path, arrays: dict[str, np.ndarray], record: bool = True) -> None:
    """``np.savez_compressed`` of ``arrays``, written by :func:`write_bytes`."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    write_bytes(path, buf.getvalue(), record)


def _one_line(err: BaseException) -> str:
    if isinstance(err, ValueError) and "allow_pickle" in str(err):
        return "it holds pickled objects or garbage, which are never unpickled"
    text = str(err).strip().splitlines()
    return f"{type(err).__name__}: {text[0][:160]}" if text else type(err).__name__


def read_json(path: Path):
    """The JSON value of ``path``: a ``.json`` file, or a gzip-compressed ``.json.gz`` (the form
    a published folder keeps its cells in)."""
    path = Path(path)
    raw = path.read_bytes()
    return json.loads(gzip.decompress(raw) if path.name.endswith(".gz") else raw)


def gzip_bytes(data: bytes) -> bytes:
    """``data`` gzip-compressed the same way every time (no timestamp or name in the header), so
    that the same JSON always gives the same ``.json.gz`` bytes and digest."""
    return gzip.compress(data, compresslevel=9, mtime=0)


def readable(path: Path) -> str | None:
    """Why ``path`` cannot be read whole as its suffix says, as a predicate ("is not a readable
    NPZ file (...)"; None: it can). ``.npz``: every
    member is read (zip checks each one's CRC-32), never unpickled; ``.json``, ``.json.gz`` and
    ``.yaml``: parsed. Other suffixes are not checked."""
    path = Path(path)
    try:
        if path.suffix == ".npz":
            with np.load(path, allow_pickle=False) as z:
                for k in z.files:
                    z[k]
        elif path.suffix == ".json" or path.name.endswith(".json.gz"):
            read_json(path)
        elif path.suffix in (".yaml", ".yml"):
            yaml.safe_load(path.read_text())
    except Exception as err:  # noqa: BLE001 - any failure to read is the answer
        kind = "JSON" if path.name.endswith(".json.gz") else path.suffix.lstrip(".").upper() or "file"
        return f"is not a readable {kind} file ({_one_line(err)})"
    return None


def verify(path: Path, record: bool = True) -> str | None:
    """None if ``path`` is verified, else why not: a predicate of one line ("fails its checksum
    ...", "is not a readable NPZ file (...)"). With ``record``, a file that had no digest recorded
    and reads whole gets its digest recorded."""
    path = Path(path)
    try:
        h = file_digest(path)
    except OSError as err:
        return f"cannot be read ({err.strerror or err})"
    known = recorded(path.parent).get(path.name)
    # a second look: another process may have recorded and renamed since SHA256SUMS was read
    if known and (h in known or h in recorded(path.parent).get(path.name, [])):
        return None
    problem = readable(path)
    if known:
        return f"fails its checksum ({SUMS})" + (f" and {problem}" if problem else
                                                 ": its content changed after it was written")
    if problem is None and record:
        _record(path.parent, path.name, h)
    return problem


def quarantine(path: Path, root: Path) -> Path:
    """Move ``path`` (inside run folder ``root``) to ``root/quarantine/<UTC time>/<its place>``;
    returns where it went."""
    path, root = Path(path), Path(root)
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    dest = root / QUARANTINE / stamp / path.relative_to(root)
    if dest.exists():
        dest = dest.with_name(f"{dest.name}.{os.getpid()}")
    dest.parent.mkdir(parents=True, exist_ok=True)
    os.replace(path, dest)
    return dest


def repair(root: Path, folders: list[Path], patterns: tuple[str, ...], *, say) -> list[Path]:
    """Verify every file matching ``patterns`` in ``folders`` of run folder ``root``; move each
    that fails into quarantine, naming it and why in one line through ``say``. Returns the
    original paths of the files moved.

    Another shard may write into the folder meanwhile: a file it removes (a checkpoint of a unit
    it finished) is not damage, and one it replaces after the check (atomically, its digest
    recorded) is a new file, not the one that failed; neither is moved."""
    moved = []
    for folder in folders:
        for pattern in patterns:
            for path in sorted(Path(folder).glob(pattern)):
                try:
                    before = os.stat(path)
                except FileNotFoundError:
                    continue
                problem = verify(path)
                if problem is None:
                    continue
                try:
                    now = os.stat(path)
                    if (now.st_ino, now.st_dev) != (before.st_ino, before.st_dev):
                        continue
                    dest = quarantine(path, root)
                except FileNotFoundError:
                    continue
                say(f"{path.relative_to(root)} {problem}; moved to {dest.relative_to(root)}, "
                    "and what it held is computed again")
                moved.append(path)
    return moved


def compact(folder: Path) -> None:
    """Rewrite the folder's SHA256SUMS with one digest per existing file (two while a writer
    may be between recording and renaming: the current file's and the newest)."""
    folder = Path(folder)
    if not (folder / SUMS).exists():
        return
    with _locked(folder):
        lines = []
        for name, hs in recorded(folder).items():
            p = folder / name
            if not p.is_file():
                continue
            h = file_digest(p)
            keep = ([h] if h in hs else []) + ([hs[-1]] if hs[-1] != h else [])
            lines += [f"{x}  {name}\n" for x in keep]
        write_text(folder / SUMS, "".join(lines), record=False)


def remove_stale_temporaries(folders: list[Path]) -> None:
    """Delete the temporary files write_bytes leaves when a process dies mid-write (call only
    while no other process writes into these folders)."""
    for folder in folders:
        for tmp in Path(folder).glob(".*.tmp"):
            tmp.unlink(missing_ok=True)
