"""Simulation throughput: physics steps per second per backend, batch size and terrain.

    python -m benchmarks.throughput                      # small CPU default (a minute or two)
    python -m benchmarks.throughput --backends mjx --batches 1024,4096,8192,16384 --terrains E1
    python -m benchmarks.throughput --solvers 100:50,4:8,2:4 --fidelity 256   # GPU tuning

Reports, for every (backend, terrain, batch, solver): steady-state steps/s (best of ``--repeat``
timed calls after a warm-up call) and, for ``mjx``, the compile time separately (first call minus
a steady call). Also the bare C ``mj_step`` rate on one thread (``mj_step(m, d, nstep)``, no
Python in the loop) and ``mujoco.rollout`` on one thread: the physical reference for ``native``,
whose target is ``0.9 x bare rate x cores``.

``--fidelity N``: for each reduced solver setting, Spearman rank correlation of f1 and f2 over
N random gaits against MuJoCo's default solver (100 iterations, 50 line-search), same backend.

Writes ``OUT.json`` and ``OUT.md`` (default ``benchmarks/results/throughput-<device>``).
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
from trgo_jax import gait, robot, terrains
from trgo_jax.sim import make_evaluator


def bare_step_rate(terrain, steps: int = 4000) -> dict:
    """One thread, C loop: ``mj_step(m, d, nstep)`` holding the tripod's t = 0 targets, and
    ``mujoco.rollout`` with one thread on the tripod's real control sequence."""
    from mujoco import rollout as mj_rollout

    from trgo_jax.sim import native

    m = robot.build_model(terrain)
    d = robot.initial_data(m)
    amp, phase, offset = gait.decode(gait.tripod())
    d.ctrl[:] = gait.targets(amp, phase, offset, 2 * np.pi, 0.0, xp=np)
    mujoco.mj_step(m, d, nstep=200)
    t0 = time.perf_counter()
    mujoco.mj_step(m, d, nstep=steps)
    bare = steps / (time.perf_counter() - t0)
    s0, _ = native.initial_state(m)
    ctrl = native.controls(gait.tripod()[None], 2 * np.pi, steps, m.opt.timestep)
    with mj_rollout.Rollout(nthread=0) as pool:
        pool.rollout(m, mujoco.MjData(m), s0[None], ctrl[:, :200], nstep=200)
        t0 = time.perf_counter()
        pool.rollout(m, mujoco.MjData(m), s0[None], ctrl, nstep=steps)
        roll1 = steps / (time.perf_counter() - t0)
    return {"bare_mj_step": bare, "rollout_1thread": roll1}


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
        elif k == "unroll":
            kw["unroll"] = int(v)
        elif k == "impl":
            kw["impl"] = v
        else:
            raise SystemExit(f"--variants: unknown key {k!r}; allowed: dt, joint_limits, cone, solver, foot_radius, "
                             "max_contacts, unroll, impl")
    if physics:
        kw["physics"] = physics
    return text, kw


def time_backend(backend, terrain, batch, episode_s, solver, repeat, key, variant=("default", {})) -> dict:
    X = gait.sample(key, batch)
    it, ls = solver
    t0 = time.perf_counter()
    ev = make_evaluator(terrain, backend=backend, episode_s=episode_s, solver_iterations=it,
                        ls_iterations=ls, **variant[1])
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    ev(X)
    first = time.perf_counter() - t0
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        ev(X)
        times.append(time.perf_counter() - t0)
    best = min(times)
    steps = batch * ev.steps_per_episode
    return {
        "backend": backend, "terrain": terrain.name, "batch": batch, "solver": f"{it}:{ls}",
        "variant": variant[0], "impl": getattr(ev, "impl", "jax"), "episode_s": episode_s, "sim_s_per_s": batch * episode_s / best, "steps_per_s": steps / best, "median_steps_per_s": steps / float(np.median(times)),
        "call_s": best, "compile_s": max(first - best, 0.0) if backend == "mjx" else 0.0,
        "build_s": build,
    }


