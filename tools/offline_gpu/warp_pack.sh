# On a machine with network access (not the offline host): pack warp-lang 1.18.0 (what
# mujoco-mjx[warp] 3.17 pins) for the offline GPU host. Its wheel is 149 MB, over the 64 MiB one
# job may upload beside the tracked files, so it travels in three jobs to the same host, in parts
# of at most 32 MB:
#   .warpA/  the first 30 MiB of bin/warp.so, xz-compressed (78 MB in all), and the Python package
#            (without bin/warp-clang.so: the CPU compiler, which Warp loads only if present and a
#            GPU run does not need)
#   .warpB/  the next 30 MiB of warp.so.xz
#   .warpC/  the rest (about 18 MB) and warp.so's SHA-256: it comes with the wheels and a study's
#            state in the job that runs warp_install.sh (README.md here)
# Usage, from the repository root: bash tools/offline_gpu/warp_pack.sh   (needs pip, xz, split;
# about 5 minutes on 2 cores)
set -euo pipefail
for d in A B C; do grep -qx "/.warp$d/" .git/info/exclude || echo "/.warp$d/" >> .git/info/exclude; done
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
python3 -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
  --platform manylinux_2_28_x86_64 -d "$tmp" warp-lang==1.18.0
(cd "$tmp" && python3 -m zipfile -e warp_lang-*.whl pkg)
rm -rf .warpA .warpB .warpC && mkdir -p .warpA .warpB .warpC
xz -T0 -9 -c "$tmp/pkg/warp/bin/warp.so" | split -b 30m -d - "$tmp/warp.so.xz.part-"
[ "$(ls "$tmp"/warp.so.xz.part-* | wc -l)" -eq 3 ] || { echo "warp.so.xz did not split into 3 parts" >&2; exit 1; }
mv "$tmp/warp.so.xz.part-00" .warpA/ && mv "$tmp/warp.so.xz.part-01" .warpB/ && mv "$tmp/warp.so.xz.part-02" .warpC/
sha256sum "$tmp/pkg/warp/bin/warp.so" | cut -d' ' -f1 > .warpC/warp.so.sha256
rm -f "$tmp/pkg/warp/bin/warp.so" "$tmp/pkg/warp/bin/warp-clang.so"
rm -rf "$tmp/pkg/warp/examples" "$tmp/pkg/warp/tests"
tar czf .warpA/warp_pkg.tgz -C "$tmp/pkg" .
du -sh .warpA .warpB .warpC
