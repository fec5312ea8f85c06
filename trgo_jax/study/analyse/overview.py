"""The opening sections of a run folder's report: where, when and with which code its cells
were computed and what the study is, the files left out, the units that failed, the source runs
and their cost, and the sustained simulation throughput of its sweep processes.
"""

from __future__ import annotations

import datetime as _dt
import json
from collections.abc import Sequence
from pathlib import Path

from trgo_jax.study.analyse.results import final_stats
from trgo_jax.study.analyse.tables import ALGORITHM_LABEL, fmt_num, md_table
from trgo_jax.study.core import throughput
from trgo_jax.study.core.cell import Cell
from trgo_jax.study.core.provenance import computed_on, host_description, provenance


def opening(root: Path, cfg, cells: Sequence[Cell], *, sources: Sequence[Cell], penalty: float,
            skipped: Sequence = (), sources_text: str = "") -> list[str]:
    """The report's lines before its analysis: title, provenance and protocol, then the files
    left out (``skipped``: (name, why)), the failed units (``checkpoints/*.error.txt``) and the
    source runs, each where there are any."""
    root = Path(root)
    expected = len(cfg.targets) * len(cfg.algorithms) * len(cfg.strategies) * len(cfg.seeds)
    every = list(cells) + list(sources)
    lines = [f"# Sweep report: {cfg.name}", ""]
    if cfg.description:
        lines += [cfg.description.strip(), ""]
    backends = sorted({(c.backend or "?") + ("" if c.impl == "jax" else f" ({c.impl})") for c in every})
    codes = sorted({v for c in every for v in provenance(c, "code")})
    lines += [
        f"- written {_dt.datetime.now(_dt.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')} on {host_description()}, "
        f"from the files in `{root.name}/`",
        f"- {len(cells)} of {expected} target cells finished, {len(sources)} source runs",
        f"- computed on: {computed_on(every)}; simulation backend: {', '.join(backends)}",
        f"- code: {', '.join(codes)}" + (" (**mixed: cells were computed by different code versions**)"
                                         if len(codes) > 1 else ""),
        f"- source: {cfg.source.terrain}, population {cfg.source.pop_size}, {cfg.source.generations} generations, "
        f"POP_S = best {cfg.source.pop_s} (algorithm: {cfg.source.algorithm})",
        f"- targets: {', '.join(cfg.targets)} × {', '.join(cfg.algorithms)} × {', '.join(cfg.strategies)}; "
        f"population {cfg.pop_size}, {cfg.generations} generations; seeds {list(cfg.seeds)}",
        f"- simulation: {json.dumps(cfg.simulation)}; transfer: {json.dumps(cfg.transfer)}",
        f"- benchmark generation: {cfg.benchmark_generation}; hypervolume reference (f1, f2): "
        f"{json.dumps(cfg.hv_ref)}",
        "",
    ]
    if skipped:
        lines += ["## Files left out", "", "These files fail verification (trgo_jax.study.core.integrity) and are "
                  "not in this report; a sweep on this folder moves them into `quarantine/` and recomputes them:", ""]
        lines += [f"- `{name}` {why}" for name, why in skipped] + [""]
    errors = sorted((root / "checkpoints").glob("*.error.txt"))
    if errors:
        lines += ["## Failed units", "", "These units raised an error (a rerun retries them):", ""]
        for e in errors:
            last = e.read_text().strip().splitlines()[-1] if e.stat().st_size else "?"
            lines.append(f"- `{e.name[:-len('.error.txt')]}`: {last} (`checkpoints/{e.name}`)")
        lines.append("")
    if sources:
        lines += ["## Source runs", ""]
        srows = []
        for s in sorted(sources, key=lambda c: (c.algorithm, c.seed)):
            st = final_stats(s, penalty)
            srows.append([ALGORITHM_LABEL.get(s.algorithm, s.algorithm), str(s.seed), fmt_num(st["evals"], "int"),
                          fmt_num(st["wall_s"], "s"), fmt_num(st["f1_mean"], "g"), fmt_num(st["f2_mean"], "g"),
                          fmt_num(st["hv"], "hv"), f"{st['success_rate']:.2f}", fmt_num(st["best_wv"], "g")])
        lines += [md_table(["algorithm", "seed", "evaluations", "wall s", "mean f1", "mean f2 (St)",
                             "hypervolume", "success", "best Wv"], srows), ""]
        if sources_text:
            lines += [sources_text, ""]
    return lines


def totals(records: list[dict]) -> list[dict]:
    """Per (machine, backend, impl): wall time, gaits, steps and sustained steps/s over all its
    sweep processes; ``compile_s`` the pools' compile time (None where no record has pool phases:
    the native path does not count it)."""
    by: dict[tuple, dict] = {}
    for r in records:
        k = (r["machine"], r["backend"], r.get("impl", "jax"))
        t = by.setdefault(k, {"machine": k[0], "backend": k[1], "impl": k[2], "processes": 0, "wall_s": 0.0,
                              "gaits": 0, "steps": 0, "compile_s": None})
        t["processes"] += 1
        t["wall_s"] += r["wall_s"]
        t["gaits"] += r["gaits"]
        t["steps"] += r["steps"]
        if r.get("phases"):  # the batched path counts compilation; the others do not
            t["compile_s"] = (t["compile_s"] or 0.0) + sum(p.get("compile_s", 0.0) for p in r["phases"])
    for t in by.values():
        t["steps_per_s"] = t["steps"] / t["wall_s"] if t["wall_s"] > 0 else 0.0
    return list(by.values())


def throughput_section(root: Path) -> list[str]:
    """The report's throughput section (empty without records)."""
    recs = throughput.load(root)
    if not recs:
        return []
    rows = [[t["machine"], t["backend"] + (f" ({t['impl']})" if t["backend"] == "mjx" else ""),
             str(t["processes"]), fmt_num(t["wall_s"], "s"), "–" if t["compile_s"] is None else fmt_num(t["compile_s"], "s"), f"{t['gaits']:,}",
             f"{t['steps']:,}", f"{t['steps_per_s']:,.0f}"] for t in totals(recs)]
    return ["## Throughput", "",
            md_table(["machine", "backend", "sweep processes", "wall s", "of which compiling s", "gaits simulated",
                      "physics steps", "sustained steps/s"], rows), "",
            "Sustained: every physics step the sweep processes simulated (source runs, initial populations, "
            "generations) over their whole wall time, compilation and host-side work included "
            f"(`{throughput.FOLDER}/`, one record per process; a stopped and resumed study adds one per process). "
            "Compare with a saturated `benchmarks.throughput` run on the same card.", ""]
