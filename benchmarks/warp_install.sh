# On the device machine, after benchmarks/device_env.sh: put warp-lang into /tmp/site from the
# two parts benchmarks/warp_pack.sh made. A call's carried paths do not stay in the repo for the
# next call, so .warpA comes in a call of its own that copies it to /tmp/wp (which stays while the
# machine is warm), and .warpB with the wheels in the call right after, which runs this; each part
# is looked for in the repo, then in /tmp/wp (benchmarks/results/gpu/README.md).
# On a machine kept warm since an earlier install, warp is still in /tmp/site: nothing to do.
set -euo pipefail
if python3 -c "import warp" 2>/dev/null; then
  python3 -c "import warp as wp; wp.init(); print('warp', wp.__version__, wp.get_cuda_devices(), '(installed before)')"; exit 0
fi
A=.warpA; B=.warpB
[ -f $A/warp.so.xz.part-00 ] || A=/tmp/wp/.warpA
[ -f $B/warp_pkg.tgz ] || B=/tmp/wp/.warpB
[ -f $A/warp.so.xz.part-00 ] && [ -f $B/warp_pkg.tgz ] || {
  echo "warp parts missing (.warpA from the call before, in /tmp/wp, and .warpB, carried in this call or copied to /tmp/wp): the machine was not kept warm?" >&2; exit 1; }
tar xzf $B/warp_pkg.tgz -C /tmp/site
cat $A/warp.so.xz.part-* $B/warp.so.xz.part-* | xz -d > /tmp/site/warp/bin/warp.so
[ "$(sha256sum /tmp/site/warp/bin/warp.so | cut -d' ' -f1)" = "$(cat $B/warp.so.sha256)" ] || {
  echo "warp.so does not match its checksum" >&2; exit 1; }
python3 -c "import warp as wp; wp.init(); print('warp', wp.__version__, wp.get_cuda_devices())"
