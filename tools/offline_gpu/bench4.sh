# Benchmark job 4: is the GPU study reproducible, and how fast is MuJoCo Warp's pool over a study's terrains?
# - determinism, E2, 1024 random gaits, 5 s episodes, MJX-JAX 8:8: each evaluated twice, with
#   XLA's default kernels and with --xla_gpu_deterministic_ops=true (rows bit-identical, rank
#   correlation and relative change between the two evaluations), and the throughput of both
#   (E2, batch 16384, in this job);
# - the pooled program (benchmarks.pool_throughput) over the nine failure.yaml terrains x 3000 rows
#   (one generation of its 27 target units, 1 s episodes): MJX-JAX 8:8 against Warp (one model holding the
#   nine terrains);
# then the rest of the job goes to the paper study (chunk.sh). Outputs: $OUT/bench.tgz, packed
# after every step.
# Usage on the host (warp in /tmp/site: warp_install.sh; without it the Warp rows fail and say so):
#   source tools/offline_gpu/job_env.sh && bash tools/offline_gpu/warp_install.sh; bash tools/offline_gpu/bench4.sh VERSION SECONDS [chunk args]
mkdir -p /tmp/bench
version=$1; total=$2; shift 2
pack() { tar czf $OUT/bench.tgz -C /tmp bench; }
quiet() { grep -v "^Module\|^Warp\|^   \|Failed to import"; }
timeout 90 python3 -m benchmarks.mjx_fidelity E2 1024 --settings "8:8,impl=jax" --repeat-check 2>&1 | quiet | tee /tmp/bench/repeat_default.md; pack
XLA_FLAGS=--xla_gpu_deterministic_ops=true timeout 120 python3 -m benchmarks.mjx_fidelity E2 1024 --settings "8:8,impl=jax" \
  --repeat-check 2>&1 | quiet | tee /tmp/bench/repeat_deterministic.md; pack
timeout 60 python3 -m benchmarks.throughput --backends mjx --mjx-batches 16384 --terrains E2 --solvers 8:8 --repeat 1 --variants impl=jax \
  --no-reference --out /tmp/bench/tp_default 2>&1 | quiet | tail -3; pack
XLA_FLAGS=--xla_gpu_deterministic_ops=true timeout 100 python3 -m benchmarks.throughput --backends mjx --mjx-batches 16384 \
  --terrains E2 --solvers 8:8 --repeat 1 --variants impl=jax --no-reference --out /tmp/bench/tp_deterministic 2>&1 | quiet | tail -3; pack
timeout 240 python3 -m benchmarks.pool_throughput --terrains failure --rows 3000 --impls warp,jax --out /tmp/bench/pool_failure \
  2>&1 | quiet | tail -6; pack
[ $((total - SECONDS)) -gt 120 ] && CODE_VERSION=$version bash "$(dirname "$0")/chunk.sh" $((total - SECONDS)) paper "$@"
