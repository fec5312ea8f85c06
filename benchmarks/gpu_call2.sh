# GPU call 2: cheaper settings that keep the physics, at batch 16384 on E1, then the rest of the
# call resumes the paper study (experiments/gpu_chunk.sh).
# - line-search cap: under vmap MJX's line search is a scan of ls_iterations steps whose lax.cond
#   turns into select, so every world pays the cap; on the CPU 8:8 gives the objectives of 8:16
#   (benchmarks/results/fidelity-cpu-2core-mjx-settings.md). Solvers 8:16, 8:8, 8:4.
# - loop unrolling (unroll=4) and MJX's contact cap (max_contacts=12), at 8:8.
# Outputs: $OUT/bench.tgz (the four throughput reports) and gpu_chunk.sh's files.
# Usage on the device machine: source benchmarks/device_env.sh && bash benchmarks/gpu_call2.sh VERSION [SECONDS]
mkdir -p /tmp/bench
python3 -m benchmarks.throughput --backends mjx --mjx-batches 16384 --terrains E1 --solvers 8:16,8:8,8:4 --repeat 2 \
  --no-reference --out /tmp/bench/tp_linesearch 2>&1 | grep -v warp | tail -6
python3 -m benchmarks.throughput --backends mjx --mjx-batches 16384 --terrains E1 --solvers 8:8 --repeat 2 \
  --variants "unroll=4;max_contacts=12" --no-reference --out /tmp/bench/tp_unroll_contacts 2>&1 | grep -v warp | tail -6
tar czf $OUT/bench.tgz -C /tmp bench  # one file: a call returns at most 8
TRGO_CODE_VERSION=$1 bash experiments/gpu_chunk.sh $((${2:-555} - SECONDS)) paper