def fidelity(backend, terrain, solvers, n, episode_s, key, variants=(("default", {}),)) -> list[dict]:
    from scipy.stats import spearmanr

    X = gait.sample(key, n)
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
             "## Reference: one thread, C MuJoCo", "", "| terrain | bare mj_step (steps/s) | rollout, 1 thread |",
             "| --- | ---: | ---: |"]
    for name, r in result["reference"].items():
        lines.append(f"| {name} | {r['bare_mj_step']:,.0f} | {r['rollout_1thread']:,.0f} |")
    lines += ["", "## Backends", "",
              "| backend | terrain | batch | solver | variant | steps/s | simulated s per s | compile (s) | vs bare x cores |",
              "| --- | --- | ---: | --- | --- | ---: | ---: | ---: | ---: |"]
    cores = result["cores"]
    for r in result["rows"]:
        ref = result["reference"].get(r["terrain"], {}).get("bare_mj_step")
        ratio = f"{r['steps_per_s'] / (ref * cores):.2f}" if ref and r["backend"] == "native" else ""
        lines.append(f"| {r['backend']} | {r['terrain']} | {r['batch']} | {r['solver']} | {r.get('variant', 'default')} | "
                     f"{r['steps_per_s']:,.0f} | {r.get('sim_s_per_s', 0):,.0f} | {r['compile_s']:.1f} | {ratio} |")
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
    p.add_argument("--backends", default="native,mjx")
    p.add_argument("--batches", default="1,16,64,256", help="comma-separated batch sizes")
    p.add_argument("--mjx-batches", default=None, help="batch sizes for mjx only (default: --batches)")
    p.add_argument("--terrains", default="E0,E1,E2")
    p.add_argument("--episode", type=float, default=1.0, help="episode length in seconds (200 steps/s)")
    p.add_argument("--solvers", default=None, help="ITER:LS list; default 100:50 (and the MJX GPU default on a GPU)")
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--variants", default="default",
                   help="';'-separated model variants for mjx, e.g. 'default;joint_limits=0;cone=elliptic;dt=0.01'")
    p.add_argument("--fidelity", type=int, default=0, help="random gaits for the solver-fidelity check")
    p.add_argument("--fidelity-episode", type=float, default=5.0)
    p.add_argument("--no-reference", action="store_true", help="skip the one-thread C MuJoCo reference")
    p.add_argument("--out", default=None, help="output path without extension")
    args = p.parse_args(argv)

    from trgo_jax.sim.evaluator import MJX_GPU_SOLVER, REFERENCE_SOLVER

    on_gpu = jax.default_backend() != "cpu"
    solvers = _parse_solvers(args.solvers) if args.solvers else (
        [REFERENCE_SOLVER, MJX_GPU_SOLVER] if on_gpu else [REFERENCE_SOLVER])
    backends = [b.strip() for b in args.backends.split(",") if b.strip()]
    variants = [parse_variant(v) for v in args.variants.split(";")]
    batches = [int(b) for b in args.batches.split(",")]
    mjx_batches = [int(b) for b in args.mjx_batches.split(",")] if args.mjx_batches else batches
    names = [t.strip() for t in args.terrains.split(",")]
    ters = [terrains.load(n) for n in names]
    key = jax.random.PRNGKey(0)
    result = {"device": device_name(), "cores": os.cpu_count(), "jax": jax.__version__,
              "mujoco": mujoco.__version__, "date": time.strftime("%Y-%m-%d %H:%M"),
              "command": "python -m benchmarks.throughput " + " ".join(argv if argv is not None else os.sys.argv[1:]),
              "reference": {}, "rows": [], "fidelity": []}
    for t in ters if not args.no_reference else []:
        result["reference"][t.name] = bare_step_rate(t)
        print(f"[reference] {t.name}: {result['reference'][t.name]}", flush=True)
    for backend in backends:
        for t in ters:
            for solver in solvers:
                if backend == "native" and solver != REFERENCE_SOLVER and not args.solvers:
                    continue
                for batch, variant in [(b, v) for v in (variants if backend == "mjx" else variants[:1])
                                       for b in (mjx_batches if backend == "mjx" else batches)]:
                    try:
                        row = time_backend(backend, t, batch, args.episode, solver, args.repeat, key, variant)
                    except Exception as e:  # out of memory at large batches: record and go on
                        print(f"[{backend} {t.name} {batch} {solver}] failed: {type(e).__name__}: {e}"[:300], flush=True)
                        result["rows"].append({"backend": backend, "terrain": t.name, "batch": batch,
                                               "solver": f"{solver[0]}:{solver[1]}", "error": str(e)[:200]})
                        continue
                    result["rows"].append(row)
                    print(f"[{backend} {t.name} batch {batch} solver {row['solver']} {variant[0]}] "
                          f"{row['steps_per_s']:,.0f} steps/s, compile {row['compile_s']:.1f} s", flush=True)
    if args.fidelity:
        for backend in backends:
            for t in ters:
                rows = fidelity(backend, t, solvers, args.fidelity, args.fidelity_episode, jax.random.PRNGKey(1),
                                variants)
                result["fidelity"] += rows
                for r in rows:
                    print(f"[fidelity] {r}", flush=True)
    result["rows"] = [r for r in result["rows"] if "error" not in r] + [r for r in result["rows"] if "error" in r]
    out = Path(args.out) if args.out else Path("benchmarks/results") / (
        "throughput-" + re.sub(r"[^A-Za-z0-9]+", "_", result["device"]).strip("_"))
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".json").write_text(json.dumps(result, indent=2))
    ok_rows = {**result, "rows": [r for r in result["rows"] if "error" not in r]}
    out.with_suffix(".md").write_text(markdown(ok_rows))
    print(markdown(ok_rows))
    return result


if __name__ == "__main__":
    main()
