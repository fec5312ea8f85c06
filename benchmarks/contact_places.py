"""Where the hexapod's body touches the terrain in C MuJoCo with its exact geoms: which part, and
where on it. This is what the contact proxies (``trgo_jax.robots.proxies``) must cover.

    python -m benchmarks.contact_places --gaits 128 --terrains E1,E2,E2_h1.0

For ``--gaits`` random tripod-like gaits of 5 s, every contact of a non-foot geom at every
``--every``-th physics step, in the geom's frame: for the torso box, the face it lies on (the one
its point is nearest to, as a share of the half-extent) and, on the four side faces, whether it is
in the lower or the upper half and how high above the bottom the highest lies; for a capsule, in which fifth of its length (end caps included)
from the parent's end (the start of its ``fromto``). A tibia's far cap lies inside its foot, so
C MuJoCo reports contacts of it where the foot sinks in by more than their radii's difference. Writes ``OUT.json`` and ``OUT.md`` (default
``runs/benchmarks/contact_places-<device>``).
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import time
from pathlib import Path

import jax
import mujoco
import numpy as np

from benchmarks.machine import device_name
from trgo_jax import terrains
from trgo_jax.robots import hexapod
from trgo_jax.sim import native

FACES = ("bottom", "top", "front", "back", "left", "right")
PARTS = ("torso", "coxa", "femur", "tibia")


def _face(p: np.ndarray, half: np.ndarray) -> tuple[str, str]:
    """(face, "lower"/"upper" on a side face else "") of a point ``p`` in the box's frame."""
    k = int(np.argmax(np.abs(p) / half))
    face = {(2, -1): "bottom", (2, 1): "top", (0, 1): "front", (0, -1): "back", (1, 1): "left",
            (1, -1): "right"}[(k, int(np.sign(p[k])) or 1)]
    return face, ("" if k == 2 else ("lower" if p[2] < 0 else "upper"))


def places(name: str, X: np.ndarray, every: int) -> dict:
    m = hexapod.build_model(terrains.load(name))
    d = mujoco.MjData(m)
    steps = int(round(5.0 / m.opt.timestep))
    ctrl = native.controls(X, omega=2 * np.pi, steps=steps, dt=m.opt.timestep)
    G = mujoco.mjtObj.mjOBJ_GEOM
    kind = {g: next((p for p in PARTS if p in (mujoco.mj_id2name(m, G, g) or "")), None) for g in range(m.ngeom)}
    half = np.asarray(hexapod.TORSO_SIZE) / 2
    counts = {"torso": {}, **{p: np.zeros(5, int) for p in PARTS[1:]}}
    touching = dict.fromkeys(PARTS, 0)
    side_top = 0.0  # m: the highest contact on a side face of the torso, above its bottom
    for i in range(len(X)):
        mujoco.mj_resetDataKeyframe(m, d, 0)
        d.qpos[:] = hexapod.initial_qpos(m)
        mujoco.mj_forward(m, d)
        for k in range(steps):
            d.ctrl[:] = ctrl[i, k]
            mujoco.mj_step(m, d)
            if k % every:
                continue
            seen = set()
            for c in d.contact[:d.ncon]:
                g = c.geom2 if m.geom_bodyid[c.geom1] == 0 else c.geom1
                part = kind[g]
                if part is None:
                    continue
                seen.add(part)
                local = d.geom_xmat[g].reshape(3, 3).T @ (c.pos - d.geom_xpos[g])
                if part == "torso":
                    face, level = _face(local, half)
                    key = " ".join(filter(None, (face, level)))
                    counts["torso"][key] = counts["torso"].get(key, 0) + 1
                    if level:
                        side_top = max(side_top, float(local[2] + half[2]))
                else:  # capsule: a fromto capsule's local z points from its end to its start
                    r, hl = m.geom_size[g, :2]
                    s = np.clip((hl + r - local[2]) / (2 * (hl + r)), 0.0, 1.0 - 1e-9)
                    counts[part][int(s * 5)] += 1
            for part in seen:
                touching[part] += 1
    samples = len(X) * len(range(0, steps, every))
    return {"terrain": name, "gaits": len(X), "samples": samples, "touching": touching,
            "torso": counts["torso"], "torso_side_top_m": side_top, **{p: counts[p].tolist() for p in PARTS[1:]}}


def markdown(result: dict) -> str:
    lines = [f"# Where the body touches the terrain, C MuJoCo, exact geoms ({result['device']})", "",
             f"`{result['command']}`, {result['date']}. {result['gaits']} random tripod-like gaits, 5 s, "
             f"contacts at every {result['every']}th step.", "",
             "| terrain | samples | samples with torso / coxa / femur / tibia contact | torso contacts by face | "
             "highest on a torso side, above its bottom (cm) | "
             "coxa / femur / tibia contacts by fifth of the length (from the parent's end) |",
             "| --- | ---: | --- | --- | ---: | --- |"]
    for r in result["rows"]:
        t = r["touching"]
        faces = ", ".join(f"{k} {v}" for k, v in sorted(r["torso"].items(), key=lambda kv: -kv[1])) or "none"
        caps = "; ".join(f"{p} {'/'.join(map(str, r[p]))}" for p in PARTS[1:])
        lines.append(f"| {r['terrain']} | {r['samples']} | {' / '.join(str(t[p]) for p in PARTS)} | {faces} | "
                     f"{100 * r['torso_side_top_m']:.1f} | {caps} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--terrains", default="E1,E2,E2_h1.0")
    p.add_argument("--gaits", type=int, default=128)
    p.add_argument("--every", type=int, default=5, help="look at every k-th physics step")
    p.add_argument("--out", default=None)
    args = p.parse_args(argv)
    X = np.asarray(hexapod.sample(jax.random.PRNGKey(1), args.gaits))
    result = {"device": device_name(), "date": time.strftime("%Y-%m-%d %H:%M"), "gaits": args.gaits,
              "every": args.every, "command": "python -m benchmarks.contact_places " + " ".join(
                  argv if argv is not None else sys.argv[1:]), "rows": []}
    out = Path(args.out) if args.out else Path("runs/benchmarks") / (
        "contact_places-" + re.sub(r"[^A-Za-z0-9]+", "_", result["device"]).strip("_"))
    out.parent.mkdir(parents=True, exist_ok=True)
    for name in args.terrains.split(","):
        result["rows"].append(places(name.strip(), X, args.every))
        out.with_suffix(".json").write_text(json.dumps(result, indent=2))
        out.with_suffix(".md").write_text(markdown(result))
        print(markdown(result).splitlines()[-1], flush=True)
    return result


if __name__ == "__main__":
    main()
