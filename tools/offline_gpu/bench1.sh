# Benchmark job 1 (after job_env.sh): TCA on the GPU, the mjx batch scaling and model variants on E1,
# native on the host's cores, an mjx sweep smoke test, float64. Writes its reports under $OUT.
# Usage on the host: source tools/offline_gpu/job_env.sh && bash tools/offline_gpu/bench1.sh
set -x
python3 -m benchmarks.transfer --sections tca --out $OUT/transfer-gpu 2>&1 | tail -30
python3 -m benchmarks.throughput --backends mjx --mjx-batches 1000,3000,9000,27000 --terrains E1 --solvers 8:16 --repeat 2 --no-reference --out $OUT/tp_batch 2>&1 | tail -12
python3 -m benchmarks.throughput --backends mjx --mjx-batches 16384 --terrains E1 --solvers 8:16,4:8 --repeat 2 --variants "default;joint_limits=0;cone=elliptic;dt=0.01;foot_radius=0.025" --no-reference --out $OUT/tp_variants 2>&1 | tail -16
python3 -m benchmarks.throughput --backends native --batches 4096 --terrains E1 --repeat 2 --out $OUT/tp_native 2>&1 | tail -10
python3 -m experiments.sweep --config gpu_smoke --out $OUT/gpu_smoke --no-progress 2>&1 | tail -8
JAX_ENABLE_X64=1 python3 -m benchmarks.throughput --backends mjx --mjx-batches 8192 --terrains E1 --solvers 8:16 --repeat 2 --no-reference --out $OUT/tp_x64 2>&1 | tail -8
