"""How much of the physics' speed a CPU sweep keeps: its sustained rate against ``native``'s
saturated rate, measured in the same run.

    python -m benchmarks.sweep_rate --config paper_cpu --targets E1 --seeds 0

The sweep is CONFIG restricted to ``--targets`` and ``--seeds``, with every algorithm and strategy
and every size of the config unchanged; it runs twice, each time in a fresh folder and a child
process as ``python -m experiments.sweep`` would: first with an empty persistent XLA cache
(trgo_jax.study.run.xla_cache; a first run on a machine), then with the cache the first run
filled (a resumed or chunked study, or the next one). Its sustained rate is what the sweep's
throughput record says (trgo_jax.study.core.throughput: physics steps over the wall time from its
first unit to its last, compilation, Tr-GIGP and every wait included); its phases' simulating
seconds split that wall time into physics and the rest.

The saturated rate is ``native``'s steps/s on the same terrains, episode length and solver at
batch ``--batch``, the median of ``--repeat`` calls (the best is recorded too): on random gaits
(benchmarks.throughput), measured before, between and after the sweeps, since a shared machine's
rate can drift by a fifth within minutes; each sweep is compared with the mean of the
measurements on either side of it. And once on the gaits the sweep evolved (its target cells' final
populations), whose walking bodies touch the terrain more than random gaits do. The shares are
the sustained rates over these. Steps per CPU-second of the sweep's process (its rusage) are
given too: a share per CPU-second below the wall-clock share says other work on the machine took
cores from the sweep, one above it says the sweep left cores idle.

Writes OUT.json and OUT.md (default ``runs/benchmarks/sweep_rate-<device>``).
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import jax
import numpy as np
import yaml

from benchmarks._out import Results, out_path
from benchmarks.machine import device_name
from benchmarks.throughput import time_backend
from trgo_jax import terrains
from trgo_jax.study.core import config as config_mod
from trgo_jax.study.core import throughput


def saturated(targets: list[str], episode_s: float, batch: int, repeat: int) -> dict:
    """``native``'s steps/s (and steps per CPU-second) on each terrain, and their mean: the best
    and the median of ``repeat`` calls."""
    rows = {t: time_backend("native", terrains.load(t), batch, episode_s, (100, 50), repeat, jax.random.PRNGKey(0))
            for t in targets}
    keys = ("steps_per_s", "median_steps_per_s", "steps_per_cpu_s")
    return {"per_terrain": {t: {k: r[k] for k in keys} for t, r in rows.items()},
            **{k: float(np.mean([r[k] for r in rows.values()])) for k in keys}}


def sweep_config(name: str, targets: list[str]) -> dict:
    """CONFIG's raw fields with only ``targets`` (each must be one of the config's)."""
    cfg = config_mod.load(name, check_modules=False)
    unknown = [t for t in targets if t not in cfg.targets]
    if unknown:
        sys.exit(f"error: --targets {','.join(unknown)}: not targets of {name} (allowed: {', '.join(cfg.targets)})")
    return {**config_mod.read(name), "targets": targets}


def evolved_saturated(run: Path, targets: list[str], episode_s: float, batch: int, repeat: int) -> dict:
    """``native``'s median steps/s on ``batch`` of the final populations' gaits of the sweep in
    ``run`` (its target cells' ``X``), on each terrain, and their mean."""
    from trgo_jax.sim import make_evaluator

    rates = {}
    for t in targets:
        X = np.concatenate([np.load(p)["X"] for p in sorted((run / "cells").glob(f"{t}__*.npz"))])
        X = X[np.random.default_rng(0).permutation(len(X))[:batch]]
        ev = make_evaluator(terrains.load(t), backend="native", episode_s=episode_s, solver_iterations=100,
                            ls_iterations=50)
        ev(X)
        median = float(np.median([_timed(ev, X) for _ in range(repeat)]))
        rates[t] = {"gaits": len(X), "steps_per_s": len(X) * ev.steps_per_episode / median}
    return {"per_terrain": rates, "steps_per_s": float(np.mean([r["steps_per_s"] for r in rates.values()]))}


def _timed(ev, X) -> float:
    t0 = time.perf_counter()
    ev(X)
    return time.perf_counter() - t0


def run_sweep(raw: dict, seeds: str, folder: Path, cache: Path) -> dict:
    """Run the sweep of ``raw`` (seeds ``seeds``) into ``folder``/run in a child process whose
    persistent XLA cache is ``cache``: its throughput record, the child's wall and CPU seconds."""
    folder.mkdir(parents=True, exist_ok=True)
    cfg_file = folder / "config_in.yaml"
    cfg_file.write_text(yaml.safe_dump(raw, sort_keys=False))
    cmd = [sys.executable, "-m", "experiments.sweep", "--config", str(cfg_file), "--out", str(folder / "run"),
           "--seeds", seeds, "--no-progress"]
    env = dict(os.environ, JAX_COMPILATION_CACHE_DIR=str(cache))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if out.returncode != 0:
        sys.exit(f"error: the sweep failed (status {out.returncode}):\n{out.stderr[-3000:]}")
    recs = throughput.load(folder / "run")
    if len(recs) != 1:
        sys.exit(f"error: expected one throughput record in {folder / 'run'}, found {len(recs)}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    rec = recs[0]
    sim_s = sum(p["sim_s"] for p in rec.get("phases", []))  # inside the pool's rollouts
    return {"units": rec["units"], "gaits": rec["gaits"], "steps": rec["steps"], "wall_s": rec["wall_s"],
            "sim_s": sim_s, "sim_steps_per_s": rec["steps"] / sim_s if sim_s > 0 else None,
            "steps_per_s": rec["steps_per_s"], "process_wall_s": wall, "process_cpu_s": cpu,
            "steps_per_cpu_s": rec["steps"] / cpu, "log_tail": out.stderr.strip().splitlines()[-4:]}


def compare_cells(run: Path, published: Path) -> dict:
    """Whether the sweep in ``run`` computed the cells of the published folder ``published``
    (trgo publish) with the same numbers: each of its target cells against the published cell
    of the same name, on every history column the published cell has but the wall time, on the
    initial population's evaluations and on the final population's objectives and outcomes,
    exactly."""
    from trgo_jax.study.core import integrity

    same, differ, missing, codes = [], [], [], set()
    for path in sorted((run / "cells").glob("*.json")):
        theirs = published / "cells" / f"{path.name}.gz"
        if not theirs.exists():
            missing.append(path.stem)
            continue
        a, b = integrity.read_json(path), integrity.read_json(theirs)
        cols = [k for k in b["history"] if k != "wall_s"]  # a newer sweep may record more columns
        keep = lambda c: ([c["history"].get(k) for k in cols], c["final"], c["init_evals"])
        (same if keep(a) == keep(b) else differ).append(path.stem)
        codes.add(b["code"])
    return {"published": str(published), "identical": len(same), "differing": differ, "not_published": missing,
            "published_code": sorted(codes)}


def markdown(r: dict) -> str:
    lines = [f"# Sweep rate against native's saturated rate ({r['device']})", "",
             f"`{r['command']}` (code `{r['code']}`, {r['date']}, {r['cores']} cores, load average "
             f"{r['load_before']:.2f} before, {r.get('load_after', float('nan')):.2f} after)", "",
             f"Sweep: {r['config']} on {', '.join(r['targets'])}, seeds {r['seeds']}. Each sweep's share is "
             f"its sustained rate over the mean of the median saturated rates measured right before and right "
             f"after it (batch {r['batch']}, {r['repeat']} calls each).", "",
             "| | steps/s (median; best) | steps per CPU-second | share of random gaits' saturated rate | share "
             "of the evolved gaits' saturated rate |", "| --- | ---: | ---: | ---: | ---: |"]
    for when in ("before", "between", "after"):
        sat = r.get(f"saturated_{when}")
        if sat:
            lines.append(f"| native saturated, random gaits, {when} the sweeps | {sat['median_steps_per_s']:,.0f}; "
                         f"{sat['steps_per_s']:,.0f} | {sat['steps_per_cpu_s']:,.0f} | | |")
    if "saturated_evolved" in r:
        lines.append(f"| native saturated, the sweep's evolved gaits | {r['saturated_evolved']['steps_per_s']:,.0f} "
                     "| | | |")
    for name in ("cold", "warm"):
        s = r.get(f"sweep_{name}")
        if s and "share" in s:
            lines.append(f"| sweep sustained, {name} XLA cache ({s['wall_s']:.0f} s, {s['process_cpu_s']:.0f} "
                         f"CPU-s) | {s['steps_per_s']:,.0f} | {s['steps_per_cpu_s']:,.0f} | **{s['share']:.2f}** "
                         f"({s['share_cpu']:.2f} per CPU-s) | {s['share_evolved']:.2f} |")
    s = r.get("sweep_cold")
    if s:
        lines += ["", f"Each sweep: {s['units']} units, {s['gaits']:,} gaits, {s['steps']:,} physics steps."]
    for name in ("cold", "warm"):
        s = r.get(f"sweep_{name}")
        if s and s.get("sim_steps_per_s"):
            lines.append(f"The {name}-cache sweep simulated for {s['sim_s']:.0f} s of its {s['wall_s']:.0f} s "
                         f"({s['sim_s'] / s['wall_s']:.0%}), at {s['sim_steps_per_s']:,.0f} steps/s inside its "
                         "rollouts; the rest is compilation, the algorithms, Tr-GIGP and the files.")
    c = r.get("compared")
    if c:
        n = c["identical"] + len(c["differing"])
        lines += ["", f"Against the published `{c['published']}` (code {', '.join(c['published_code'])}): "
                      f"{c['identical']} of {n} target cells of the empty-cache sweep have the same history (every "
                      "published column but the wall time) and final population, number for number"
                  + (f"; differing: {', '.join(c['differing'])}" if c["differing"] else "") + "."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> dict:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", default="paper_cpu", help="a built-in config name or a file (default paper_cpu)")
    p.add_argument("--targets", default="E1", help="comma-separated targets of the config (default E1)")
    p.add_argument("--seeds", default="0", help="comma-separated seeds of the config (default 0)")
    p.add_argument("--batch", type=int, default=256, help="gaits per call of the saturated benchmark")
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--compare", default=None, metavar="FOLDER",
                   help="a published folder of the same config (trgo publish): check that the sweep computes its "
                        "cells with the same numbers")
    p.add_argument("--out", default=None, help="results path without suffix (default runs/benchmarks/sweep_rate-<device>)")
    args = p.parse_args(argv)
    targets = [t.strip() for t in args.targets.split(",") if t.strip()]
    if args.compare is not None and not (Path(args.compare) / "cells").is_dir():
        sys.exit(f"error: --compare {args.compare}: not a published folder (it has no cells/)")
    raw = sweep_config(args.config, targets)
    episode_s = float((raw.get("simulation") or {}).get("episode_s", 5.0))
    if (raw.get("backend") or "auto") not in ("native", "auto"):
        sys.exit(f"error: config field 'backend' is {raw['backend']!r}: this benchmark measures the native backend")
    from trgo_jax.study.core.provenance import code_version

    record = {"device": device_name(), "cores": os.cpu_count(), "repeat": args.repeat, "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
              "code": code_version(),
              "command": "python -m benchmarks.sweep_rate " + " ".join(argv if argv is not None else sys.argv[1:]),
              "config": args.config, "targets": targets, "seeds": args.seeds, "batch": args.batch,
              "episode_s": episode_s, "load_before": os.getloadavg()[0]}
    res = Results(out_path(args.out, "sweep_rate-" + record["device"].replace(" ", "_")), record, markdown)
    record["saturated_before"] = saturated(targets, episode_s, args.batch, args.repeat)
    res.save()
    print(f"saturated before: {record['saturated_before']['median_steps_per_s']:,.0f} steps/s", flush=True)
    with tempfile.TemporaryDirectory(prefix="sweep_rate-") as tmp:
        cache = Path(tmp) / "xla-cache"
        for name, after in (("cold", "between"), ("warm", "after")):
            record[f"sweep_{name}"] = run_sweep(raw, args.seeds, Path(tmp) / name, cache)
            record[f"saturated_{after}"] = saturated(targets, episode_s, args.batch, args.repeat)
            res.save()
            print(f"sweep, {name} cache: {record[f'sweep_{name}']['steps_per_s']:,.0f} steps/s over "
                  f"{record[f'sweep_{name}']['wall_s']:.0f} s; saturated {after}: "
                  f"{record[f'saturated_{after}']['median_steps_per_s']:,.0f}", flush=True)
        if args.compare is not None:
            record["compared"] = compare_cells(Path(tmp) / "cold" / "run", Path(args.compare))
        record["saturated_evolved"] = evolved_saturated(Path(tmp) / "cold" / "run", targets, episode_s, args.batch,
                                                        args.repeat)
    record["load_after"] = os.getloadavg()[0]
    for name, around in (("cold", ("before", "between")), ("warm", ("between", "after"))):
        s, sat = record[f"sweep_{name}"], [record[f"saturated_{w}"] for w in around]
        rate = float(np.mean([x["median_steps_per_s"] for x in sat]))
        cpu = float(np.mean([x["steps_per_cpu_s"] for x in sat]))
        s.update(saturated_steps_per_s=rate, share=s["steps_per_s"] / rate, share_cpu=s["steps_per_cpu_s"] / cpu,
                 share_evolved=s["steps_per_s"] / record["saturated_evolved"]["steps_per_s"])
    res.done()
    return record


if __name__ == "__main__":
    main()
