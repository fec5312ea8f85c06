# On the offline host, after job_env.sh: put warp-lang into /tmp/site from the three parts
# warp_pack.sh made. A job's uploaded paths cannot be counted on in the next job, so .warpA and
# .warpB come in jobs of their own that copy them to /tmp/wp (which lasts while the host stays
# up), and .warpC with the wheels in the job right after, which runs this; each part is looked
# for in the repository copy, then in /tmp/wp (README.md here). On a host still up since an
# earlier install, warp is still in /tmp/site: nothing to do.
set -euo pipefail
if python3 -c "import warp" 2>/dev/null; then
  python3 -c "import warp as wp; wp.init(); print('warp', wp.__version__, wp.get_cuda_devices(), '(installed before)')"; exit 0
fi
dirs=()
for d in .warpA .warpB .warpC; do
  if [ -d $d ] && ls $d/warp.so.xz.part-* >/dev/null 2>&1; then dirs+=($d)
  elif [ -d /tmp/wp/$d ] && ls /tmp/wp/$d/warp.so.xz.part-* >/dev/null 2>&1; then dirs+=(/tmp/wp/$d)
  else
    echo "warp part $d missing (uploaded with this job, or copied to /tmp/wp by an earlier job on this host): was the host restarted?" >&2
    exit 1
  fi
done
mkdir -p /tmp/site
tar xzf ${dirs[0]}/warp_pkg.tgz -C /tmp/site
cat "${dirs[0]}"/warp.so.xz.part-* "${dirs[1]}"/warp.so.xz.part-* "${dirs[2]}"/warp.so.xz.part-* | xz -d > /tmp/site/warp/bin/warp.so
[ "$(sha256sum /tmp/site/warp/bin/warp.so | cut -d' ' -f1)" = "$(cat ${dirs[2]}/warp.so.sha256)" ] || {
  echo "warp.so does not match its checksum" >&2; exit 1; }
python3 -c "import warp as wp; wp.init(); print('warp', wp.__version__, wp.get_cuda_devices())"
