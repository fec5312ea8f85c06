# Which run state a job of chunk.sh resumes (sourced by it; tested by tests/test_chunk_state.py
# here). Each job numbers the state it packs: chunk_seq in state.tgz, one more than the newer of
# the uploaded state and the host's. A path uploaded with one job can linger on the host into a
# later job that does not upload it; unpacked over the run the host has gone on with, such a
# stale upload would put the units back to older checkpoints and redo their generations. So an
# upload older than the host's run is left alone.
#
# chunk_restore RUN UPLOAD: unpack UPLOAD/state.tgz (or copy UPLOAD, a folder to start from: a
# config.yaml, perhaps source/) into RUN unless RUN holds a newer state; set machine_seq and
# carried_seq (-1: nothing uploaded); return 1, saying why, when there is nothing to run.
chunk_restore() {
  local run=$1 carry=$2
  mkdir -p "$run"
  machine_seq=$(cat "$run/chunk_seq" 2>/dev/null || echo 0)
  if [ -f "$carry/state.tgz" ]; then carried_seq=$(tar xzf "$carry/state.tgz" -O chunk_seq 2>/dev/null || true)
    carried_seq=${carried_seq:-0}
  elif [ -d "$carry" ]; then carried_seq=0; else carried_seq=-1; fi
  if [ "$carried_seq" -lt 0 ] && [ "$machine_seq" -eq 0 ]; then
    echo "nothing to run: upload $carry (from unpack.sh, or a folder with config.yaml to start from)" >&2
    return 1
  elif [ "$carried_seq" -lt 0 ]; then
    echo "no $carry uploaded: resuming the run this host holds (job $machine_seq)"
  elif [ "$carried_seq" -lt "$machine_seq" ]; then
    echo "the uploaded $carry (job $carried_seq) is older than the run this host holds (job $machine_seq): resuming the host's"
  elif [ -f "$carry/state.tgz" ]; then tar xzf "$carry/state.tgz" -C "$run"
  else (cd "$carry" && tar cf - --exclude=./jaxcache --exclude=./jaxcache.tgz .) | tar xf - -C "$run"; fi
}

# chunk_pack RUN OUT: number RUN's state and pack it into OUT/state.tgz (after chunk_restore),
# with every sweep process's throughput record
chunk_pack() {
  local run=$1 out=$2
  echo $(( (machine_seq > carried_seq ? machine_seq : carried_seq) + 1 )) > "$run/chunk_seq"
  mkdir -p "$run/throughput"  # the sweep processes' throughput records (trgo_jax.study.core.throughput)
  tar czf "$out/state.tgz" -C "$run" config.yaml source checkpoints external_cells.txt chunk_seq throughput
}
