"""Simulation throughput: physics steps per second per backend, batch size and terrain.

    python -m benchmarks.throughput                      # small CPU default (about a minute)
    python -m benchmarks.throughput --variants "default;contact=feet"   # what whole-body contact costs
    python -m benchmarks.throughput --backends mjx --mjx-batches 32 --solvers 8:8 \
        --variants "impl=jax,collider=proxies;impl=jax,contact=feet"          # MJX-JAX's contact proxies
    python -m benchmarks.throughput --backends mjx --batches 1024,4096,8192,16384 --terrains E1
    python -m benchmarks.throughput --solvers 100:50,4:8,2:4 --fidelity 256   # GPU tuning

Reports, for every (backend, terrain, batch, solver, variant): steady-state steps/s (best of
``--repeat`` timed calls after a warm-up call) and, for ``mjx``, the compile time separately (first
call minus a steady call). Also the C MuJoCo references (``benchmarks.rates``): the bare
``mj_step`` rate on one thread (``mj_step(m, d, nstep)``, no Python in the loop),
``mujoco.rollout`` on one thread, and the aggregate rate of ``--processes`` (default: as many as
cores) independent bare ``mj_step`` processes started together, the limit for ``native``: its
target is 0.9 x that aggregate. Each ``native`` row also times its own gaits split over as many
one-thread ``mujoco.rollout`` processes (the same work with nothing shared between threads) and
gives the ratio to that. Measure on an idle machine: other load lowers both sides differently. Each
row also gives steps per CPU-second of this process (all its threads, the best call): on a CPU
backend, the work a step costs, which other load moves less than the wall-clock rate. It is a
different ratio: a variant that keeps more threads busy has a better wall-clock rate than its CPU
cost says (on a GPU it counts only the host's share).

``--fidelity N``: for each reduced solver setting, Spearman rank correlation of f1 and f2 over
N random gaits against MuJoCo's default solver (100 iterations, 50 line-search), same backend.

Writes ``OUT.json`` and ``OUT.md`` after every row (default ``runs/benchmarks/throughput-<device>``;
``--out benchmarks/results/NAME`` to record a result in the repository).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import time
from pathlib import Path

import jax
import mujoco
import numpy as np

from benchmarks.machine import device_name
from benchmarks.rates import bare_processes_rate, bare_step_rate, rollout_processes_rate
from trgo_jax import terrains
from trgo_jax.robots import hexapod
from trgo_jax.sim import make_evaluator


def parse_variant(text: str) -> tuple[str, dict]:
    """``"joint_limits=0,cone=elliptic,dt=0.01"`` -> ``(label, make_evaluator kwargs)``."""
    text = text.strip()
    if text in ("", "default"):
        return "default", {}
    physics, kw = {}, {}
    for part in text.split(","):
        k, _, v = part.partition("=")
        k, v = k.strip(), v.strip()
        if k == "dt":
            kw["timestep"] = float(v)
        elif k == "joint_limits":
            physics[k] = v.lower() in ("1", "true", "yes")
        elif k in ("cone", "solver"):
            physics[k] = v
        elif k == "foot_radius":
            physics[k] = float(v)
        elif k == "max_contacts":
            physics[k] = int(v)
        elif k in ("contact", "collider"):
            physics[k] = v
        elif k == "unroll":
            kw["unroll"] = int(v)
        elif k == "impl":
            kw["impl"] = v
        else:
            raise SystemExit(f"--variants: unknown key {k!r}; allowed: dt, joint_limits, cone, solver, foot_radius, "
                             "max_contacts, contact, collider, unroll, impl")
    if physics:
        kw["physics"] = physics
    return text, kw


def time_backend(backend, terrain, batch, episode_s, solver, repeat, key, variant=("default", {}),
                 processes: int = 0) -> dict:
    X = hexapod.sample(key, batch)
    it, ls = solver
    t0 = time.perf_counter()
    ev = make_evaluator(terrain, backend=backend, episode_s=episode_s, solver_iterations=it,
                        ls_iterations=ls, **variant[1])
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    ev(X)
    first = time.perf_counter() - t0
    times, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        ev(X)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    best = min(times)
    steps = batch * ev.steps_per_episode
    same = {}
    if backend == "native" and processes:
        # the same gaits split over independent one-thread rollout processes (a C loop of mj_step
        # each): what native's threads would reach with nothing shared
        contact = variant[1].get("physics", {}).get("contact", "body")
        same = {"same_gaits_processes": max(rollout_processes_rate(terrain.name, np.asarray(X), episode_s,
                                                                   processes, (it, ls), contact)
                                            for _ in range(max(1, repeat)))}
    return {**same,
        "backend": backend, "terrain": terrain.name, "batch": batch, "solver": f"{it}:{ls}",
        "variant": variant[0], "impl": getattr(ev, "impl", "jax"), "episode_s": episode_s, "sim_s_per_s": batch * episode_s / best, "steps_per_s": steps / best, "median_steps_per_s": steps / float(np.median(times)),
        "steps_per_cpu_s": steps / min(cpu), "call_s": best, "compile_s": max(first - best, 0.0) if backend == "mjx" else 0.0,
        "build_s": build,
    }


def fidelity(backend, terrain, solvers, n, episode_s, key, variants=(("default", {}),)) -> list[dict]:
    from scipy.stats import spearmanr

    X = hexapod.sample(key, n)
    ref = make_evaluator(terrain, backend=backend, episode_s=episode_s, solver_iterations=100,
                         ls_iterations=50)(X)[0]
    rows = []
    for variant in variants:
      for it, ls in solvers:
        if (it, ls) == (100, 50) and variant[0] == "default":
            continue
        F = make_evaluator(terrain, backend=backend, episode_s=episode_s, solver_iterations=it,
                           ls_iterations=ls, **variant[1])(X)[0]
        rows.append({
            "backend": backend, "terrain": terrain.name, "solver": f"{it}:{ls}", "variant": variant[0], "n": n,
            "episode_s": episode_s,
            "spearman_f1": float(spearmanr(ref[:, 0], F[:, 0]).statistic),
            "spearman_f2": float(spearmanr(ref[:, 1], F[:, 1]).statistic),
        })
    return rows


def _parse_solvers(s: str) -> list[tuple[int, int]]:
    out = []
    for part in s.split(","):
        if not re.fullmatch(r"\d+:\d+", part.strip()):
            raise SystemExit(f"--solvers: expected ITER:LS pairs like 100:50,4:8, got {part!r}")
        a, b = part.split(":")
        out.append((int(a), int(b)))
    return out


def markdown(result: dict) -> str:
    lines = [f"# Simulation throughput on {result['device']}", "",
             f"Command: `{result['command']}`  ", f"Date: {result['date']}", "",
             "## Reference: C MuJoCo, bare mj_step holding the tripod's first targets", "",
             f"'processes': {result.get('processes', result['cores'])} independent one-thread processes at once, "
             "their aggregate rate: the limit for `native`, whose rows give their ratio to it.", "",
             "| terrain | contact | bare mj_step, 1 thread | rollout, 1 thread | bare mj_step, processes |",
             "| --- | --- | ---: | ---: | ---: |"]
    for name, r in result["reference"].items():
        for sfx, c in (("", "body"), ("_feet", "feet")):
            if "bare_mj_step" + sfx in r:
                lines.append(f"| {name} | {c} | {r['bare_mj_step' + sfx]:,.0f} | {r['rollout_1thread' + sfx]:,.0f} | "
                             f"{r.get('bare_processes' + sfx, float('nan')):,.0f} |")
    lines += ["", "## Backends", "",
              "| backend | terrain | batch | solver | variant | steps/s | simulated s per s | compile (s) | "
              "vs bare processes | same gaits, processes (steps/s) | vs same gaits | steps per CPU-s |",
              "| --- | --- | ---: | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for r in result["rows"]:
        feet = "contact=feet" in str(r.get("variant", ""))
        ref = result["reference"].get(r["terrain"], {}).get("bare_processes_feet" if feet else "bare_processes")
        ratio = f"{r['steps_per_s'] / ref:.2f}" if ref and r["backend"] == "native" else ""
        sg = r.get("same_gaits_processes")
        same = (f"{sg:,.0f} | {r['steps_per_s'] / sg:.2f}") if sg and sg == sg else " | "
        lines.append(f"| {r['backend']} | {r['terrain']} | {r['batch']} | {r['solver']} | {r.get('variant', 'default')} | "
                     f"{r['steps_per_s']:,.0f} | {r.get('sim_s_per_s', 0):,.0f} | {r['compile_s']:.1f} | {ratio} | {same} | "
                     f"{r.get('steps_per_cpu_s', float('nan')):,.0f} |")
    if result.get("fidelity"):
        lines += ["", "## Solver fidelity (Spearman vs 100:50 over random gaits)", "",
                  "| backend | terrain | solver | variant | n | episode (s) | rho f1 | rho f2 |",
                  "| --- | --- | --- | --- | ---: | ---: | ---: | ---: |"]
        for r in result["fidelity"]:
            lines.append(f"| {r['backend']} | {r['terrain']} | {r['solver']} | {r.get('variant', 'default')} | {r['n']} | {r['episode_s']} | "
                         f"{r['spearman_f1']:.3f} | {r['spearman_f2']:.3f} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--backends", default=None, help="comma-separated; default native on a CPU, native,mjx elsewhere")
    p.add_argument("--batches", default="64,256", help="comma-separated batch sizes")
    p.add_argument("--mjx-batches", default=None, help="batch sizes for mjx only (default: --batches)")
    p.add_argument("--terrains", default="E1,E2")
    p.add_argument("--episode", type=float, default=1.0, help="episode length in seconds (200 steps/s)")
    p.add_argument("--solvers", default=None, help="ITER:LS list; default 100:50 (and the MJX GPU default on a GPU)")
    p.add_argument("--repeat", type=int, default=2)
    p.add_argument("--variants", default="default",
                   help="';'-separated model variants, e.g. 'default;contact=feet;cone=elliptic;dt=0.01' "
                        "(unroll and impl apply to mjx only)")
    p.add_argument("--fidelity", type=int, default=0, help="random gaits for the solver-fidelity check")
    p.add_argument("--fidelity-episode", type=float, default=5.0)
    p.add_argument("--no-reference", action="store_true", help="skip the C MuJoCo references")
    p.add_argument("--processes", type=int, default=os.cpu_count(),
                   help="independent bare mj_step processes of the reference (default: the cores)")
    p.add_argument("--out", default=None,
                   help="output path without extension (default runs/benchmarks/throughput-<device>)")
    args = p.parse_args(argv)

    from trgo_jax.sim.evaluator import MJX_GPU_SOLVER, REFERENCE_SOLVER

    on_gpu = jax.default_backend() != "cpu"
    solvers = _parse_solvers(args.solvers) if args.solvers else (
        [REFERENCE_SOLVER, MJX_GPU_SOLVER] if on_gpu else [REFERENCE_SOLVER])
    backends = [b.strip() for b in (args.backends or ("native,mjx" if on_gpu else "native")).split(",") if b.strip()]
    variants = [parse_variant(v) for v in args.variants.split(";")]
    batches = [int(b) for b in args.batches.split(",")]
    mjx_batches = [int(b) for b in args.mjx_batches.split(",")] if args.mjx_batches else batches
    names = [t.strip() for t in args.terrains.split(",")]
    ters = [terrains.load(n) for n in names]
    key = jax.random.PRNGKey(0)
    result = {"device": device_name(), "cores": os.cpu_count(), "processes": args.processes, "jax": jax.__version__,
              "mujoco": mujoco.__version__, "date": time.strftime("%Y-%m-%d %H:%M"),
              "command": "python -m benchmarks.throughput " + " ".join(argv if argv is not None else os.sys.argv[1:]),
              "reference": {}, "rows": [], "fidelity": []}
    out = Path(args.out) if args.out else Path("runs/benchmarks") / (
        "throughput-" + re.sub(r"[^A-Za-z0-9]+", "_", result["device"]).strip("_"))
    out.parent.mkdir(parents=True, exist_ok=True)

    def save():  # after every row, so that an interrupted run keeps what it measured
        result["rows"] = [r for r in result["rows"] if "error" not in r] + [r for r in result["rows"] if "error" in r]
        out.with_suffix(".json").write_text(json.dumps(result, indent=2))
        out.with_suffix(".md").write_text(markdown({**result, "rows": [r for r in result["rows"] if "error" not in r]}))

    contacts = sorted({v[1].get("physics", {}).get("contact", "body") for v in variants})
    for t in ters if not args.no_reference else []:
        ref = {}
        for c in contacts:  # the best of --repeat measurements: other load only ever slows them
            sfx = "" if c == "body" else f"_{c}"
            ones = [bare_step_rate(t, contact=c) for _ in range(args.repeat)]
            ref["bare_mj_step" + sfx] = max(o["bare_mj_step"] for o in ones)
            ref["rollout_1thread" + sfx] = max(o["rollout_1thread"] for o in ones)
            ref["bare_processes" + sfx] = max(bare_processes_rate(t.name, args.processes, contact=c)
                                              for _ in range(args.repeat))
        result["reference"][t.name] = ref
        print(f"[reference] {t.name}: {ref}", flush=True)
        save()
    for backend in backends:
        mine = [v for v in variants if backend == "mjx" or not ({"unroll", "impl"} & set(v[1]))]
        for t in ters:
            for solver in solvers:
                if backend == "native" and solver != REFERENCE_SOLVER and not args.solvers:
                    continue
                for batch, variant in [(b, v) for v in mine for b in (mjx_batches if backend == "mjx" else batches)]:
                    try:
                        row = time_backend(backend, t, batch, args.episode, solver, args.repeat, key, variant,
                                           0 if args.no_reference else args.processes)
                    except Exception as e:  # out of memory at large batches: record and go on
                        print(f"[{backend} {t.name} {batch} {solver}] failed: {type(e).__name__}: {e}"[:300], flush=True)
                        result["rows"].append({"backend": backend, "terrain": t.name, "batch": batch,
                                               "solver": f"{solver[0]}:{solver[1]}", "error": str(e)[:200]})
                        save()
                        continue
                    result["rows"].append(row)
                    save()
                    print(f"[{backend} {t.name} batch {batch} solver {row['solver']} {variant[0]}] "
                          f"{row['steps_per_s']:,.0f} steps/s, compile {row['compile_s']:.1f} s", flush=True)
    if args.fidelity:
        for backend in backends:
            for t in ters:
                rows = fidelity(backend, t, solvers, args.fidelity, args.fidelity_episode, jax.random.PRNGKey(1),
                                variants)
                result["fidelity"] += rows
                save()
                for r in rows:
                    print(f"[fidelity] {r}", flush=True)
    save()
    print(markdown({**result, "rows": [r for r in result["rows"] if "error" not in r]}))
    print(f"wrote {out}.json and .md")
    return result


if __name__ == "__main__":
    main()
