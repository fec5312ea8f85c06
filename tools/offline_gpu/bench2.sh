# Benchmark job 2: cheaper settings that keep the physics, at batch 16384 on E1, then the rest of the
# job resumes the paper study (tools/offline_gpu/chunk.sh).
# - line-search cap: under vmap MJX's line search is a scan of ls_iterations steps whose lax.cond
#   turns into select, so every world pays the cap; on the CPU 8:8 gives the objectives of 8:16
#   (benchmarks/results/fidelity-cpu-2core-mjx-settings.md). Solvers 8:16, 8:8, 8:4.
# - loop unrolling (unroll=4) and MJX's contact cap (max_contacts=12), at 8:8.
# Outputs: $OUT/bench.tgz (the four throughput reports) and chunk.sh's files.
# Usage on the host: source tools/offline_gpu/job_env.sh && bash tools/offline_gpu/bench2.sh VERSION [SECONDS]
mkdir -p /tmp/bench
python3 -m benchmarks.throughput --backends mjx --mjx-batches 16384 --terrains E1 --solvers 8:16,8:8,8:4 --repeat 2 \
  --no-reference --out /tmp/bench/tp_linesearch 2>&1 | grep -v warp | tail -6
python3 -m benchmarks.throughput --backends mjx --mjx-batches 16384 --terrains E1 --solvers 8:8 --repeat 2 \
  --variants "unroll=4;max_contacts=12" --no-reference --out /tmp/bench/tp_unroll_contacts 2>&1 | grep -v warp | tail -6
tar czf $OUT/bench.tgz -C /tmp bench  # one file: a job returns at most 8
CODE_VERSION=$1 bash "$(dirname "$0")/chunk.sh" $((${2:-555} - SECONDS)) paper
