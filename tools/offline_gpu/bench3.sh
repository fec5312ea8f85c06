# Benchmark job 3: MuJoCo Warp through MJX (impl=warp) beside MJX-JAX (impl=jax: with warp installed,
# the default impl 'auto' is Warp on an NVIDIA GPU), on the same card.
# Needs warp-lang on the host: the jobs before this one upload .warpA and .warpB, this one .warpC
# (warp_pack.sh), and this job begins with warp_install.sh (README.md here).
# - throughput, E1 and E2, batch 16384, 1 s episodes: JAX 8:8 (the study's setting) against Warp
#   at MuJoCo's 100:50 (Warp stops each world's solver at convergence, like C MuJoCo) and 8:8;
# - fidelity and determinism, E2 (rocks), 2048 random gaits, 5 s episodes: rank correlation
#   against C MuJoCo on the host's cores, and whether a second evaluation is bit-identical.
# Outputs: $OUT/bench.tgz, then the rest of the job goes to the paper study (chunk.sh).
# Usage on the host:
#   source tools/offline_gpu/job_env.sh && bash tools/offline_gpu/warp_install.sh && bash tools/offline_gpu/bench3.sh VERSION SECONDS [chunk args]
mkdir -p /tmp/bench
version=$1; total=$2; shift 2
pack() { tar czf $OUT/bench.tgz -C /tmp bench; }  # after every step: a hung step still returns the rest
python3 -m benchmarks.throughput --backends mjx --mjx-batches 16384 --terrains E1,E2 --solvers 8:8 --repeat 2 \
  --variants impl=jax --no-reference --out /tmp/bench/tp_jax 2>&1 | tail -4; pack
timeout 300 python3 -m benchmarks.throughput --backends mjx --mjx-batches 16384 --terrains E1,E2 --solvers 100:50,8:8 \
  --repeat 2 --variants impl=warp --no-reference --out /tmp/bench/tp_warp 2>&1 | grep -v "^Module\|^Warp" | tail -8; pack
timeout 200 python3 -m benchmarks.mjx_fidelity E2 2048 --settings "8:8,impl=jax;100:50,impl=warp;8:8,impl=warp" --repeat-check \
  2>&1 | grep -v "^Module\|^Warp" | tee /tmp/bench/fidelity_warp_E2.md; pack
[ $((total - SECONDS)) -gt 120 ] && CODE_VERSION=$version bash "$(dirname "$0")/chunk.sh" $((total - SECONDS)) paper "$@"
