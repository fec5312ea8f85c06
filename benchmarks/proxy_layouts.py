"""Contact-proxy layouts of the hexapod: what each costs MJX-JAX and how it ranks gaits.

    python -m benchmarks.proxy_layouts --gaits 256 --terrains E2,E2_h1.0 \\
        --layouts "default;capsule_pitch=0.06,box_edge_pitch=0.06,box_interior_pitch=0.12"

A layout is ``default`` (``trgo_jax.robots.hexapod.PROXIES``) or ``key=value`` fields of
``trgo_jax.robots.proxies.ProxyLayout`` over it. For each layout and terrain: the colliding spheres,
and the Spearman rank correlation of f1 and f2 over ``--gaits`` random 5 s gaits of C MuJoCo with the
proxies against C MuJoCo with the exact geoms (the proxies' geometry alone, without MJX's
numerics), beside the feet-only model's. With ``--mjx-samples S`` (> 0), MJX-JAX's rollout of 32
gaits over S samples (2S steps, solver 8:8) on the first terrain is timed for each layout and for
the feet-only model, in interleaved rounds (best of ``--rounds``), as steps/s and as a share of the
feet-only rate. Writes ``OUT.json`` and ``OUT.md`` (default
``runs/benchmarks/proxy_layouts-<device>``).
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import re
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from scipy.stats import spearmanr

from benchmarks.machine import device_name
from trgo_jax import terrains
from trgo_jax.robots import Robot, hexapod, proxies
from trgo_jax.sim import make_evaluator


def parse_layout(text: str) -> proxies.ProxyLayout:
    text = text.strip()
    if text == "default":
        return hexapod.PROXIES
    fields = {f.name for f in dataclasses.fields(proxies.ProxyLayout)}
    kw = {}
    for part in text.split(","):
        k, _, v = part.partition("=")
        if k.strip() not in fields:
            raise SystemExit(f"--layouts: unknown field {k.strip()!r}; allowed: default, {', '.join(sorted(fields))}")
        kw[k.strip()] = float(v)
    return dataclasses.replace(hexapod.PROXIES, **kw)


def _model(terrain, layout: proxies.ProxyLayout | None, solver=(100, 50)):
    """The hexapod on ``terrain`` with ``layout``'s proxies (None: feet only), solver ``solver``."""
    if layout is None:
        return hexapod.build_model(terrain, solver_iterations=solver[0], ls_iterations=solver[1], contact="feet")
    return hexapod.build_model(terrain, solver_iterations=solver[0], ls_iterations=solver[1], max_contacts=24,
                               collider="proxies", proxy_layout=layout)


def _robot(layout: proxies.ProxyLayout) -> Robot:
    """The hexapod whose model lays its proxies out by ``layout``."""
    return dataclasses.replace(hexapod.ROBOT, build_model=functools.partial(hexapod.build_model, proxy_layout=layout))


def _spheres(m) -> int:
    return int(((m.geom_contype > 0) & (m.geom_bodyid > 0)).sum())


def ranks(name: str, X: np.ndarray, layouts: dict) -> list[dict]:
    """C MuJoCo with each layout's proxies against C MuJoCo with the exact geoms on ``name``."""
    ref = make_evaluator(name, backend="native", episode_s=5.0)(X)[0]
    rho = lambda F: [float(spearmanr(ref[:, k], F[:, k]).statistic) for k in (0, 1)]
    rows = [{"terrain": name, "layout": "feet only", "spheres": 6,
             "rho": rho(make_evaluator(name, backend="native", episode_s=5.0, physics={"contact": "feet"})(X)[0])}]
    for label, layout in layouts.items():
        ev = make_evaluator(name, backend="native", episode_s=5.0, robot=_robot(layout),
                            physics={"collider": "proxies"})
        rows.append({"terrain": name, "layout": label, "spheres": _spheres(ev.model), "rho": rho(ev(X)[0])})
    return rows


