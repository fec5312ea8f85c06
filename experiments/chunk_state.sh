# Which run state a device call of experiments/gpu_chunk.sh resumes (sourced by it; tested by
# tests/test_chunk_state.py). Each call numbers the state it packs: chunk_seq in state.tgz, one
# more than the newer of the carried state and the machine's. A warm machine may still hold an
# older carry, since a carried path sometimes stays for a later call that does not name it;
# unpacked over the run this machine has gone on with, it would put the units back to older
# checkpoints (the thirteenth session redid 86 generations of nine units that way). So a carry
# older than the machine's run is left alone.
#
# chunk_restore RUN CARRY: unpack CARRY/state.tgz (or copy CARRY, a folder to start from: a
# config.yaml, perhaps source/) into RUN unless RUN holds a newer state; set machine_seq and
# carried_seq (-1: nothing carried); return 1, saying why, when there is nothing to run.
chunk_restore() {
  local run=$1 carry=$2
  mkdir -p "$run"
  machine_seq=$(cat "$run/chunk_seq" 2>/dev/null || echo 0)
  if [ -f "$carry/state.tgz" ]; then carried_seq=$(tar xzf "$carry/state.tgz" -O chunk_seq 2>/dev/null || true)
    carried_seq=${carried_seq:-0}
  elif [ -d "$carry" ]; then carried_seq=0; else carried_seq=-1; fi
  if [ "$carried_seq" -lt 0 ] && [ "$machine_seq" -eq 0 ]; then
    echo "nothing to run: carry $carry (from gpu_unpack.sh, or a folder with config.yaml to start from)" >&2
    return 1
  elif [ "$carried_seq" -lt 0 ]; then
    echo "no $carry carried: resuming the run this machine holds (call $machine_seq)"
  elif [ "$carried_seq" -lt "$machine_seq" ]; then
    echo "the carried $carry (call $carried_seq) is older than the run this machine holds (call $machine_seq): resuming the machine's"
  elif [ -f "$carry/state.tgz" ]; then tar xzf "$carry/state.tgz" -C "$run"
  else (cd "$carry" && tar cf - --exclude=./jaxcache --exclude=./jaxcache.tgz .) | tar xf - -C "$run"; fi
}

# chunk_pack RUN OUT: number RUN's state and pack it into OUT/state.tgz (after chunk_restore)
chunk_pack() {
  local run=$1 out=$2
  echo $(( (machine_seq > carried_seq ? machine_seq : carried_seq) + 1 )) > "$run/chunk_seq"
  tar czf "$out/state.tgz" -C "$run" config.yaml source checkpoints finished_elsewhere.txt chunk_seq
}
