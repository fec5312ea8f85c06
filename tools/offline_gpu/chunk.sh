# One job of a long GPU study on the offline host. Resumes the run state uploaded in
# runs/<name>_carry (state.tgz and jaxcache.tgz, XLA's compiled programs, from the last job, as
# unpack.sh leaves them; at the start, a folder with config.yaml and perhaps source/), runs the
# sweep for at most SECONDS, then packs into $OUT:
#   state.tgz          config, source runs, checkpoints, external_cells.txt (the ids of every
#                      target cell finished so far, this job's included) and chunk_seq (the
#                      job's number, chunk_state.sh): the next job uploads it as it is (packed:
#                      half the size). The cells themselves stay on the workstation (at about
#                      200 kB each, a study's 135 would not fit the upload beside the wheels).
#   jaxcache.tgz       the persistent compilation cache, uploaded packed too where it fits the 64 MiB
#                      beside the wheels, the tracked files and the state (unpack.sh decides); it saves
#                      the next job most of its compile time (the same shapes on the same GPU kind)
#   warpcache.tgz      Warp's compiled kernels, for a study with impl: warp
#   cells.tgz.part-*   the cells finished in this job (result files), split under the 16 MiB limit
#   sweep.log, files.txt
# Usage on the host (from the repository root):
#   source tools/offline_gpu/job_env.sh && CODE_VERSION=<commit> bash tools/offline_gpu/chunk.sh SECONDS CONFIG [sweep args]
# CODE_VERSION: the commit the uploaded copy was made from; the copy has no .git, so a stand-in
# `git` on PATH gives the sweep this commit (and a clean tree) to record in every cell.
# STOP_GRACE (default 60): seconds between the SIGINT and the hard kill. A unit computing its
# initial population (Tr-GIGP's inner solver: minutes when many Tr-GO cells start together) only
# stops after it, so a job that may stop there needs SECONDS + grace to cover it.
# On the workstation, after the job (F = the folder its files came back to):
#   bash tools/offline_gpu/unpack.sh F <name>
secs=$1; cfg=$2; shift 2
run=/tmp/run_$cfg
carry=runs/${cfg}_carry
if [ -n "${CODE_VERSION:-}" ]; then
  mkdir -p /tmp/codever
  printf '#!/bin/sh\n# stand-in for git in a copy without .git (tools/offline_gpu/chunk.sh)\ncase " $* " in *" rev-parse "*) echo "%s";; esac\n' \
    "$CODE_VERSION" > /tmp/codever/git && chmod +x /tmp/codever/git
  export PATH=/tmp/codever:$PATH
fi
# the cache lives in /tmp, which lasts while the host stays up (an uploaded path is replaced)
cache=/tmp/jc_$cfg
mkdir -p $cache/jaxcache
export JAX_COMPILATION_CACHE_DIR=$cache/jaxcache
# Warp's compiled kernels (its first launch on a fresh host compiles for minutes): kept in /tmp
# while the host stays up, packed into $OUT/warpcache.tgz for a Warp study, and unpacked from
# /tmp/wp/warpcache.tgz when an earlier job on a freshly started host copied it there
export WARP_CACHE_PATH=/tmp/warpcache
if [ ! -d /tmp/warpcache ] && [ -f /tmp/wp/warpcache.tgz ]; then tar xzf /tmp/wp/warpcache.tgz -C /tmp; fi
# the upload holds the archives of the last job (unpack.sh), or a folder to start from; an
# upload older than the run the host holds is left alone (chunk_state.sh)
source "$(dirname "$0")/chunk_state.sh"
chunk_restore $run $carry || exit 1
if [ -f $carry/jaxcache.tgz ]; then tar xzf $carry/jaxcache.tgz -C $cache; fi
echo "compilation cache: $(ls $cache/jaxcache | wc -l) entries, $(du -sm $cache/jaxcache | cut -f1) MB"
timeout --signal=INT -k ${STOP_GRACE:-60} $secs python3 -m experiments.sweep --config $cfg --backend mjx --out $run --no-progress "$@" 2>&1 | grep -v "^Module \|^Warp \|^   \|^Failed to import" | tee $OUT/sweep.log
echo "sweep exit: ${PIPESTATUS[0]}"
(cd $run && ls source cells checkpoints) > $OUT/files.txt 2>&1
(cd $run && { cat external_cells.txt 2>/dev/null || true; ls cells | sed -n 's/\.npz$//p'; } | sort -u \
  > finished.tmp && mv finished.tmp external_cells.txt)
echo "target cells finished so far: $(wc -l < $run/external_cells.txt)"
chunk_pack $run $OUT
tar czf $OUT/jaxcache.tgz -C $cache jaxcache
if grep -q "impl: warp" $run/config.yaml && [ -d /tmp/warpcache ]; then
  tar czf $OUT/warpcache.tgz -C /tmp warpcache; echo "warp kernel cache: $(du -sm /tmp/warpcache | cut -f1) MB"; fi
# whether jaxcache.tgz fits the next job's upload is decided back on the workstation, by
# unpack.sh with the real sizes of the wheels, the tracked files and the state
tar czf - -C $run cells | split -b 15m -d - $OUT/cells.tgz.part-
ls -la $OUT
