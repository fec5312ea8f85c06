# One device call of a long GPU study. Resumes the run state carried in runs/<name>_carry
# (config.yaml, source/, checkpoints/, and jaxcache/, XLA's compiled programs from the last
# call: name runs/<name>_carry in the call's `carry`), runs the sweep for at most SECONDS, then
# packs into $OUT:
#   state.tgz          config, source runs and checkpoints: unpack into runs/<name>_carry for the
#                      next call (finished cells are not needed there)
#   jaxcache.tgz       the persistent compilation cache (when under 14 MB: it travels in the
#                      64 MiB carry beside the wheels), unpack into runs/<name>_carry too; it saves
#                      the next call most of its compile time (the same shapes on the same GPU kind)
#   cells.tgz.part-*   the finished cells (result files), split under the 16 MiB limit
#   sweep.log, files.txt
# Usage on the device machine (from the repo root):
#   source benchmarks/device_env.sh && TRGO_CODE_VERSION=<commit> bash experiments/gpu_chunk.sh SECONDS CONFIG [sweep args]
# Here, after the call (F = the reply's files_at):
#   tar xzf F/state.tgz -C runs/<name>_carry && tar xzf F/jaxcache.tgz -C runs/<name>_carry
#   cat F/cells.tgz.part-* | tar xz -C runs/<name>_cells
secs=$1; cfg=$2; shift 2
run=/tmp/run_$cfg
carry=runs/${cfg}_carry
mkdir -p $run $carry/jaxcache
export JAX_COMPILATION_CACHE_DIR=$PWD/$carry/jaxcache
(cd $carry && tar cf - --exclude=./jaxcache .) | tar xf - -C $run
echo "compilation cache: $(ls $carry/jaxcache | wc -l) entries, $(du -sm $carry/jaxcache | cut -f1) MB"
timeout --signal=INT -k 60 $secs python3 -m experiments.sweep --config $cfg --backend mjx --out $run --no-progress "$@" 2>&1 | grep -v warp | tee $OUT/sweep.log
echo "sweep exit: ${PIPESTATUS[0]}"
(cd $run && ls source cells checkpoints) > $OUT/files.txt 2>&1
tar czf $OUT/state.tgz -C $run config.yaml source checkpoints
tar czf $OUT/jaxcache.tgz -C $carry jaxcache
if [ $(stat -c %s $OUT/jaxcache.tgz) -gt 14000000 ]; then echo "compilation cache too large to carry: dropped"; rm $OUT/jaxcache.tgz; fi
tar czf - -C $run cells | split -b 15m -d - $OUT/cells.tgz.part-
ls -la $OUT
