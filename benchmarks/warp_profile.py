"""Where MuJoCo Warp's physics step spends its time, function by function.

    python -m benchmarks.warp_profile                                  # E2, 16384 worlds, whole body
    python -m benchmarks.warp_profile --terrains E2,E1 --worlds 16384 --contact body,feet

``--worlds`` random tripod-like gaits step on MuJoCo Warp directly (``mujoco_warp.step``, the
physics the ``mjx`` backend's ``impl: warp`` runs, without JAX around it), at the study's model
and solver settings and the ``mjx`` backend's contact caps (``WARP_CONTACTS_PER_WORLD``,
``WARP_NJMAX``). After ``--warmup`` steps (the robot lands and walks), ``--steps`` steps run under
MuJoCo Warp's event tracer, which records CUDA events around each of its traced functions
(collision, broadphase, narrowphase, constraint, solver, ...). Reported per step: GPU
milliseconds of every traced function as a tree, its share of the step, and the contacts and
constraint rows per world at the end. A second pass without the tracer gives the untraced step
time and steps/s (the tracer's own events cost a little). Without an NVIDIA GPU, MuJoCo Warp runs on the CPU and
only the whole step is timed.

Writes ``OUT.json`` and ``OUT.md`` (default ``runs/benchmarks/warp_profile-<device>``), after each run.
"""

from __future__ import annotations

import argparse
import importlib.util
import re
import sys
import time

import numpy as np

from benchmarks._out import Results, out_path
from benchmarks.machine import device_name
from trgo_jax import terrains
from trgo_jax.robots import hexapod
from trgo_jax.sim import warp as sim_warp
from trgo_jax.study.core.provenance import code_version


def _ctrl_kernel(wp):
    @wp.kernel
    def gait_ctrl(t: float, omega: float, amp: wp.array2d(dtype=float), phase: wp.array2d(dtype=float),
                  offset: wp.array2d(dtype=float), lo: wp.array(dtype=float), hi: wp.array(dtype=float),
                  ctrl: wp.array2d(dtype=float)):
        w, j = wp.tid()
        theta = amp[w, j] * wp.sin(omega * t + phase[w, j]) + offset[w, j]
        ctrl[w, j] = wp.clamp(theta, lo[j], hi[j])
    return gait_ctrl


def _flatten(trace: dict, steps: int, depth: int = 0, out: list | None = None) -> list:
    """Event tree -> rows (depth, name, ms per step, calls per step)."""
    out = [] if out is None else out
    for name, (events, sub) in trace.items():
        out.append((depth, name, float(np.sum(events)) / steps, len(events) / steps))
        _flatten(sub, steps, depth + 1, out)
    return out


def profile(name: str, contact: str, args) -> dict:
    import warp as wp
    from mujoco.mjx.third_party import mujoco_warp as mjw
    from mujoco.mjx.third_party.mujoco_warp._src.warp_util import EventTracer

    m = hexapod.build_model(terrains.load(name), solver_iterations=args.iterations, ls_iterations=args.ls_iterations,
                          contact=contact)
    d = hexapod.initial_data(m)
    n = args.worlds
    mw = mjw.put_model(m)
    dw = mjw.put_data(m, d, nworld=n, naconmax=n * sim_warp.WARP_CONTACTS_PER_WORLD, njmax=sim_warp.WARP_NJMAX)
    import jax
    X = np.asarray(hexapod.sample(jax.random.PRNGKey(args.seed), n))
    amp, phase, offset = (wp.array(np.asarray(a, np.float32), dtype=float) for a in hexapod.decode(X))
    lo, hi = (wp.array(np.asarray(a, np.float32), dtype=float) for a in (hexapod.JOINT_LO, hexapod.JOINT_HI))
    kernel, dt, omega = _ctrl_kernel(wp), float(m.opt.timestep), 2.0 * np.pi

    def step(i):
        wp.launch(kernel, dim=(n, hexapod.N_JOINTS), inputs=[i * dt, omega, amp, phase, offset, lo, hi], outputs=[dw.ctrl])
        mjw.step(mw, dw)

    t0 = time.perf_counter()
    for i in range(args.warmup):
        step(i)
    wp.synchronize()
    warm_s = time.perf_counter() - t0
    with EventTracer(enabled=wp.get_device().is_cuda) as tracer:
        for i in range(args.warmup, args.warmup + args.steps):
            step(i)
        wp.synchronize()
        trace = tracer.trace()
    t0 = time.perf_counter()
    for i in range(args.warmup + args.steps, args.warmup + 2 * args.steps):
        step(i)
    wp.synchronize()
    untraced = (time.perf_counter() - t0) / args.steps
    nacon = int(dw.nacon.numpy()[0])
    nefc = dw.nefc.numpy()
    rows = _flatten(trace, args.steps)
    top = sum(ms for depth, _, ms, _ in rows if depth == 0)
    return {"terrain": name, "contact": contact, "worlds": n, "warmup_steps": args.warmup, "steps": args.steps,
            "warmup_s": warm_s, "step_ms": untraced * 1e3, "steps_per_s": n / untraced,
            "traced_step_ms": top, "contacts_per_world": nacon / n, "contact_cap_per_world": sim_warp.WARP_CONTACTS_PER_WORLD,
            "efc_rows_mean": float(nefc.mean()), "efc_rows_max": int(nefc.max()), "njmax": sim_warp.WARP_NJMAX,
            "tree": [{"depth": dep, "name": nm, "ms": ms, "calls": c, "share": ms / top if top else 0.0}
                     for dep, nm, ms, c in rows]}


