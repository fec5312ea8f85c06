"""Host cost of streaming a sweep to Rerun: one `RerunSink.log_generation` call (a cell's
population, first front and metrics) per population size.

    python -m benchmarks.rerun_logging                    # populations 16, 200, 1000: seconds on 2 CPU cores
    python -m benchmarks.rerun_logging --sizes 16,200,1000,5000 --generations 200 --out benchmarks/results/rerun_logging

Each size logs --generations generations of one cell on E1 (10 metrics; objectives drawn
uniformly, a fifth of the rows failed, at the objectives' penalty) into a recording file, after
a first call that sets the series styles and sends the blueprint. Times are medians per call,
with the first front given (as the sweep passes it) and found by the sink (`rank0_mask=None`).
For scale: a generation of the demo sweep simulates 200 episodes of 5 s, about 2 s on 2 cores
(docs/rerun.md, "Cost"). Writes OUT.json and OUT.md, each row as it finishes (default
runs/benchmarks/rerun_logging; the committed table under benchmarks/results/ only when --out
names it).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks._out import Results, out_path
from benchmarks.machine import device_name
from trgo_jax import terrains
from trgo_jax.objectives import DEFAULT_PENALTY
from trgo_jax.pareto import first_front
from trgo_jax.viz.rerun_sink import RerunSink

CELL = "E1/nsga2/random/s0"
METRICS = {f"m{i}": float(i) for i in range(10)}


def population(n: int) -> np.ndarray:
    """F (n, 2): f1 in [1, 20], f2 in [0.1, 2], a fifth of the rows at the penalty."""
    rng = np.random.default_rng(n)
    F = np.column_stack([rng.uniform(1, 20, n), rng.uniform(0.1, 2, n)])
    F[rng.random(n) < 0.2] = DEFAULT_PENALTY
    return F


def time_logging(F: np.ndarray, generations: int, front_given: bool, folder: Path) -> dict:
    """(first call s, median of the further calls s) of log_generation for one cell."""
    mask = first_front(F) if front_given else None
    with RerunSink(penalty=DEFAULT_PENALTY).open(f"save:{folder / f'{len(F)}-{front_given}.rrd'}") as sink:
        sink.send_blueprint()
        sink.log_terrain(CELL, terrains.load("E1"))
        t0 = time.perf_counter()
        sink.log_generation(CELL, 0, F, mask, METRICS)
        first = time.perf_counter() - t0
        ts = []
        for g in range(1, generations + 1):
            t0 = time.perf_counter()
            sink.log_generation(CELL, g, F, mask, METRICS)
            ts.append(time.perf_counter() - t0)
    return {"first_s": first, "s": float(np.median(ts))}


def to_markdown(res: dict) -> str:
    lines = [f"# Rerun logging cost on {res['device']}", "",
             f"Command: `{res['command']}`. Median of {res['generations']} `log_generation` calls of one cell "
             f"(10 metrics) into a recording file; load average at start {res['loadavg']}.", "",
             "| population | first call (ms) | per generation, front given (ms) | per generation, front found by the sink (ms) |",
             "| --- | --- | --- | --- |"]
    for r in res["rows"]:
        lines.append(f"| {r['n']} | {1e3 * r['first_s']:.2f} | {1e3 * r['given_s']:.2f} | {1e3 * r['found_s']:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="16,200,1000")
    ap.add_argument("--generations", type=int, default=50)
    ap.add_argument("--out", default=None, help="results path without suffix (default runs/benchmarks/rerun_logging)")
    args = ap.parse_args(argv)
    res = Results(out_path(args.out, "rerun_logging"), {
        "device": device_name(), "generations": args.generations,
        "command": " ".join(["python -m benchmarks.rerun_logging", *(argv or [])]),
        "loadavg": " ".join(f"{x:.1f}" for x in os.getloadavg()), "rows": []}, to_markdown)
    with tempfile.TemporaryDirectory() as folder:
        for n in map(int, args.sizes.split(",")):
            F = population(n)
            given = time_logging(F, args.generations, True, Path(folder))
            found = time_logging(F, args.generations, False, Path(folder))
            row = {"n": n, "first_s": given["first_s"], "given_s": given["s"], "found_s": found["s"]}
            res.add("rows", row)
            print(row, flush=True)
    res.done()


if __name__ == "__main__":
    import sys
    main(sys.argv[1:])
