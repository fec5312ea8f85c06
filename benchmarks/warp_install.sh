# On the device machine, after benchmarks/device_env.sh, in the call that follows the two calls
# that carried .warpA and .warpB (benchmarks/warp_pack.sh): put warp-lang into /tmp/site.
set -euo pipefail
[ -f .warpA/warp.so.xz.part-00 ] && [ -f .warpB/warp_pkg.tgz ] || {
  echo "warp parts missing (.warpA from the call before last, .warpB from the last call): the machine was not kept warm" >&2; exit 1; }
tar xzf .warpB/warp_pkg.tgz -C /tmp/site
cat .warpA/warp.so.xz.part-* .warpB/warp.so.xz.part-* | xz -d > /tmp/site/warp/bin/warp.so
[ "$(sha256sum /tmp/site/warp/bin/warp.so | cut -d' ' -f1)" = "$(cat .warpB/warp.so.sha256)" ] || {
  echo "warp.so does not match its checksum" >&2; exit 1; }
python3 -c "import warp as wp; wp.init(); print('warp', wp.__version__, wp.get_cuda_devices())"
