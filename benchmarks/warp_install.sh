# On the device machine, after benchmarks/device_env.sh: put warp-lang into /tmp/site from the
# three parts benchmarks/warp_pack.sh made. A call's carried paths cannot be counted on in the
# next call, so .warpA and .warpB come in calls of their own that copy them to /tmp/wp (which
# stays while the machine is warm), and .warpC with the wheels in the call right after, which runs
# this; each part is looked for in the repo, then in /tmp/wp (benchmarks/results/gpu/README.md).
# On a machine kept warm since an earlier install, warp is still in /tmp/site: nothing to do.
set -euo pipefail
if python3 -c "import warp" 2>/dev/null; then
  python3 -c "import warp as wp; wp.init(); print('warp', wp.__version__, wp.get_cuda_devices(), '(installed before)')"; exit 0
fi
dirs=()
for d in .warpA .warpB .warpC; do
  if [ -d $d ] && ls $d/warp.so.xz.part-* >/dev/null 2>&1; then dirs+=($d)
  elif [ -d /tmp/wp/$d ] && ls /tmp/wp/$d/warp.so.xz.part-* >/dev/null 2>&1; then dirs+=(/tmp/wp/$d)
  else
    echo "warp part $d missing (carried in this call, or copied to /tmp/wp by a call before on this machine): the machine was not kept warm?" >&2
    exit 1
  fi
done
mkdir -p /tmp/site
tar xzf ${dirs[0]}/warp_pkg.tgz -C /tmp/site
cat "${dirs[0]}"/warp.so.xz.part-* "${dirs[1]}"/warp.so.xz.part-* "${dirs[2]}"/warp.so.xz.part-* | xz -d > /tmp/site/warp/bin/warp.so
[ "$(sha256sum /tmp/site/warp/bin/warp.so | cut -d' ' -f1)" = "$(cat ${dirs[2]}/warp.so.sha256)" ] || {
  echo "warp.so does not match its checksum" >&2; exit 1; }
python3 -c "import warp as wp; wp.init(); print('warp', wp.__version__, wp.get_cuda_devices())"
