"""trgo_jax.study.core.integrity: atomic writes with recorded digests, verification, quarantine."""

import json
import os
import subprocess

import numpy as np
import pytest

from trgo_jax.study.core import integrity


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
    assert integrity.repair(tmp_path, [tmp_path / "cells"], ("*.json",), say=lines.append) == [q]
    assert len(lines) == 1 and lines[0].startswith("cells/d.json is not a readable JSON file") and "quarantine/" in lines[0]