def mjx_cost(name: str, layouts: dict, samples: int, rounds: int) -> list[dict]:
    """MJX-JAX steps/s of 32 gaits over ``samples`` samples per layout and feet only, interleaved."""
    from mujoco import mjx

    from trgo_jax.sim import mjx_rollout

    ter = terrains.load(name)
    X = jnp.asarray(hexapod.sample(jax.random.PRNGKey(0), 32), jnp.float32)
    runs = {}
    for label, layout in {"feet only": None, **layouts}.items():
        m = _model(ter, layout, solver=(8, 8))
        mx = jax.device_put(mjx.put_model(m, impl="jax"))
        d0 = jax.device_put(mjx.put_data(m, hexapod.ROBOT.initial_data(m), impl="jax"))
        fn = lambda mx=mx, d0=d0: mjx_rollout.rollout_sensors_jit(mx, d0, X, samples=samples, sub=2,
                                                                   omega=2 * np.pi).block_until_ready()
        t0 = time.perf_counter()
        fn()
        runs[label] = (fn, time.perf_counter() - t0, _spheres(m))
    times = {label: [] for label in runs}
    for _ in range(rounds):
        for label, (fn, _, _) in runs.items():
            t0 = time.perf_counter()
            fn()
            times[label].append(time.perf_counter() - t0)
    steps = 32 * samples * 2
    feet = steps / min(times["feet only"])
    return [{"terrain": name, "layout": label, "spheres": runs[label][2], "steps_per_s": steps / min(t),
             "share_of_feet": steps / min(t) / feet, "first_call_s": runs[label][1]} for label, t in times.items()]


def markdown(result: dict) -> str:
    lines = [f"# Contact-proxy layouts of the hexapod ({result['device']})", "",
             f"`{result['command']}`, {result['date']}. Layouts: " + "; ".join(
                 f"`{k}` = {v}" for k, v in result["layouts"].items()), "",
             f"## C MuJoCo with the proxies against C MuJoCo with the exact geoms ({result['gaits']} random 5 s gaits)",
             "", "| terrain | layout | colliding spheres | rho f1 / f2 |", "| --- | --- | ---: | --- |"]
    for r in result["ranks"]:
        lines.append(f"| {r['terrain']} | {r['layout']} | {r['spheres']} | {r['rho'][0]:.3f} / {r['rho'][1]:.3f} |")
    if result["cost"]:
        lines += ["", "## MJX-JAX, 32 gaits, solver 8:8, 24 contact slots (feet only: its 24)", "",
                  "| terrain | layout | colliding spheres | steps/s | share of feet only | first call (s) |",
                  "| --- | --- | ---: | ---: | ---: | ---: |"]
        for r in result["cost"]:
            lines.append(f"| {r['terrain']} | {r['layout']} | {r['spheres']} | {r['steps_per_s']:,.0f} | "
                         f"{r['share_of_feet']:.2f} | {r['first_call_s']:.0f} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--layouts", default="default")
    p.add_argument("--terrains", default="E2,E2_h1.0")
    p.add_argument("--gaits", type=int, default=256)
    p.add_argument("--mjx-samples", type=int, default=0, help="samples of the timed MJX-JAX rollout (0: none)")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--out", default=None)
    args = p.parse_args(argv)
    layouts = {t.strip(): parse_layout(t) for t in args.layouts.split(";")}
    result = {"device": device_name(), "date": time.strftime("%Y-%m-%d %H:%M"), "gaits": args.gaits,
              "command": "python -m benchmarks.proxy_layouts " + " ".join(argv if argv is not None else sys.argv[1:]),
              "layouts": {k: str(v) for k, v in layouts.items()}, "ranks": [], "cost": []}
    out = Path(args.out) if args.out else Path("runs/benchmarks") / (
        "proxy_layouts-" + re.sub(r"[^A-Za-z0-9]+", "_", result["device"]).strip("_"))
    out.parent.mkdir(parents=True, exist_ok=True)
    save = lambda: (out.with_suffix(".json").write_text(json.dumps(result, indent=2)),
                    out.with_suffix(".md").write_text(markdown(result)))
    X = np.asarray(hexapod.sample(jax.random.PRNGKey(1), args.gaits))
    for name in args.terrains.split(","):
        result["ranks"] += ranks(name.strip(), X, layouts)
        save()
    if args.mjx_samples:
        result["cost"] = mjx_cost(args.terrains.split(",")[0].strip(), layouts, args.mjx_samples, args.rounds)
        save()
    print(markdown(result))
    return result


if __name__ == "__main__":
    main()
