# One device call of a long GPU study. Resumes the run state carried in runs/<name>_carry
# (state.tgz and jaxcache.tgz, XLA's compiled programs, from the last call, as
# experiments/gpu_unpack.sh leaves them; at the start, a folder with config.yaml and perhaps
# source/: name runs/<name>_carry in the call's `carry`), runs the sweep for at most SECONDS,
# then packs into $OUT:
#   state.tgz          config, source runs, checkpoints, finished_elsewhere.txt (the ids of every
#                      target cell finished so far, this call's included) and chunk_seq (the
#                      call's number, experiments/chunk_state.sh): the next call
#                      carries it as it is (packed: half the size). The cells themselves stay here (at
#                      about 200 kB each, the study's 135 would not fit the carry beside the wheels).
#   jaxcache.tgz       the persistent compilation cache, carried packed too where it fits the 64 MiB
#                      beside the wheels, the tracked files and the state (gpu_unpack.sh decides); it saves
#                      the next call most of its compile time (the same shapes on the same GPU kind)
#   cells.tgz.part-*   the cells finished in this call (result files), split under the 16 MiB limit
#   sweep.log, files.txt
# Usage on the device machine (from the repo root):
#   source benchmarks/device_env.sh && TRGO_CODE_VERSION=<commit> bash experiments/gpu_chunk.sh SECONDS CONFIG [sweep args]
# TRGO_STOP_GRACE (default 60): seconds between the SIGINT and the hard kill. A unit computing its
# initial population (Tr-GIGP's inner solver: minutes when many Tr-GO cells start together) only
# stops after it, so a call that may stop there needs SECONDS + grace to cover it.
# Here, after the call (F = the reply's files_at): bash experiments/gpu_unpack.sh F <name>
secs=$1; cfg=$2; shift 2
run=/tmp/run_$cfg
carry=runs/${cfg}_carry
# the cache lives in /tmp, which stays while the machine is warm (a carried path is replaced)
cache=/tmp/jc_$cfg
mkdir -p $cache/jaxcache
export JAX_COMPILATION_CACHE_DIR=$cache/jaxcache
# Warp's compiled kernels (its first launch on a fresh machine compiles for minutes): kept in /tmp
# while the machine is warm, packed into $OUT/warpcache.tgz for a Warp study, and unpacked from
# /tmp/wp/warpcache.tgz when an earlier call on a fresh machine copied it there
export WARP_CACHE_PATH=/tmp/warpcache
if [ ! -d /tmp/warpcache ] && [ -f /tmp/wp/warpcache.tgz ]; then tar xzf /tmp/wp/warpcache.tgz -C /tmp; fi
# the carry holds the archives of the last call (gpu_unpack.sh), or a folder to start from; a
# carry older than the run a warm machine holds is left alone (experiments/chunk_state.sh)
source "$(dirname "$0")/chunk_state.sh"
chunk_restore $run $carry || exit 1
if [ -f $carry/jaxcache.tgz ]; then tar xzf $carry/jaxcache.tgz -C $cache; fi
echo "compilation cache: $(ls $cache/jaxcache | wc -l) entries, $(du -sm $cache/jaxcache | cut -f1) MB"
timeout --signal=INT -k ${TRGO_STOP_GRACE:-60} $secs python3 -m experiments.sweep --config $cfg --backend mjx --out $run --no-progress "$@" 2>&1 | grep -v "^Module \|^Warp \|^   \|^Failed to import" | tee $OUT/sweep.log
echo "sweep exit: ${PIPESTATUS[0]}"
(cd $run && ls source cells checkpoints) > $OUT/files.txt 2>&1
(cd $run && { cat finished_elsewhere.txt 2>/dev/null || true; ls cells | sed -n 's/\.npz$//p'; } | sort -u \
  > finished.tmp && mv finished.tmp finished_elsewhere.txt)
echo "target cells finished so far: $(wc -l < $run/finished_elsewhere.txt)"
chunk_pack $run $OUT
tar czf $OUT/jaxcache.tgz -C $cache jaxcache
if grep -q "impl: warp" $run/config.yaml && [ -d /tmp/warpcache ]; then
  tar czf $OUT/warpcache.tgz -C /tmp warpcache; echo "warp kernel cache: $(du -sm /tmp/warpcache | cut -f1) MB"; fi
# whether jaxcache.tgz fits the next call's carry is decided back on the build machine, by
# experiments/gpu_unpack.sh with the real sizes of the wheels, the tracked files and the state
tar czf - -C $run cells | split -b 15m -d - $OUT/cells.tgz.part-
ls -la $OUT
