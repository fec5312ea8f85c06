"""The throughput records of a run folder: every sweep process writes one into ``throughput/``
(its wall time from the first unit to the last, the gaits it simulated and the physics steps
they took), and the report sums them by machine (trgo_jax.study.analyse.overview).

Sustained steps/s = the steps a sweep simulated / its whole wall time: compilation, Tr-GIGP's
host-side work, small batches and waits are all in the denominator. Set beside a saturated
benchmark on the same card (``benchmarks.throughput``) it says how much of the physics' speed the
study kept. The pool's steady rate (phases of the batched ``mjx`` path, after each program
shape's first run) is recorded too.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
from pathlib import Path

from trgo_jax.study.core import integrity

FOLDER = "throughput"


def write_record(root: Path, *, machine: str, code: str, backend: str, impl: str, units: int, finished: int,
                 wall_s: float, gaits: int, steps_per_episode: int, phases: list[dict]) -> Path | None:
    """Write one sweep process's record (nothing when it simulated nothing). Returns its path."""
    if gaits <= 0 or wall_s <= 0:
        return None
    now = _dt.datetime.now(_dt.timezone.utc)
    steps = gaits * steps_per_episode
    rec = {"date": now.strftime("%Y-%m-%d %H:%M UTC"), "machine": machine, "code": code, "backend": backend,
           "impl": impl, "units": units, "finished": finished, "wall_s": wall_s, "gaits": gaits,
           "steps_per_episode": steps_per_episode, "steps": steps, "steps_per_s": steps / wall_s,
           "phases": phases}
    folder = Path(root) / FOLDER
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{now.strftime('%Y%m%dT%H%M%S')}-{os.getpid()}.json"
    integrity.write_text(path, json.dumps(rec, indent=1) + "\n")
    return path


def load(root: Path) -> list[dict]:
    """The run folder's records, oldest first (unreadable ones left out)."""
    out = []
    for p in sorted((Path(root) / FOLDER).glob("*.json")):
        try:
            out.append(json.loads(p.read_text()))
        except (OSError, ValueError):
            continue
    return out
