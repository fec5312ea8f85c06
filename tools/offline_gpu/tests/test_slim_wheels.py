"""tools/offline_gpu/slim_wheels.py: the wheels uploaded to the offline host lose only what a study
never loads."""

import importlib.util
import zipfile
from pathlib import Path

_spec = importlib.util.spec_from_file_location("slim_wheels", Path(__file__).resolve().parents[1] / "slim_wheels.py")
_mod = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_mod)
slim = _mod.slim

FILES = {
    "mujoco/__init__.py": b"from mujoco import _structs\n",
    "mujoco/_structs.so": b"\x7fELF" + bytes(range(256)) * 8,
    "mujoco/experimental/studio/web/dist/web_client.wasm": b"\0asm" * 1000,
    "mujoco/_render_filament.cpython-312-x86_64-linux-gnu.so": b"\x7fELF" * 500,
    "mujoco/_render.cpython-312-x86_64-linux-gnu.so": b"\x7fELF render",
    "mujoco/mjx/test_data/humanoid.xml": b"<mujoco/>" * 100,
    "mujoco/mjx/_src/forward.py": b"def forward(): pass\n",
}


def _wheel(path):
    record = "".join(f"{name},sha256=x,{len(data)}\n" for name, data in FILES.items())
    record += "mujoco-3.17.0.dist-info/RECORD,,\n"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in FILES.items():
            z.writestr(name, data)
        z.writestr("mujoco-3.17.0.dist-info/RECORD", record)
    return path


def test_slim_drops_studio_filament_and_test_data_and_keeps_the_rest(tmp_path):
    w = _wheel(tmp_path / "mujoco-3.17.0-cp312-cp312-manylinux_2_28_x86_64.whl")
    before = w.stat().st_size
    assert slim(w) == 3
    with zipfile.ZipFile(w) as z:
        assert z.testzip() is None
        names = set(z.namelist())
        kept = {n for n in FILES if not n.startswith(("mujoco/experimental/", "mujoco/_render_filament",
                                                       "mujoco/mjx/test_data/"))}
        assert names == kept | {"mujoco-3.17.0.dist-info/RECORD"}
        for n in kept:
            assert z.read(n) == FILES[n]
        record = z.read("mujoco-3.17.0.dist-info/RECORD").decode().splitlines()
    assert [r.split(",")[0] for r in record] == [n for n in FILES if n in kept] + ["mujoco-3.17.0.dist-info/RECORD"]
    assert w.stat().st_size < before
    # a slim wheel is left as it is
    size, mtime = w.stat().st_size, w.stat().st_mtime_ns
    assert slim(w) == 0 and (w.stat().st_size, w.stat().st_mtime_ns) == (size, mtime)
