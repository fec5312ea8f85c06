"""Sustained simulation throughput of a study: every sweep process writes one record into the run
folder's ``throughput/`` (its wall time from the first unit to the last, the gaits it simulated
and the physics steps they took), and the report sums them by machine.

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
from trgo_jax.study.analyse.tables import fmt_num, md_table

FOLDER = "throughput"


def pool_phase(phase: str, pool, wall_s: float) -> dict:
    """One phase of the batched path: its wall time and its pool's counters."""
    return {"phase": phase, "wall_s": wall_s, "gaits": pool.rows, "padded_gaits": pool.padded_rows,
            "batches": pool.batches, "sim_s": pool.sim_seconds, "compile_s": pool.compile_seconds,
            "steady_steps_per_s": pool.steady_steps_per_s()}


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


def totals(records: list[dict]) -> list[dict]:
    """Per (machine, backend, impl): wall time, gaits, steps and sustained steps/s over all its
    sweep processes; ``compile_s`` the pools' compile time (None where no record has pool phases:
    the native path does not count it)."""
    by: dict[tuple, dict] = {}
    for r in records:
        k = (r["machine"], r["backend"], r.get("impl", "jax"))
        t = by.setdefault(k, {"machine": k[0], "backend": k[1], "impl": k[2], "processes": 0, "wall_s": 0.0,
                              "gaits": 0, "steps": 0, "compile_s": None})
        t["processes"] += 1
        t["wall_s"] += r["wall_s"]
        t["gaits"] += r["gaits"]
        t["steps"] += r["steps"]
        if r.get("phases"):  # the batched path counts compilation; the others do not
            t["compile_s"] = (t["compile_s"] or 0.0) + sum(p.get("compile_s", 0.0) for p in r["phases"])
    for t in by.values():
        t["steps_per_s"] = t["steps"] / t["wall_s"] if t["wall_s"] > 0 else 0.0
    return list(by.values())


def section(root: Path) -> list[str]:
    """The report's throughput section (empty without records)."""
    recs = load(root)
    if not recs:
        return []
    rows = [[t["machine"], t["backend"] + (f" ({t['impl']})" if t["backend"] == "mjx" else ""),
             str(t["processes"]), fmt_num(t["wall_s"], "s"), "–" if t["compile_s"] is None else fmt_num(t["compile_s"], "s"), f"{t['gaits']:,}",
             f"{t['steps']:,}", f"{t['steps_per_s']:,.0f}"] for t in totals(recs)]
    return ["## Throughput", "",
            md_table(["machine", "backend", "sweep processes", "wall s", "of which compiling s", "gaits simulated",
                      "physics steps", "sustained steps/s"], rows), "",
            "Sustained: every physics step the sweep processes simulated (source runs, initial populations, "
            "generations) over their whole wall time, compilation and host-side work included "
            f"(`{FOLDER}/`, one record per process; a stopped and resumed study adds one per process). "
            "Compare with a saturated `benchmarks.throughput` run on the same card.", ""]
