#!/usr/bin/env bash
# Whole-body contact on an NVIDIA GPU: the Warp tests, throughput before/after (t, p, j, n; j: MJX-JAX's
# exact geoms, its sphere proxies and feet only, and the proxies' rank fidelity against C MuJoCo), fidelity
# of Warp against C MuJoCo (f), terrain calibration with Warp (d; C MuJoCo's is committed), contacts per world (c),
# the time of each of MuJoCo Warp's functions in a step (w).
# Usage on the offline GPU host, after job_env.sh and warp_install.sh:
#   bash tools/offline_gpu/contact_bench.sh "t p f d c j n"   (results under $OUT/r, default ./out/r)
set -o pipefail
cd "$(dirname "$0")/../.."
export PYTHONUNBUFFERED=1 JAX_COMPILATION_CACHE_DIR=/tmp/jaxcache
R=${OUT:-out}/r; mkdir -p $R
steps=${1:-"t p f d c"}
q() { grep -v "^Module\|^Warp \|Failed to import" ; }
nvidia-smi --query-gpu=name,memory.total --format=csv,noheader | tee $R/card.txt
git log -1 --format=%H 2>/dev/null | tee $R/commit.txt
for s in $steps; do
  case $s in
  t) timeout 400 python3 -m pytest -q -x -p no:cacheprovider tests/test_contact.py tests/test_sim.py -k "warp" 2>&1 | q | tail -30 | tee $R/tests_warp.txt ;;
  p) timeout 300 python3 -m benchmarks.throughput --backends mjx --mjx-batches 16384,32768 --terrains E2,E1 --episode 5 \
       --solvers 100:50 --repeat 2 --variants "impl=warp" --no-reference --out $R/tp_warp_body 2>&1 | q | tail -8
     timeout 200 python3 -m benchmarks.throughput --backends mjx --mjx-batches 16384,32768 --terrains E2,E1 --episode 5 \
       --solvers 100:50 --repeat 2 --variants "impl=warp,contact=feet" --no-reference --out $R/tp_warp_feet 2>&1 | q | tail -6 ;;
  j) timeout 900 python3 -m benchmarks.throughput --backends mjx --mjx-batches 8192 --terrains E2,E1 --episode 2 \
       --solvers 8:8 --repeat 1 --variants "impl=jax,collider=exact,max_contacts=48;impl=jax,collider=proxies;impl=jax,contact=feet" \
       --no-reference --out $R/tp_jax 2>&1 | q | tail -12
     for t in E1 E2; do timeout 600 python3 -m benchmarks.mjx_fidelity $t 1024 --settings "8:8,impl=jax,collider=proxies" 2>&1 | q | tee $R/fidelity_jax_proxies_$t.md | tail -4; done ;;
  n) timeout 300 python3 -m benchmarks.throughput --backends native --batches 1024 --terrains E1,E2 --episode 5 \
       --repeat 1 --variants "default;contact=feet" --out $R/tp_native 2>&1 | q | tail -20 ;;
  f) for t in E1 E2; do timeout 300 python3 -m benchmarks.mjx_fidelity $t 1024 --settings "100:50,impl=warp" 2>&1 | q | tee $R/fidelity_warp_$t.md | tail -8; done ;;
  # d: the same points and gaits with C MuJoCo need no GPU (benchmarks/results/terrain_difficulty-1024gaits-cpu-2core-native)
  d) timeout 300 python3 -m benchmarks.terrain_difficulty --backend mjx --impl warp --gaits 1024 --episode 5 \
       --rock-heights 0.2,0.4,0.5,0.6,0.8,1.0,1.2 --hill-amplitudes 0.2,0.4,0.6,0.8 --octaves 3,6,11 --named \
       --out $R/terrain_difficulty_warp 2>&1 | q | tail -5 ;;
  # c: C MuJoCo's counts for the same gaits need no GPU (benchmarks/results/contacts-1024gaits-cpu-2core-native)
  c) timeout 200 python3 -m benchmarks.contacts --backend mjx --impl warp --gaits 1024 --episode 5 --terrains E1,E2,E3,E2_h1.0,E1_oct11 --out $R/contacts_warp 2>&1 | q | tail -9
     timeout 300 python3 -m benchmarks.contacts --backend mjx --impl jax --max-contacts 244 --gaits 256 --episode 5 --terrains E2,E2_h1.0 --out $R/contacts_jax_uncapped 2>&1 | q | tail -9 ;;
  w) timeout 300 python3 -m benchmarks.warp_profile --terrains E2,E1 --contact body,feet --worlds 16384 \
       --out $R/warp_profile 2>&1 | q | tail -40 ;;
  esac
done
