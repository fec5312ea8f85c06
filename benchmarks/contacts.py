"""How many contacts whole-body walking makes, and what each backend's cap drops.

    python -m benchmarks.contacts                                  # C MuJoCo, small CPU default
    python -m benchmarks.contacts --backend mjx --impl jax --gaits 1024 --terrains E1,E2,E2_h1.0
    python -m benchmarks.contacts --backend mjx --impl warp --gaits 1024

For ``--gaits`` random tripod-like gaits, one episode each, the robot's contact count at every
100 Hz sample (its contact sensor: every robot-terrain contact the simulator kept): mean, 99th
percentile and maximum per world, and the share of samples at each cap:

- C MuJoCo keeps every contact (a heightfield pair yields up to mjMAXCONPAIR, 50), so its counts
  are what the caps of the batched simulators are measured against: the share of its samples
  above MuJoCo Warp's ``WARP_CONTACTS_PER_WORLD`` is what Warp's buffer would drop;
- MJX-JAX emits 4 slots per heightfield pair and keeps the ``MJX_MAX_CONTACTS`` deepest: run
  with ``--max-contacts 244`` (every slot of the 61 proxy spheres, MJX-JAX's default collider) to
  see how often more than the cap are active, and with the default to see the cap at work.

Writes ``OUT.json`` and ``OUT.md`` (default ``runs/benchmarks/contacts-<backend>-<device>``).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from pathlib import Path

import jax
import numpy as np

from benchmarks.machine import device_name
from trgo_jax.robots import hexapod
from trgo_jax.sim import make_evaluator, mjx_jax, warp


def measure(name: str, X: np.ndarray, args) -> dict:
    physics = ({} if args.max_contacts is None else {"max_contacts": args.max_contacts}) | (
        {} if args.collider == "auto" else {"collider": args.collider})
    ev = make_evaluator(name, backend=args.backend, impl=args.impl, episode_s=args.episode, physics=physics)
    t0 = time.perf_counter()
    sens = np.asarray(ev.simulator.sensors(ev.validate(X)))
    wall = time.perf_counter() - t0
    touch = sens[..., hexapod.SENSOR_TOUCH]
    total = touch[..., 0]
    body = total - touch[..., 1:].sum(-1)
    row = {"terrain": name, "backend": ev.backend, "impl": ev.impl, "collider": ev.collider, "gaits": len(X),
           "samples": total.size,
           "mean": float(total.mean()), "p99": float(np.percentile(total, 99)), "max": int(total.max()),
           "body_mean": float(body.mean()), "body_max": int(body.max()), "wall_s": wall}
    for cap_name, cap in (("mjx_cap", mjx_jax.MJX_MAX_CONTACTS), ("warp_cap", warp.WARP_CONTACTS_PER_WORLD)):
        row[f"over_{cap_name}"] = float(np.mean(total > cap))
        row[f"at_{cap_name}"] = float(np.mean(total >= cap))
    return row


def markdown(result: dict) -> str:
    lines = [f"# Contacts per world ({result['device']})", "",
             f"`{result['command']}`, {result['date']}. {result['gaits']} random tripod-like gaits, "
             f"{result['episode_s']} s, contact counts at every 100 Hz sample. Caps: MJX-JAX keeps "
             f"{result['mjx_cap']}, MuJoCo Warp's buffer holds {result['warp_cap']} a world.", "",
             "| terrain | backend | impl | collider | mean | p99 | max | non-foot mean | non-foot max | "
             "share > MJX cap | share > Warp cap |",
             "| --- | --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for r in result["rows"]:
        lines.append(f"| {r['terrain']} | {r['backend']} | {r['impl']} | {r.get('collider', 'exact')} | "
                     f"{r['mean']:.1f} | {r['p99']:.0f} | "
                     f"{r['max']} | {r['body_mean']:.2f} | {r['body_max']} | {r['over_mjx_cap']:.4f} | "
                     f"{r['over_warp_cap']:.4f} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--backend", default="native")
    p.add_argument("--impl", default="auto")
    p.add_argument("--terrains", default="E1,E2,E2_h1.0")
    p.add_argument("--gaits", type=int, default=64)
    p.add_argument("--episode", type=float, default=2.0)
    p.add_argument("--max-contacts", type=int, default=None, help="MJX-JAX's cap (default MJX_MAX_CONTACTS)")
    p.add_argument("--collider", default="auto", help="auto, exact or proxies (trgo_jax.sim.pick_collider)")
    p.add_argument("--out", default=None)
    args = p.parse_args(argv)
    dev = device_name()
    label = args.backend if args.backend == "native" else f"{args.backend}_{args.impl}"
    out = Path(args.out) if args.out else Path("runs/benchmarks") / (
        f"contacts-{label}-" + re.sub(r"[^A-Za-z0-9]+", "_", dev).strip("_"))
    out.parent.mkdir(parents=True, exist_ok=True)
    result = {"device": dev, "date": time.strftime("%Y-%m-%d %H:%M"), "gaits": args.gaits, "episode_s": args.episode,
              "command": "python -m benchmarks.contacts " + " ".join(argv if argv is not None else sys.argv[1:]),
              "mjx_cap": mjx_jax.MJX_MAX_CONTACTS, "warp_cap": warp.WARP_CONTACTS_PER_WORLD, "rows": []}
    X = np.asarray(hexapod.sample(jax.random.PRNGKey(7), args.gaits, mode="tripod"))
    for name in [t.strip() for t in args.terrains.split(",") if t.strip()]:
        row = measure(name, X, args)
        result["rows"].append(row)
        out.with_suffix(".json").write_text(json.dumps(result, indent=2))
        out.with_suffix(".md").write_text(markdown(result))
        print(f"[{name}] mean {row['mean']:.1f}, p99 {row['p99']:.0f}, max {row['max']} contacts a world", flush=True)
    print(markdown(result))
    return result


if __name__ == "__main__":
    main()