def markdown(result: dict) -> str:
    lines = [f"# Where MuJoCo Warp's step spends its time ({result['device']})", "",
             f"`{result['command']}`, {result['date']}, code {result['code']}. Random tripod-like gaits, "
             f"solver {result['iterations']}:{result['ls_iterations']}; GPU time per step from MuJoCo Warp's "
             "event tracer, after the warm-up steps.", ""]
    for r in result["runs"]:
        lines += [f"## {r['terrain']}, {r['contact']} contact, {r['worlds']:,} worlds", "",
                  f"Untraced: {r['step_ms']:.3f} ms per step, **{r['steps_per_s']:,.0f} steps/s**; "
                  + (f"traced {r['traced_step_ms']:.3f} ms." if r["tree"] else "no per-function times (no CUDA device).")
                  + f" Contacts per world at the end: {r['contacts_per_world']:.1f} "
                  f"(buffer {r['contact_cap_per_world']} a world); constraint rows mean {r['efc_rows_mean']:.1f}, "
                  f"max {r['efc_rows_max']} (njmax {r['njmax']}).", "",
                  "| function | ms per step | share of step | calls per step |", "| --- | ---: | ---: | ---: |"]
        for row in r["tree"]:
            if row["share"] >= result["min_share"]:
                lines.append(f"| {'&nbsp;&nbsp;' * row['depth']}{row['name']} | {row['ms']:.3f} | "
                             f"{row['share']:.1%} | {row['calls']:.0f} |")
        lines.append("")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--terrains", default="E2", help="comma-separated terrain names (default E2)")
    p.add_argument("--contact", default="body", help="comma-separated: body (whole body), feet (default body)")
    p.add_argument("--worlds", type=int, default=16384)
    p.add_argument("--warmup", type=int, default=200, help="untimed steps first (default 200: 1 s)")
    p.add_argument("--steps", type=int, default=100, help="traced steps, and as many untraced (default 100)")
    p.add_argument("--iterations", type=int, default=100, help="solver iterations (default 100)")
    p.add_argument("--ls-iterations", type=int, default=50, help="line-search iterations (default 50)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--min-share", type=float, default=0.005, help="leave out functions below this share")
    p.add_argument("--out", default=None)
    args = p.parse_args(argv)
    if importlib.util.find_spec("warp") is None:
        p.error("needs warp-lang: pip install -e '.[warp]'")
    import warp as wp
    wp.init()
    if not wp.get_cuda_device_count():
        print("no NVIDIA GPU: MuJoCo Warp runs on the CPU, and only whole steps are timed (its event "
              "tracer times CUDA events)", file=sys.stderr)
    contacts = args.contact.split(",")
    bad = sorted(set(contacts) - {"body", "feet"})
    if bad:
        p.error(f"--contact: unknown {', '.join(bad)}; allowed: body, feet")
    if args.worlds < 1 or args.steps < 1 or args.warmup < 0:
        p.error("--worlds and --steps must be positive, --warmup at least 0")
    device = device_name()
    record = {"device": device, "date": time.strftime("%Y-%m-%d %H:%M"), "code": code_version(),
              "command": "python -m benchmarks.warp_profile " + " ".join(sys.argv[1:] if argv is None else argv),
              "iterations": args.iterations, "ls_iterations": args.ls_iterations, "min_share": args.min_share,
              "runs": []}
    results = Results(out_path(args.out, "warp_profile-" + re.sub(r"[^A-Za-z0-9]+", "_", device).strip("_")),
                      record, markdown)
    for name in args.terrains.split(","):
        for contact in contacts:
            r = profile(name, contact, args)
            results.add("runs", r)
            print(f"{name} {contact}: {r['steps_per_s']:,.0f} steps/s, {r['contacts_per_world']:.1f} contacts a world",
                  flush=True)
            for row in r["tree"]:
                if row["share"] >= args.min_share:
                    print(f"  {'  ' * row['depth']}{row['name']}: {row['ms']:.3f} ms ({row['share']:.0%})")
    results.done()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
