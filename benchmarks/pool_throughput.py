"""Throughput of the pooled program: every terrain of a study in one batch, as the sweep runs it.

``trgo_jax.sim.pool`` simulates the pending rows of all terrains together: MJX-JAX vmaps the
model over a terrain axis (``stack_terrains``), MuJoCo Warp puts every terrain into one model and
moves each world's heightfield into place (``WarpTerrains``). This times that program for T
terrains x R rows each (steady state: best of ``--repeat`` calls after the compiling one).

    python -m benchmarks.pool_throughput --terrains paper --rows 2000,6000 --impls jax,warp
    python -m benchmarks.pool_throughput --terrains failure --rows 1000,3000 --impls jax,warp --out F

``--terrains``: ``paper`` (E1, E2, E3), ``failure`` (the nine terrains of ``failure.yaml``) or a
comma-separated list. Writes ``OUT.json`` and ``OUT.md``, each row as it finishes (default
``runs/benchmarks/pool_throughput``).
"""

from __future__ import annotations

import argparse
import os
import time

import jax
import numpy as np

from benchmarks._out import Results, out_path
from benchmarks.machine import device_name
from trgo_jax.robots import hexapod
from trgo_jax.sim import make_evaluator
from trgo_jax.sim.stacked import stack_terrains

PRESETS = {
    "paper": ["E1", "E2", "E3"],
    "failure": ["E1_oct6", "E1_oct8", "E1_oct11", "E3_oct6", "E3_oct8", "E3_oct11", "E2_h0.6", "E2_h0.8", "E2_h1.0"],
}


def time_pool(names: list[str], rows: int, impl: str, episode_s: float, repeat: int) -> dict:
    """Steps/s of one pooled program over ``names`` x ``rows`` gaits (one ``EvaluationPool`` batch),
    at each implementation's default solver."""
    evs = [make_evaluator(n, backend="mjx", episode_s=episode_s, impl=impl) for n in names]
    fn = stack_terrains([ev.simulator for ev in evs])
    X = np.asarray(hexapod.sample(jax.random.PRNGKey(0), rows * len(names), mode="tripod"), np.float32)
    X, idx = jax.numpy.asarray(X.reshape(len(names), rows, -1)), jax.numpy.arange(len(names), dtype=jax.numpy.int32)
    t0 = time.perf_counter()
    exe, compile_s = fn.compile(X, idx)
    first = jax.tree.map(np.asarray, exe(X, idx))
    first_s = time.perf_counter() - t0
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = jax.tree.map(np.asarray, exe(X, idx))
        times.append(time.perf_counter() - t0)
    steps = len(names) * rows * evs[0].steps_per_episode
    assert all(np.all(np.isfinite(a)) for a in jax.tree.leaves(out))
    return {"impl": impl, "terrains": len(names), "rows": rows, "gaits": len(names) * rows,
            "solver": "%d:%d" % evs[0].solver, "episode_s": episode_s, "steps_per_s": steps / min(times),
            "best_s": min(times), "compile_s": compile_s, "first_call_s": first_s,
            "same_as_first_call": bool(all(np.array_equal(a, b) for a, b in
                                           zip(jax.tree.leaves(first), jax.tree.leaves(out))))}


def markdown(result: dict) -> str:
    lines = [f"# Pooled simulation throughput on {result['device']}", "", f"Command: `{result['command']}`  ",
             f"Date: {result['date']}; terrains: {', '.join(result['terrains'])}", "",
             "| impl | terrains x rows | gaits | solver | steps/s | call (s) | compile (s) | repeat bit-identical |",
             "| --- | --- | ---: | --- | ---: | ---: | ---: | --- |"]
    for r in result["rows"]:
        if "error" in r:
            lines.append(f"| {r['impl']} | {r['terrains']} x {r['rows']} | | | failed: {r['error'][:80]} | | | |")
            continue
        lines.append(f"| {r['impl']} | {r['terrains']} x {r['rows']} | {r['gaits']:,} | {r['solver']} | "
                     f"{r['steps_per_s']:,.0f} | {r['best_s']:.2f} | {r['compile_s']:.1f} | "
                     f"{'yes' if r['same_as_first_call'] else 'no'} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--terrains", default="paper", help="paper, failure or a comma-separated list")
    p.add_argument("--rows", default="1000", help="comma-separated rows per terrain")
    p.add_argument("--impls", default="jax,warp")
    p.add_argument("--episode", type=float, default=1.0)
    p.add_argument("--repeat", type=int, default=2)
    p.add_argument("--out", default=None,
                   help="output path without extension (default runs/benchmarks/pool_throughput)")
    args = p.parse_args(argv)
    names = PRESETS.get(args.terrains) or [t.strip() for t in args.terrains.split(",") if t.strip()]
    result = {"device": device_name(), "jax": jax.__version__, "date": time.strftime("%Y-%m-%d %H:%M"),
              "command": "python -m benchmarks.pool_throughput " + " ".join(argv if argv is not None else os.sys.argv[1:]),
              "terrains": names, "rows": []}
    res = Results(out_path(args.out, "pool_throughput"), result, markdown)
    for impl in [i.strip() for i in args.impls.split(",") if i.strip()]:
        for rows in [int(r) for r in args.rows.split(",")]:
            try:
                r = time_pool(names, rows, impl, args.episode, args.repeat)
            except Exception as e:  # out of memory, a missing warp: record and go on
                r = {"impl": impl, "terrains": len(names), "rows": rows, "error": f"{type(e).__name__}: {e}"[:300]}
            res.add("rows", r)
            print(r, flush=True)
    res.done()
    return result


if __name__ == "__main__":
    main()
