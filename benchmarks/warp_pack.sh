# Here (not on the device): pack warp-lang 1.18.0 (what mujoco-mjx[warp] 3.17 pins) for the lent
# GPU machine. Its wheel is 149 MB, over the 64 MiB one call may carry, so it travels over two
# calls to the same warm machine (ignored paths already there are kept between calls) as
#   .warpA/  the first 50 MB of bin/warp.so, xz-compressed (78 MB in all)
#   .warpB/  the rest of warp.so.xz and the Python package (without bin/warp-clang.so: the CPU
#            compiler, which Warp loads only if present and a GPU run does not need)
# then benchmarks/warp_install.sh on the device assembles them into /tmp/site.
# Usage: bash benchmarks/warp_pack.sh       (needs pip, xz, split; about 5 minutes on 2 cores)
set -euo pipefail
grep -qx '/.warpA/' .git/info/exclude || printf '/.warpA/\n/.warpB/\n' >> .git/info/exclude
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
python3 -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
  --platform manylinux_2_28_x86_64 -d "$tmp" warp-lang==1.18.0
(cd "$tmp" && python3 -m zipfile -e warp_lang-*.whl pkg)
rm -rf .warpA .warpB && mkdir -p .warpA .warpB
xz -T0 -9 -c "$tmp/pkg/warp/bin/warp.so" | split -b 50m -d - "$tmp/warp.so.xz.part-"
mv "$tmp/warp.so.xz.part-00" .warpA/ && mv "$tmp"/warp.so.xz.part-0* .warpB/
sha256sum "$tmp/pkg/warp/bin/warp.so" | cut -d' ' -f1 > .warpB/warp.so.sha256
rm -f "$tmp/pkg/warp/bin/warp.so" "$tmp/pkg/warp/bin/warp-clang.so"
rm -rf "$tmp/pkg/warp/examples" "$tmp/pkg/warp/tests"
tar czf .warpB/warp_pkg.tgz -C "$tmp/pkg" .
du -sh .warpA .warpB
