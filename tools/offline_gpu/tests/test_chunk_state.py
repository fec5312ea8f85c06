"""tools/offline_gpu/chunk_state.sh: which run state a job of chunk.sh resumes. The host can
still hold an older upload; unpacked over the run it has gone on with, that upload would put
units back to older checkpoints, so it must be left alone."""
import subprocess
import tarfile
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "chunk_state.sh"


def sh(cmd: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", "-c", f"source {SCRIPT}; {cmd}"], cwd=cwd,
                          capture_output=True, text=True)


def write_state(run: Path, gen: int, seq: int | None) -> None:
    """A run folder as a job leaves it: config, a checkpoint (its generation as its text)."""
    (run / "checkpoints").mkdir(parents=True, exist_ok=True)
    (run / "source").mkdir(exist_ok=True)
    (run / "config.yaml").write_text("name: x\n")
    (run / "checkpoints" / "u.npz").write_text(str(gen))
    (run / "external_cells.txt").write_text("")
    if seq is not None:
        (run / "chunk_seq").write_text(f"{seq}\n")


def pack(src: Path, dest: Path) -> None:
    dest.mkdir(parents=True, exist_ok=True)
    with tarfile.open(dest / "state.tgz", "w:gz") as t:
        for p in sorted(src.iterdir()):
            t.add(p, arcname=p.name)


@pytest.mark.parametrize("carried_seq, machine_seq, resumed_gen", [
    (None, None, 5),  # a fresh host takes the upload (one packed before states were numbered)
    (1, None, 5),
    (2, 1, 5),        # a newer upload (unpacked on the workstation after the host's last job) wins
    (1, 1, 5),        # the same state
    (None, 1, 91),    # an older upload left on the host: the host's run is resumed
    (1, 2, 91),
])
def test_restore_takes_the_newer_state(tmp_path, carried_seq, machine_seq, resumed_gen):
    write_state(tmp_path / "old", 5, carried_seq)
    pack(tmp_path / "old", tmp_path / "carry")
    run = tmp_path / "run"
    if machine_seq is not None:
        write_state(run, 91, machine_seq)
    r = sh(f"chunk_restore {run} carry", tmp_path)
    assert r.returncode == 0, r.stderr
    assert (run / "checkpoints" / "u.npz").read_text() == str(resumed_gen)
    assert ("older than the run this host holds" in r.stdout) == (resumed_gen == 91)


def test_pack_numbers_each_call_past_both(tmp_path):
    write_state(tmp_path / "old", 5, 3)
    pack(tmp_path / "old", tmp_path / "carry")
    run, out = tmp_path / "run", tmp_path / "out"
    out.mkdir()
    r = sh(f"chunk_restore {run} carry && chunk_pack {run} {out}", tmp_path)
    assert r.returncode == 0, r.stderr
    with tarfile.open(out / "state.tgz") as t:
        assert t.extractfile("chunk_seq").read().decode().strip() == "4"
        assert t.extractfile("checkpoints/u.npz").read().decode() == "5"
    # the next job, on the same host with the stale upload still there, resumes job 4
    (run / "checkpoints" / "u.npz").write_text("91")
    r = sh(f"chunk_restore {run} carry && chunk_pack {run} {out}", tmp_path)
    assert "(job 3) is older than the run this host holds (job 4)" in r.stdout
    assert (run / "checkpoints" / "u.npz").read_text() == "91"
    assert (run / "chunk_seq").read_text().strip() == "5"


def test_a_start_folder_and_nothing_carried(tmp_path):
    start = tmp_path / "carry"
    (start / "source").mkdir(parents=True)
    (start / "config.yaml").write_text("name: y\n")
    (start / "jaxcache").mkdir()
    run = tmp_path / "run"
    r = sh(f"chunk_restore {run} carry", tmp_path)
    assert r.returncode == 0, r.stderr
    assert (run / "config.yaml").read_text() == "name: y\n" and not (run / "jaxcache").exists()
    r = sh(f"chunk_restore {tmp_path / 'fresh'} missing", tmp_path)
    assert r.returncode == 1 and "nothing to run" in r.stderr
    (run / "chunk_seq").write_text("2\n")
    r = sh(f"chunk_restore {run} missing", tmp_path)
    assert r.returncode == 0 and "resuming the run this host holds (job 2)" in r.stdout
