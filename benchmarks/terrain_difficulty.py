"""Terrain difficulty, calibrated by measurement: what random tripod-like gaits do on rocks of
growing height and hills of growing amplitude and octaves.

    python -m benchmarks.terrain_difficulty                     # small CPU default (~2 min)
    python -m benchmarks.terrain_difficulty --gaits 512 --episode 5 --out benchmarks/results/terrain_difficulty-cpu
    python -m benchmarks.terrain_difficulty --backend mjx --gaits 2048 --episode 5   # on a GPU
    python -m benchmarks.terrain_difficulty --gaits 1024 --episode 5 --rock-heights 1.2,2,3,4 \
        --boulder-heights 2,3,4 --hill-amplitudes 0.8,1.0 --octaves 3 --steep-half-sizes 2,1.5,1.2,1 \
        --out benchmarks/results/terrain_difficulty-falls   # the falling regime

For every point: ``--gaits`` gaits drawn by ``trgo_jax.robots.hexapod.sample(mode="tripod")`` (seeded,
the same gaits at every point), one episode each, and the share that fall (roll over or blow
up), reverse, get stuck (no progress over the last 40 % of the episode), reach the target point
ahead (0.1 m/s x T, upright: the paper's success) and the mean fraction of the episode a
torso, coxa, femur or tibia geom touched the terrain (``trgo_jax.objectives``). The points:
flat ground (E0); rocks as in E2 (same seed, count and radii) with their maximum height swept
in paper units times ``--height-scale`` metres; boulders (``--boulder-heights``: a tenth as many,
three times as wide); hills as in E1 (same seed) with the amplitude swept at each of
``--octaves``; steep hills (``--steep-half-sizes``: amplitude 1 m, the relief limit, on smaller
fields); and, with ``--named``, every terrain under ``terrains/``. Each row also gives the slope
of the surface within 1 m of the start, and the plot the share that falls against it.

Rows are written to ``OUT.json`` and ``OUT.md`` as each finishes, and the plot to ``OUT.png``
at the end (default ``OUT``: ``runs/benchmarks/terrain_difficulty-<device>``). A run stopped
part-way keeps its finished rows, and rerunning the same command skips them.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import time
from pathlib import Path

import jax
import numpy as np

from benchmarks.machine import device_name
from trgo_jax import terrain_config, terrains
from trgo_jax.robots import hexapod
from trgo_jax.sim import make_evaluator

SHARES = ("fell", "reversed", "stuck", "success")
E2_ROCKS = {"count": 400, "radius": [0.05, 0.15], "clear_radius": 0.4}
# boulders: a tenth as many rocks, three times as wide, for the falling regime
BIG_ROCKS = {"count": 40, "radius": [0.15, 0.45], "clear_radius": 0.4}
SLOPE_RADIUS_M = 1.0  # slopes are measured within this distance of the start, where the gaits walk


def points(args) -> list[tuple[str, str, float, dict]]:
    """(group, label, x, terrain config) for every point of the sweep."""
    out = [("flat", "E0", 0.0, {"seed": 0})]
    for h in _floats(args.rock_heights):
        out.append(("rocks", f"rocks h{h:g}", h, {"seed": 2, "rocks": {
            "height": h, "height_scale": args.height_scale, **E2_ROCKS}}))
    for h in _floats(args.boulder_heights):
        out.append(("boulders", f"boulders h{h:g}", h, {"seed": 2, "rocks": {
            "height": h, "height_scale": args.height_scale, **BIG_ROCKS}}))
    for o in [int(v) for v in args.octaves.split(",") if v.strip()]:
        for a in _floats(args.hill_amplitudes):
            out.append((f"hills, {o} octaves", f"hills o{o} a{a:g}", a,
                        {"seed": 1, "hills": {"octaves": o, "amplitude": a}}))
    # steeper hills at the relief limit: the same 3-octave hills on a smaller field, so that each
    # feature is narrower (octave o has 2^o lattice cells across the field)
    for hs in _floats(args.steep_half_sizes):
        out.append(("steep hills, 3 octaves, amplitude 1 m", f"steep hills half{hs:g}", hs,
                    {"seed": 1, "half_size": hs, "hills": {"octaves": 3, "amplitude": 1.0}}))
    if args.named:
        for name in terrains.available():
            out.append(("named", name, 0.0, name))
    return out


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v.strip()]


def slope_deg(terrain, radius: float = SLOPE_RADIUS_M) -> dict[str, float]:
    """Slope of the surface (degrees from horizontal, central differences on the grid) within
    ``radius`` metres of the start: median, 90th percentile and maximum."""
    gy, gx = np.gradient(np.asarray(terrain.heights, np.float64), terrain.cell)
    angle = np.degrees(np.arctan(np.hypot(gx, gy)))
    c = np.linspace(-terrain.half_size, terrain.half_size, angle.shape[0])
    near = np.hypot(c[None, :], c[:, None]) <= radius
    a = angle[near]
    return {"slope_median_deg": float(np.median(a)), "slope_p90_deg": float(np.percentile(a, 90)),
            "slope_max_deg": float(a.max())}


def measure(terrain, X, args) -> dict:
    ev = make_evaluator(terrain, backend=args.backend, episode_s=args.episode, impl=args.impl)
    t0 = time.perf_counter()
    F, m = ev(X)
    wall = time.perf_counter() - t0
    row = {k: float(np.mean(m[k])) for k in SHARES}
    row["body_contact"] = float(np.mean(m["body_contact"]))
    row["median_dx"] = float(np.median(m["dx"]))
    row["relief_m"] = float(terrain.heights.max())
    row.update(slope_deg(terrain))
    row["steps_per_s"] = X.shape[0] * ev.steps_per_episode / wall
    return row


# The design the failure study needs, as shares of flat ground's reach (E0): the study's terrains
# hard but walkable, rocks of 0.5 passable, 0.8 mostly blocked, 1.0 blocked, and hills of 11
# octaves harder than of 6 at the same amplitude.
CHECKS = (
    ("E1, E2, E3 walkable (reach >= 0.4 x flat)", lambda r: all(r[n] >= 0.4 * r["E0"] for n in ("E1", "E2", "E3"))),
    ("E1, E2, E3 harder than flat (reach < flat)", lambda r: all(r[n] < r["E0"] for n in ("E1", "E2", "E3"))),
    ("rocks 0.5 passable (E2 reach >= 0.25 x flat)", lambda r: r["E2"] >= 0.25 * r["E0"]),
    ("rocks 0.8 mostly blocked (E2_h0.8 reach <= 0.25 x flat)", lambda r: r["E2_h0.8"] <= 0.25 * r["E0"]),
    ("rocks 1.0 blocked (E2_h1.0 reach <= 0.05 x flat)", lambda r: r["E2_h1.0"] <= 0.05 * r["E0"]),
    ("hills: 11 octaves harder than 6 (E1_oct11 and E3_oct11 reach < their oct6)",
     lambda r: r["E1_oct11"] < r["E1_oct6"] and r["E3_oct11"] < r["E3_oct6"]),
)


def verdict(result: dict) -> list[tuple[str, bool]]:
    """Each of ``CHECKS`` on the named terrains' rows (empty without ``--named``)."""
    reach = {r["label"]: r["success"] for r in result["rows"] if r["group"] == "named"}
    out = []
    for text, check in CHECKS:
        try:
            out.append((text, bool(check(reach))))
        except KeyError:
            pass
    return out


