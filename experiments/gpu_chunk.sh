# One device call of a long GPU study: resume the run folder carried in runs/<name>_carry (config,
# source runs, checkpoints), run the sweep for at most $1 seconds, pack the run folder (without
# bulky finished-cell arrays beyond 16 MiB) into $OUT. Usage on the device machine:
#   source benchmarks/device_env.sh && bash experiments/gpu_chunk.sh SECONDS CONFIG [sweep args...]
secs=$1; cfg=$2; shift 2
run=/tmp/run_$cfg
mkdir -p $run && [ -d runs/${cfg}_carry ] && cp -r runs/${cfg}_carry/. $run/
timeout --signal=INT $secs python3 -m experiments.sweep --config $cfg --backend mjx --out $run --no-progress "$@" 2>&1 | grep -v warp | tee $OUT/sweep.log
echo "sweep exit: ${PIPESTATUS[0]}"
ls $run/source $run/cells $run/checkpoints 2>/dev/null | head -400 > $OUT/files.txt
tar czf $OUT/run.tgz -C $run . && ls -la $OUT
