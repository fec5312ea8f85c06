# On the workstation, after a job of chunk.sh (or bench*.sh) on the offline host: keep what it
# returned so that the next job resumes, and gather the finished cells for the report.
# Usage, from the repository root: bash tools/offline_gpu/unpack.sh F CONFIG
#   (F: the folder the job's returned files came back to)
#   runs/CONFIG_carry   state.tgz (config, source runs, checkpoints, external_cells.txt) and
#                       jaxcache.tgz (XLA's cache), packed: upload it with the next job
#   runs/CONFIG         every finished cell so far beside the config and sources: the folder
#                       `python -m experiments.sweep --out runs/CONFIG --report-only` (its own config)
#                       reports on
#   runs/CONFIG_bench   bench.tgz's throughput reports, when the job returned one
#   runs/CONFIG_warpcache  warpcache.tgz, Warp's compiled kernels, when the job returned one
set -euo pipefail
F=$1; cfg=$2
carry=runs/${cfg}_carry; full=runs/$cfg
[ -f "$F/state.tgz" ] || { echo "no state.tgz in $F: the sweep did not get to pack its state" >&2; exit 1; }
mkdir -p "$full"
rm -rf "$carry" && mkdir -p "$carry"  # units finished since the last job have dropped their checkpoints
cp "$F/state.tgz" "$carry/" && chmod u+w "$carry/state.tgz"
if [ -f "$F/jaxcache.tgz" ]; then cp "$F/jaxcache.tgz" "$carry/" && chmod u+w "$carry/jaxcache.tgz"; fi
# the next job uploads .whl, the tracked files and $carry in 64 MiB, counted in disk blocks
# (61.6 MiB of bytes can be 66.8 MiB of blocks, and is refused): the cache goes first
tracked=$(git ls-files -z | xargs -0 du -c -B1 | tail -1 | cut -f1)
# (a missing folder counts as its usual size: `du ... | cut` prints nothing then, which $(( )) refuses)
size_of() { local b; b=$(du -s -B1 "$1" 2>/dev/null | cut -f1); echo "${b:-$2}"; }
carried=$(( $(size_of .whl $((20 * 1048576))) + $(size_of "$carry" 0) + tracked ))
# a Warp study's job on a freshly started host uploads .warpC beside them (README.md here)
cfgtext=$(tar xzf "$carry/state.tgz" -O config.yaml)
if [[ $cfgtext == *"impl: warp"* ]]; then
  carried=$(( carried + $(size_of .warpC $((19 * 1048576))) )); fi
if [ "$carried" -gt $((64 * 1048576)) ] && [ -f "$carry/jaxcache.tgz" ]; then
  rm "$carry/jaxcache.tgz"
  echo "$carry/jaxcache.tgz dropped: .whl, the tracked files and $carry came to $carried bytes, over the 64 MiB a job uploads"
  carried=$(( carried - $(du -B1 "$F/jaxcache.tgz" | cut -f1) ))
fi
[ "$carried" -le $((64 * 1048576)) ] || echo "warning: .whl, the tracked files and $carry come to $carried bytes, over the 64 MiB a job uploads" >&2
if ls "$F"/cells.tgz.part-* >/dev/null 2>&1; then cat "$F"/cells.tgz.part-* | tar xz -C "$full"; fi
tar xzf "$F/state.tgz" -C "$full" config.yaml source
tar xzf "$F/state.tgz" -C "$full" throughput 2>/dev/null || true  # states packed before the records existed have none
# Warp's kernel cache (a Warp study): too large to travel beside .warpC and the state, so the
# first jobs on a freshly started host bring it apart (README.md here) into /tmp/wp
if [ -f "$F/warpcache.tgz" ]; then mkdir -p "runs/${cfg}_warpcache" && cp "$F/warpcache.tgz" "runs/${cfg}_warpcache/" \
  && chmod u+w "runs/${cfg}_warpcache/warpcache.tgz"; fi
if [ -f "$F/bench.tgz" ]; then mkdir -p "runs/${cfg}_bench" && tar xzf "$F/bench.tgz" -C "runs/${cfg}_bench"; fi
echo "$carry: $(tar tzf "$carry/state.tgz" | grep -c "^checkpoints/.*\.npz$" || true) checkpoints," \
  "$(tar tzf "$carry/state.tgz" | grep -c "^source/.*\.npz$" || true) source runs; $full: $(ls "$full/cells" 2>/dev/null | grep -c "\.npz$") finished cells"