def markdown(result: dict) -> str:
    lines = [f"# Terrain difficulty ({result['device']})", "",
             f"`{result['command']}`, {result['date']}, backend {result['backend']}, "
             f"{result['gaits']} random tripod-like gaits, {result['episode_s']} s episodes, "
             f"rock height scale {result['height_scale']} m per paper unit. Shares of the gaits; "
             "'reach' = upright at the target point ahead (0.1 m/s x T); 'body contact' = mean "
             "fraction of the episode a non-foot geom touched the terrain; slopes within "
             f"{SLOPE_RADIUS_M:g} m of the start (median / 90th percentile).", "",
             "| group | terrain | x | relief (m) | slope (deg) | fell | reversed | stuck | reach | body contact | median dx (m) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in result["rows"]:
        slope = (f"{r['slope_median_deg']:.0f} / {r['slope_p90_deg']:.0f}" if "slope_p90_deg" in r else "-")
        lines.append(f"| {r['group']} | {r['label']} | {r['x']:g} | {r['relief_m']:.3f} | {slope} | {r['fell']:.3f} | "
                     f"{r['reversed']:.3f} | {r['stuck']:.3f} | {r['success']:.3f} | {r['body_contact']:.3f} | "
                     f"{r['median_dx']:.3f} |")
    falls = fall_summary(result)
    if falls:
        lines += ["", "## Where the robot falls", "", falls]
    checks = verdict(result)
    if checks:
        lines += ["", "## The named terrains against the study's design", "",
                  "| check | holds |", "| --- | --- |"] + [f"| {t} | {'yes' if ok else 'no'} |" for t, ok in checks]
    return "\n".join(lines) + "\n"


def fall_summary(result: dict) -> str:
    """One sentence: the steepest point measured and the largest fall share, and whether half of
    the random gaits fall anywhere."""
    rows = [r for r in result["rows"] if "slope_p90_deg" in r and r["group"] != "named"]
    if not rows:
        return ""
    worst = max(rows, key=lambda r: (r["fell"], r["slope_p90_deg"]))
    steep = max(rows, key=lambda r: r["slope_p90_deg"])
    half = [r for r in rows if r["fell"] >= 0.5]
    first = min(half, key=lambda r: r["slope_p90_deg"]) if half else None
    text = (f"Steepest point: {steep['label']} (90th-percentile slope {steep['slope_p90_deg']:.0f} deg, "
            f"fell {steep['fell']:.3f}). Largest fall share: {worst['fell']:.3f} on {worst['label']} "
            f"({worst['slope_p90_deg']:.0f} deg). ")
    text += (f"At least half of the gaits fall from {first['label']} on ({first['slope_p90_deg']:.0f} deg)."
             if first else "No point makes half of the gaits fall.")
    return text


def plot(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = result["rows"]
    groups = [g for g in dict.fromkeys(r["group"] for r in rows) if g not in ("flat", "named")]
    hills = [g for g in groups if g.startswith("hills")]  # plotted against amplitude
    fig, axes = plt.subplots(1, 4, figsize=(20, 4.2))
    flat = next((r for r in rows if r["group"] == "flat"), None)
    rocks = [r for r in rows if r["group"] == "rocks"]
    ax = axes[0]
    for k, style in zip(SHARES, ("-o", "-s", "-^", "-D")):
        if rocks:
            ax.plot([r["x"] for r in rocks], [r[k] for r in rocks], style, label="reach" if k == "success" else k)
    if flat:
        ax.axhline(flat["success"], color="grey", ls=":", label="reach on flat ground")
    ax.set(xlabel=f"rock height (paper units; x {result['height_scale']} m)", ylabel="share of gaits",
           title="rocks (E2-style)", ylim=(-0.02, 1.02))
    ax.legend(fontsize=8)
    for ax, key, title in ((axes[1], "success", "hills: reach the target"), (axes[2], "stuck", "hills: stuck")):
        for g in hills:
            rs = [r for r in rows if r["group"] == g]
            ax.plot([r["x"] for r in rs], [r[key] for r in rs], "-o", label=g.split(", ")[1])
        if flat and key == "success":
            ax.axhline(flat["success"], color="grey", ls=":", label="flat ground")
        ax.set(xlabel="hill amplitude (m)", ylabel="share of gaits", title=title, ylim=(-0.02, 1.02))
        ax.legend(fontsize=8)
    ax = axes[3]
    for g in groups:
        rs = [r for r in rows if r["group"] == g and "slope_p90_deg" in r]
        if rs:
            ax.plot([r["slope_p90_deg"] for r in rs], [r["fell"] for r in rs], "-o", label=g)
    ax.axhline(0.5, color="grey", ls=":", label="half of the gaits")
    ax.set(xlabel=f"slope within {SLOPE_RADIUS_M:g} m of the start, 90th percentile (deg)",
           ylabel="share of gaits that fall", title="falls against slope", ylim=(-0.02, 1.02))
    ax.legend(fontsize=8)
    fig.suptitle(f"{result['gaits']} random tripod-like gaits, {result['episode_s']} s, {result['backend']}, "
                 f"{result['device']}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--backend", default="native", help="native (C MuJoCo) or mjx")
    p.add_argument("--impl", default="auto", help="mjx implementation: auto, jax or warp")
    p.add_argument("--gaits", type=int, default=128)
    p.add_argument("--episode", type=float, default=5.0, help="seconds")
    p.add_argument("--height-scale", type=float, default=terrain_config.ROCK_HEIGHT_SCALE,
                   help="metres per paper rock-height unit")
    p.add_argument("--rock-heights", default="0.2,0.5,0.8,1.0", help="paper units")
    p.add_argument("--boulder-heights", default="", help="paper units: wide, sparse rocks (the falling regime)")
    p.add_argument("--hill-amplitudes", default="0.4,0.8", help="metres")
    p.add_argument("--steep-half-sizes", default="",
                   help="metres: 3-octave hills of amplitude 1 m on fields of these half sizes (steeper as they shrink)")
    p.add_argument("--octaves", default="6,11")
    p.add_argument("--named", action="store_true", help="also every terrain under terrains/")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default=None, help="output path without extension")
    args = p.parse_args(argv)
    if args.gaits < 1 or not args.episode > 0:
        p.error("--gaits must be >= 1 and --episode > 0")
    dev = device_name()
    out = Path(args.out) if args.out else Path("runs/benchmarks") / (
        "terrain_difficulty-" + re.sub(r"[^A-Za-z0-9]+", "_", dev).strip("_"))
    out.parent.mkdir(parents=True, exist_ok=True)
    command = "python -m benchmarks.terrain_difficulty " + " ".join(argv if argv is not None else sys.argv[1:])
    settings = {"backend": args.backend, "impl": args.impl, "gaits": args.gaits, "episode_s": args.episode,
                "height_scale": args.height_scale, "seed": args.seed}
    result = {"device": dev, "cores": os.cpu_count(), "date": time.strftime("%Y-%m-%d %H:%M"),
              "command": command, **settings, "rows": []}
    old = out.with_suffix(".json")
    if old.is_file():
        prev = json.loads(old.read_text())
        if all(prev.get(k) == v for k, v in settings.items()):
            result["rows"] = prev["rows"]  # resume: keep the finished rows
    done = {(r["group"], r["label"]) for r in result["rows"]}
    X = np.asarray(hexapod.sample(jax.random.PRNGKey(args.seed), args.gaits, mode="tripod"))
    todo = [pt for pt in points(args) if (pt[0], pt[1]) not in done]
    for i, (group, label, x, cfg) in enumerate(todo):
        t = terrains.load(cfg) if isinstance(cfg, str) else terrains.from_config(cfg, name=label)
        row = {"group": group, "label": label, "x": x, **measure(t, X, args)}
        result["rows"].append(row)
        old.write_text(json.dumps(result, indent=2))
        out.with_suffix(".md").write_text(markdown(result))
        print(f"[{i + 1}/{len(todo)}] {label}: reach {row['success']:.3f}, fell {row['fell']:.3f}, "
              f"stuck {row['stuck']:.3f}, reversed {row['reversed']:.3f}, body contact "
              f"{row['body_contact']:.3f} ({row['steps_per_s']:,.0f} steps/s)", flush=True)
    plot(result, out.with_suffix(".png"))
    print(markdown(result))
    print(f"wrote {out}.json, .md, .png")
    return result


if __name__ == "__main__":
    main()
