"""On the workstation: shrink the MuJoCo wheels in ``.whl/`` for the offline GPU host.

A job uploads at most 64 MiB. The mujoco 3.17 wheel is 26.7 MB and mujoco-mjx 7.3 MB, but
most of it is never loaded by a study: MuJoCo Studio and its GUI toolkits
(``mujoco/experimental/``, 15.8 MB packed), the Filament renderer (``_render_filament``, 1.9 MB)
and MJX's test models (``mujoco/mjx/test_data/``, 6.5 MB). ``import mujoco`` and
``from mujoco import mjx`` load none of them. Without them the wheels are 24 MB smaller, which
leaves room in one job for XLA's compilation cache beside a study's state, or for the second
part of warp-lang (``warp_pack.sh``).

Each wheel is rewritten in place (its RECORD without the dropped files; a wheel already slim is
left as it is). The cp311 wheels of the same release, slimmed so and installed alone on the
path, pass ``tests/test_hexapod.py`` and ``tests/test_sim.py`` (C MuJoCo and MJX on the CPU).

Usage, from the repository root: python tools/offline_gpu/slim_wheels.py [.whl]
"""

import pathlib
import sys
import zipfile

DROP = ("mujoco/experimental/", "mujoco/_render_filament", "mujoco/mjx/test_data/")


def slim(path: pathlib.Path) -> int:
    """Rewrite the wheel at ``path`` without the ``DROP`` files; returns how many it dropped."""
    with zipfile.ZipFile(path) as z:
        infos = z.infolist()
        keep = [i for i in infos if not i.filename.startswith(DROP)]
        if len(keep) == len(infos):
            return 0
        tmp = path.with_suffix(".slim")
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED, compresslevel=9) as out:
            for info in keep:
                data = z.read(info)
                if info.filename.endswith(".dist-info/RECORD"):
                    lines = data.decode().splitlines(keepends=True)
                    data = "".join(l for l in lines if not l.startswith(DROP)).encode()
                out.writestr(info, data, compress_type=zipfile.ZIP_DEFLATED, compresslevel=9)
    tmp.replace(path)
    return len(infos) - len(keep)


def main(argv=None):
    folder = pathlib.Path((argv or sys.argv[1:] or [".whl"])[0])
    wheels = sorted(folder.glob("mujoco*.whl"))
    if not wheels:
        sys.exit(f"no mujoco wheels in {folder}/ (download them first: tools/offline_gpu/README.md)")
    for w in wheels:
        before = w.stat().st_size
        n = slim(w)
        print(f"{w.name}: {before / 1e6:.1f} -> {w.stat().st_size / 1e6:.1f} MB ({n} files dropped)")


if __name__ == "__main__":
    main()
