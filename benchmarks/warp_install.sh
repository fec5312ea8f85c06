# On the device machine, after benchmarks/device_env.sh, in the call that follows the two calls
# that brought .warpA and .warpB (benchmarks/warp_pack.sh): put warp-lang into /tmp/site.
# A call's carried paths do not stay in the repo for the next call, so each of those two calls
# copies its part to /tmp/wp (which stays while the machine is warm): see benchmarks/results/gpu/README.md.
# On a machine kept warm since an earlier install, warp is still in /tmp/site: nothing to do.
set -euo pipefail
if python3 -c "import warp" 2>/dev/null; then
  python3 -c "import warp as wp; wp.init(); print('warp', wp.__version__, wp.get_cuda_devices(), '(installed before)')"; exit 0
fi
A=.warpA; B=.warpB
[ -f $A/warp.so.xz.part-00 ] || A=/tmp/wp/.warpA
[ -f $B/warp_pkg.tgz ] || B=/tmp/wp/.warpB
[ -f $A/warp.so.xz.part-00 ] && [ -f $B/warp_pkg.tgz ] || {
  echo "warp parts missing (.warpA and .warpB, from the two calls before, in /tmp/wp): the machine was not kept warm" >&2; exit 1; }
tar xzf $B/warp_pkg.tgz -C /tmp/site
cat $A/warp.so.xz.part-* $B/warp.so.xz.part-* | xz -d > /tmp/site/warp/bin/warp.so
[ "$(sha256sum /tmp/site/warp/bin/warp.so | cut -d' ' -f1)" = "$(cat $B/warp.so.sha256)" ] || {
  echo "warp.so does not match its checksum" >&2; exit 1; }
python3 -c "import warp as wp; wp.init(); print('warp', wp.__version__, wp.get_cuda_devices())"
