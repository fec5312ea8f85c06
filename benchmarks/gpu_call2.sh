# GPU call 2 (2026-12-12, session 2): loop unrolling and MJX's contact cap (max_contact_points) on
# E1 at batch 16384, then the rest of the call resumes the paper study (experiments/gpu_chunk.sh).
# Usage on the device machine: source benchmarks/device_env.sh && bash benchmarks/gpu_call2.sh VERSION [SECONDS]
python3 -m benchmarks.throughput --backends mjx --mjx-batches 16384 --terrains E1 --solvers 8:16 --repeat 2 \
  --variants "default;unroll=2;unroll=4;max_contacts=12" --no-reference --out $OUT/tp_unroll_contacts 2>&1 | grep -v warp | tail -8
TRGO_CODE_VERSION=$1 bash experiments/gpu_chunk.sh $((${2:-555} - SECONDS)) paper
