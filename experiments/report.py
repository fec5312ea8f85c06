"""Summaries of a run folder: summary CSV, Table III analogue, rank-sum tests, plots, report.md.

Table III of the paper (time to reach Tr-GO's 10-generation performance), per target terrain
and algorithm, computed per seed and summarised over seeds:

- benchmark (per seed, per objective): Tr-GO's population mean of that objective after
  `benchmark_generation` generations (the blue line of the paper's Fig. 9);
- for each strategy: the first generation whose population mean is <= the benchmark, and the
  cumulative evaluations and wall time at that generation (initial-population cost included);
  infinity where the strategy never gets there within the run;
- speed-up = strategy's cost / Tr-GO's cost, per seed;
- summaries: median [25th, 75th percentile] over seeds (percentiles of values with infinities
  are infinite where they fall among the infinities);
- Mann-Whitney U (two-sided, scipy.stats.mannwhitneyu with its exact permutation null, which
  stays correct under ties) between Tr-GO's per-seed evaluations to the benchmark and each
  other strategy's, infinity ranked above every finite value.

Objective means include penalised (fallen or reversed) individuals at the penalty value, as a
population mean must; so a mean falls both by walking better and by falling less.
"""

from __future__ import annotations

import csv
import datetime as _dt
import io
import json
import math
import os
import platform
import sys
from pathlib import Path

import numpy as np

from experiments.config import terrain_name
from trgo_jax.study import integrity, tables

OBJECTIVES = (("stability", "f2_mean", "St"), ("velocity", "f1_mean", "1/Wv"))
STRATEGY_LABEL = {"random": "Random", "platdata": "PlatData", "trgo": "Tr-GO"}
ALG_LABEL = {"nsga2": "NSGA-II", "rmmeda": "RM-MEDA", "mopso": "MOPSO"}


# --------------------------------------------------------------------------- loading

def load_cells(root: Path, phase: str = "target", skipped: list | None = None) -> list[dict]:
    """Finished cells of a run folder: info fields, history arrays, final X, F and metrics.

    A folder without any ``.npz`` (a committed results folder keeps only the ``.json``) is read
    from the JSON files, which hold the final population's objectives and the metrics the report
    needs (``final``; cells written before it was recorded cannot be read so). ``X`` is then
    None. Where ``.npz`` files exist, a JSON without one is a cell whose writing was cut off
    (the ``.npz`` comes last and marks it finished) and is left out.

    Every file read is verified first (trgo_jax.study.integrity); one that fails is left out,
    and (path relative to ``root``, why: "fails its checksum ...") is appended to ``skipped``."""
    root = Path(root)
    folder = root / ("source" if phase == "source" else "cells")
    skipped = [] if skipped is None else skipped

    def usable(path: Path) -> bool:
        problem = integrity.verify(path, record=False)
        if problem is not None:
            skipped.append((str(path.relative_to(root)), problem))
        return problem is None

    cells = {}
    npz = sorted(folder.glob("*.npz"))
    for path in npz:
        if not usable(path):
            continue
        with np.load(path) as z:
            c = json.loads(str(z["info"]))
            c["history"] = {k[5:]: z[k] for k in z.files if k.startswith("hist_") and k != "hist_F"}
            c["X"], c["F"] = z["X"], z["F"]
            c["pop"] = {k[4:]: z[k] for k in z.files if k.startswith("pop_") and not k.startswith("pop_s_")}
        cells[path.stem] = c
    old = []
    json_only = [] if npz else sorted(folder.glob("*.json"))
    for path in json_only:
        if not usable(path):
            continue
        c = json.loads(path.read_text())
        final = c.pop("final", None)
        if final is None:  # a JSON summary from before `final` was written: not enough for a report
            old.append(path.name)
            continue
        c["history"] = {k: np.asarray(v) for k, v in c["history"].items()}
        c["X"] = None
        c["F"], c["pop"] = final_from_json(final)
        cells[path.stem] = c
    if old:
        raise ValueError(f"{len(old)} result(s) in {folder} ({old[0]}, ...) have neither their .npz nor the final "
                         "population in their JSON (written before the JSON kept it): the report cannot be "
                         "rebuilt from them, and the one there is kept")
    return [cells[k] for k in sorted(cells)]


# the final population's per-individual metrics a cell's JSON keeps for the report (load_cells)
FINAL_METRICS = ("fell", "reversed", "wv")


def final_to_json(F: np.ndarray, pop: dict[str, np.ndarray]) -> dict:
    """A cell's final ``F`` and metrics as JSON values that read back to the same arrays:
    each float as the shortest text of its own precision (float32 or float64), flags as 0/1."""
    def values(a):
        a = np.asarray(a)
        if a.dtype == bool:
            return a.astype(int).tolist()
        return np.vectorize(lambda x: float(str(x)), otypes=[float])(a).tolist() if a.size else []
    arrays = {"F": np.asarray(F), **{k: np.asarray(v) for k, v in pop.items()}}
    return {**{k: values(a) for k, a in arrays.items()}, "dtype": {k: str(a.dtype) for k, a in arrays.items()}}


def final_from_json(final: dict) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(F, metrics) from :func:`final_to_json`'s output."""
    arrays = {k: np.asarray(v, dtype=final["dtype"][k]) for k, v in final.items() if k != "dtype"}
    return arrays.pop("F").reshape(-1, 2), arrays


def _groups(cells: list[dict]) -> dict[tuple[str, str], dict[str, dict[int, dict]]]:
    """(terrain, algorithm) -> strategy -> seed -> cell."""
    out: dict = {}
    for c in cells:
        out.setdefault((c["terrain"], c["algorithm"]), {}).setdefault(c["strategy"], {})[c["seed"]] = c
    return out


# --------------------------------------------------------------------------- statistics

def quantile(values, q: float) -> float:
    """Linear-interpolation quantile that treats +inf as a value (no NaN from inf - inf)."""
    x = np.sort(np.asarray(values, dtype=np.float64))
    if x.size == 0:
        return math.nan
    pos = q * (x.size - 1)
    lo, hi = int(math.floor(pos)), int(math.ceil(pos))
    frac = pos - lo
    if math.isinf(x[hi]):
        return math.inf if (frac > 0 or math.isinf(x[lo])) else float(x[lo])
    return float(x[lo] + frac * (x[hi] - x[lo]))


def summarise(values) -> tuple[float, float, float]:
    """(median, 25th, 75th percentile)."""
    return quantile(values, 0.5), quantile(values, 0.25), quantile(values, 0.75)


def first_reach(history: dict, key: str, benchmark: float) -> tuple[float, float, float]:
    """(generation, evaluations, wall seconds) of the first generation with mean <= benchmark."""
    vals = np.asarray(history[key])
    hit = np.flatnonzero(vals <= benchmark)
    if hit.size == 0:
        return math.inf, math.inf, math.inf
    g = int(hit[0])
    return float(history["gen"][g]), float(history["evals"][g]), float(history["wall_s"][g])


def rank_sum(a, b) -> float:
    """Two-sided Mann-Whitney U p-value; +inf ranks above every finite value. NaN if n < 2."""
    from scipy.stats import PermutationMethod, mannwhitneyu

    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    if a.size < 2 or b.size < 2:
        return math.nan
    finite = np.concatenate([a[np.isfinite(a)], b[np.isfinite(b)]])
    big = (np.max(np.abs(finite)) * 2 + 1) if finite.size else 1.0
    a, b = np.where(np.isfinite(a), a, big), np.where(np.isfinite(b), b, big)
    if np.all(a == a[0]) and np.all(b == a[0]):
        return 1.0
    # permutation null: exact for small samples (all C(n+m, n) splits when fewer than 9999)
    # and correct with ties, which "never reached" produces; seeded when it has to resample
    method = PermutationMethod(n_resamples=9999, random_state=0)
    return float(mannwhitneyu(a, b, alternative="two-sided", method=method).pvalue)


def table3(cells: list[dict], benchmark_generation: int) -> list[dict]:
    """Rows of the Table III analogue, one per (terrain, algorithm, strategy, objective).

    Each row holds per-seed lists `gens`, `evals`, `wall_s`, `speedup_evals`, `speedup_wall`,
    `speedup_gens` (generations alone: what the initial population costs is not counted; seeds
    that have a Tr-GO cell only), the benchmark values and the rank-sum p-values against Tr-GO's
    evaluations (`p_value`) and generations (`p_value_gens`). Tr-GO reaches its own benchmark
    by the benchmark generation at the latest, by construction, as in the paper's Table III.
    """
    rows = []
    for (terrain, alg), by_strategy in sorted(_groups(cells).items()):
        trgo = by_strategy.get("trgo", {})
        for obj, key, _ in OBJECTIVES:
            per = {}
            for strategy, seeds in by_strategy.items():
                r = {"gens": [], "evals": [], "wall_s": [], "seeds": [], "benchmark": []}
                for seed in sorted(seeds):
                    if seed not in trgo:
                        continue
                    th = trgo[seed]["history"]
                    g = min(benchmark_generation, len(th[key]) - 1)
                    bench = float(th[key][g])
                    gen, ev, wall = first_reach(seeds[seed]["history"], key, bench)
                    r["gens"].append(gen)
                    r["evals"].append(ev)
                    r["wall_s"].append(wall)
                    r["seeds"].append(seed)
                    r["benchmark"].append(bench)
                per[strategy] = r
            for strategy, r in per.items():
                base = per.get("trgo")
                sp_e, sp_w, sp_g = [], [], []
                if base is not None:
                    bmap = dict(zip(base["seeds"], zip(base["evals"], base["wall_s"], base["gens"])))
                    for seed, ev, wall, gen in zip(r["seeds"], r["evals"], r["wall_s"], r["gens"]):
                        be, bw, bg = bmap[seed]
                        sp_e.append(ev / be if be > 0 else math.inf)
                        sp_w.append(wall / bw if bw > 0 else math.inf)
                        # Tr-GO's initial population may meet the benchmark already (generation 0)
                        sp_g.append(gen / bg if bg > 0 else (1.0 if gen == 0 else math.inf))
                vs = base is not None and strategy != "trgo"
                p = rank_sum(base["evals"], r["evals"]) if vs else math.nan
                p_g = rank_sum(base["gens"], r["gens"]) if vs else math.nan
                rows.append(dict(terrain=terrain, algorithm=alg, strategy=strategy, objective=obj,
                                 speedup_evals=sp_e, speedup_wall=sp_w, speedup_gens=sp_g, p_value=p,
                                 p_value_gens=p_g, **r))
    return rows


def value_at_evals(history: dict, key: str, budget: float) -> float:
    """history[key] at the last generation whose cumulative evaluations are <= budget (NaN if
    even the initial population cost more)."""
    ok = np.flatnonzero(np.asarray(history["evals"]) <= budget)
    return float(np.asarray(history[key])[ok[-1]]) if ok.size else math.nan


def final_stats(cell: dict, penalty: float | None = None) -> dict:
    """Last-generation numbers of one cell."""
    h = cell["history"]
    F = np.asarray(cell["F"], np.float64)
    ok = ~(np.asarray(cell["pop"]["fell"], bool) | np.asarray(cell["pop"]["reversed"], bool))
    if penalty is not None:
        ok &= F[:, 0] < penalty
    wv = np.asarray(cell["pop"]["wv"], np.float64)
    return {
        "generations": int(h["gen"][-1]),
        "evals": int(h["evals"][-1]),
        "wall_s": float(h["wall_s"][-1]),
        "init_evals": int(cell["init_evals"]),
        "init_wall_s": float(cell["init_wall_s"]),
        "f1_mean": float(h["f1_mean"][-1]),
        "f2_mean": float(h["f2_mean"][-1]),
        "hv": float(h["hv"][-1]),
        "success_rate": float(h["success_rate"][-1]),
        "walking_fraction": float(ok.mean()),
        "f1_mean_walking": float(F[ok, 0].mean()) if ok.any() else math.nan,
        "f2_mean_walking": float(F[ok, 1].mean()) if ok.any() else math.nan,
        "best_wv": float(np.nanmax(wv)) if np.isfinite(wv).any() else math.nan,
    }


# --------------------------------------------------------------------------- formatting

def _num(v: float, kind: str) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "n/a"
    if math.isinf(v):
        return "∞"
    if kind == "int":
        return f"{v:,.0f}"
    if kind == "s":
        return f"{v:.1f}" if v < 1000 else f"{v:,.0f}"
    if kind == "x":
        return f"{v:.2f}×"
    if kind == "hv":  # areas of order f1_ref * f2_ref: differences show in the first decimal
        return f"{v:.2f}"
    return f"{v:.3g}"


def _mid(values, kind: str) -> str:
    if not values:
        return "n/a"
    m, lo, hi = summarise(values)
    if len(values) == 1:
        return _num(m, kind)
    return f"{_num(m, kind)} [{_num(lo, kind)}, {_num(hi, kind)}]"


def _md_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


# --------------------------------------------------------------------------- outputs

SUMMARY_FIELDS = ("terrain", "algorithm", "strategy", "seed", "generations", "evals", "wall_s",
                  "init_evals", "init_wall_s", "f1_mean", "f2_mean", "hv", "success_rate",
                  "walking_fraction", "f1_mean_walking", "f2_mean_walking", "best_wv",
                  "benchmark_f2", "gens_to_f2", "evals_to_f2", "wall_to_f2",
                  "benchmark_f1", "gens_to_f1", "evals_to_f1", "wall_to_f1")


def write_summary_csv(path: Path, cells: list[dict], rows: list[dict], penalty: float | None) -> None:
    reach = {}
    for r in rows:
        short = "f2" if r["objective"] == "stability" else "f1"
        for i, seed in enumerate(r["seeds"]):
            reach.setdefault((r["terrain"], r["algorithm"], r["strategy"], seed), {}).update({
                f"benchmark_{short}": r["benchmark"][i], f"gens_to_{short}": r["gens"][i],
                f"evals_to_{short}": r["evals"][i], f"wall_to_{short}": r["wall_s"][i]})
    f = io.StringIO(newline="")
    w = csv.DictWriter(f, fieldnames=SUMMARY_FIELDS)
    w.writeheader()
    for c in sorted(cells, key=lambda c: (c["terrain"], c["algorithm"], c["strategy"], c["seed"])):
        row = {"terrain": c["terrain"], "algorithm": c["algorithm"], "strategy": c["strategy"],
               "seed": c["seed"], **final_stats(c, penalty)}
        row.update(reach.get((c["terrain"], c["algorithm"], c["strategy"], c["seed"]), {}))
        w.writerow({k: row.get(k, "") for k in SUMMARY_FIELDS})
    integrity.write_text(path, f.getvalue(), record=False)  # atomic: shards may write it at once


def _machine() -> str:
    from benchmarks.machine import cpu_model

    cpu = cpu_model()
    try:
        import jax

        dev = ", ".join(sorted({d.device_kind for d in jax.devices()}))
    except Exception:  # noqa: BLE001 - informational only
        dev = "?"
    return f"{cpu}, {os.cpu_count()} logical cores; JAX devices: {dev}; Python {platform.python_version()}"


def provenance(result: dict, field: str) -> list[str]:
    """The `field` ("machine" or "code") of every part of a result: one per segment of
    generations (a unit resumed on another machine or by other code has several), else the
    result's own; "not recorded" where a part did not record it."""
    segments = result.get("segments")
    values = [seg.get(field) for seg in segments] if segments else [result.get(field)]
    return sorted({v if v else "not recorded" for v in values})


def _computed_on(results: list[dict]) -> str:
    """The machines the results name, each with its count of cells and source runs; a result
    whose generations ran on several machines counts under all of them, joined by ' + '."""
    counts: dict[str, int] = {}
    for r in results:
        m = " + ".join(provenance(r, "machine"))
        counts[m] = counts.get(m, 0) + 1
    return "; ".join(f"{m} ({n})" for m, n in sorted(counts.items())) or "nothing yet"


def _order(names, preferred):
    return [n for n in preferred if n in names] + sorted(n for n in names if n not in preferred)


def beside_the_paper(cells: list[dict], rows: list[dict], penalty: float) -> list[str]:
    """Report lines setting the paper's Table III (E1) and Tables IV-V (the failure terrains,
    NSGA-II) beside this run's numbers, for the terrains and algorithms the run has."""
    from experiments import paper_tables as pt

    lines: list[str] = []
    index = {(r["terrain"], r["algorithm"], r["strategy"], r["objective"]): r for r in rows}
    e1 = pt.TABLE_III_TERRAIN
    algs = _order({a for (t, a, _, _) in index if t == e1}, list(ALG_LABEL))
    body = []
    for a in algs:
        if ("stability", a) not in pt.TABLE_III:
            continue
        for obj, _, sym in OBJECTIVES:
            for base in ("random", "platdata"):
                r = index.get((e1, a, base, obj))
                if r is None:
                    continue
                body.append([f"{ALG_LABEL.get(a, a)} {obj}, vs {STRATEGY_LABEL[base]}",
                             pt.paper_speedup(obj, a, base), _mid(r["speedup_evals"], "x"),
                             _mid(r["speedup_gens"], "x")])
    if body:
        lines += [f"### Table III on {e1}: speed-up of Tr-GO", "",
                  _md_table(["", "paper (hours in Webots: other / Tr-GO)", "ours, evaluations",
                             "ours, generations (initial population not charged)"], body), "",
                  "Ours: the other strategy's cost to reach Tr-GO's benchmark over Tr-GO's, median "
                  "[25th, 75th percentile] over seeds (> 1: Tr-GO is faster).", ""]
    body = []
    a = pt.TABLES_IV_V_ALGORITHM
    terrains = _order({c["terrain"] for c in cells if c["algorithm"] == a and pt.family_of(c["terrain"])},
                      [t for fam in pt.TABLES_IV_V.values() for t in fam[0]])
    for t in terrains:
        family = pt.family_of(t)
        _, p_st, p_wv = pt.TABLES_IV_V[family]
        ours = {}
        for s in pt.STRATEGIES:
            st = [final_stats(c, penalty) for c in cells if (c["terrain"], c["algorithm"], c["strategy"]) == (t, a, s)]
            if not st:
                ours[s] = ("n/a", "n/a")
                continue
            walk = [x for x in st if x["walking_fraction"] > 0]
            ours[s] = tuple(_num(summarise([x[k] for x in walk])[0], "g") if walk else "-1"
                            for k in ("f2_mean_walking", "f1_mean_walking"))
        fmt = lambda vals: " / ".join("-1" if v == -1 else f"{v:g}" for v in vals)
        body.append([family, t, fmt(p_st), " / ".join(ours[s][0] for s in pt.STRATEGIES),
                     fmt(p_wv), " / ".join(ours[s][1] for s in pt.STRATEGIES)])
    if body:
        lines += [f"### Tables IV-V: {ALG_LABEL[a]}'s final populations on the failure terrains", "",
                  _md_table(["paper's terrain", "ours", "paper St: Random / PlatData / Tr-GO", "ours St",
                             "paper 1/Wv", "ours 1/Wv"], body), "",
                  "Means over the individuals that walk (neither fallen nor reversed) of the last "
                  "generation; ours: median over seeds; -1: no individual walks (in any seed). The "
                  "paper's St and 1/Wv are in Webots' units, so compare the pattern, not the values.", ""]
    return (["## Beside the paper", ""] + lines) if lines else []


def write_report(root: Path, cfg, cells: list[dict], sources: list[dict], rows: list[dict],
                 plots: dict, skipped: list | None = None, study: dict | None = None) -> Path:
    root = Path(root)
    expected = len(cfg.targets) * len(cfg.algorithms) * len(cfg.strategies) * len(cfg.seeds)
    penalty = 100.0
    lines = [f"# Sweep report: {cfg.name}", ""]
    if cfg.description:
        lines += [cfg.description.strip(), ""]
    backends = sorted({c.get("backend", "?") + ("" if c.get("impl", "jax") == "jax" else f" ({c['impl']})")
                       for c in cells + sources})
    codes = sorted({v for c in cells + sources for v in provenance(c, "code")})
    lines += [
        f"- written {_dt.datetime.now(_dt.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')} from the files in "
        f"`{root.name}/` ({len(cells)} of {expected} target cells finished, {len(sources)} source runs)",
        f"- computed on: {_computed_on(cells + sources)}; simulation backend: {', '.join(backends)}",
        f"- report written on: {_machine()}",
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
        lines += ["## Files left out", "", "These files fail verification (trgo_jax.study.integrity) and are not in "
                  "this report; a sweep on this folder moves them into `quarantine/` and recomputes them:", ""]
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
        for s in sorted(sources, key=lambda c: (c["algorithm"], c["seed"])):
            st = final_stats(s, penalty)
            srows.append([ALG_LABEL.get(s["algorithm"], s["algorithm"]), str(s["seed"]), _num(st["evals"], "int"),
                          _num(st["wall_s"], "s"), _num(st["f1_mean"], "g"), _num(st["f2_mean"], "g"),
                          _num(st["hv"], "hv"), f"{st['success_rate']:.2f}", _num(st["best_wv"], "g")])
        lines += [_md_table(["algorithm", "seed", "evaluations", "wall s", "mean f1", "mean f2 (St)",
                             "hypervolume", "success", "best Wv"], srows), ""]

    lines += beside_the_paper(cells, rows, penalty)
    by_terrain: dict = {}
    for r in rows:
        by_terrain.setdefault(r["terrain"], []).append(r)
    for terrain in _order({c["terrain"] for c in cells}, [terrain_name(t) for t in cfg.targets]):
        trows = by_terrain.get(terrain, [])
        algs = _order({r["algorithm"] for r in trows} | {c["algorithm"] for c in cells if c["terrain"] == terrain},
                      list(cfg.algorithms))
        strategies = _order({c["strategy"] for c in cells if c["terrain"] == terrain}, list(cfg.strategies))
        cols = [(a, s) for a in algs for s in strategies]
        header = ["objective", "to reach the benchmark"] + [
            f"{ALG_LABEL.get(a, a)} {STRATEGY_LABEL.get(s, s)}" for a, s in cols]
        lines += [f"## {terrain}", "", f"### Table III analogue: cost to reach Tr-GO's generation-"
                  f"{cfg.benchmark_generation} mean objective", ""]
        if not trows:
            lines += ["(no Tr-GO cells finished for this terrain yet: no benchmark)", ""]
        else:
            index = {(r["algorithm"], r["strategy"], r["objective"]): r for r in trows}
            body = []
            for obj, _, sym in OBJECTIVES:
                for measure, kind, label in (("evals", "int", "evaluations"), ("gens", "int", "generations"),
                                             ("wall_s", "s", "wall time (s)")):
                    body.append([f"{obj} ({sym})", label] + [
                        _mid(index[(a, s, obj)][measure], kind) if (a, s, obj) in index else "n/a"
                        for a, s in cols])
            for obj, _, sym in OBJECTIVES:
                body.append([f"{obj} ({sym})", "benchmark value"] + [
                    _mid(index[(a, "trgo", obj)]["benchmark"], "g") if (a, "trgo", obj) in index and s == "trgo"
                    else "" for a, s in cols])
            lines += [_md_table(header, body), "",
                      "Median [25th, 75th percentile] over seeds; ∞: the strategy's population mean never "
                      "reached the benchmark. Evaluations and wall time include the initial population "
                      "(random samples, POP_S re-evaluation, Tr-GIGP's target samples and inner solver).", ""]
            sp_header = ["objective", "speed-up of Tr-GO"] + [
                f"{ALG_LABEL.get(a, a)} {STRATEGY_LABEL.get(s, s)}" for a, s in cols if s != "trgo"]
            sp_body = []
            for obj, _, sym in OBJECTIVES:
                for measure, label in (("speedup_evals", "evaluations ratio"), ("speedup_wall", "wall-time ratio"),
                                       ("speedup_gens", "generations ratio (initial population not charged)")):
                    sp_body.append([f"{obj} ({sym})", label] + [
                        _mid(index[(a, s, obj)][measure], "x") if (a, s, obj) in index else "n/a"
                        for a, s in cols if s != "trgo"])
            if len(sp_header) > 2:
                lines += ["Speed-up = the strategy's cost / Tr-GO's cost for the same seed (> 1: Tr-GO is "
                          "faster); the paired tests, effect sizes and the A/A placebo are in the tables "
                          "below.", "", _md_table(sp_header, sp_body), ""]

        lines += ["### Final populations (Tables IV-V analogue)", ""]
        fbody = []
        for a in algs:
            group = [c for c in cells if c["terrain"] == terrain and c["algorithm"] == a]
            budget = min(int(c["history"]["evals"][-1]) for c in group) if group else 0
            for s in strategies:
                cs = [c for c in group if c["strategy"] == s]
                if not cs:
                    continue
                st = [final_stats(c, penalty) for c in cs]
                for x, c in zip(st, cs):
                    x["hv_budget"] = value_at_evals(c["history"], "hv", budget)

                def col(k, kind):
                    return _mid([x[k] for x in st if not math.isnan(x[k])], kind)

                fbody.append([ALG_LABEL.get(a, a), STRATEGY_LABEL.get(s, s), str(len(cs)),
                              col("init_evals", "int"), col("evals", "int"), col("wall_s", "s"),
                              col("hv", "hv"), f"{col('hv_budget', 'hv')} @ {budget:,}",
                              col("success_rate", "g"), col("walking_fraction", "g"),
                              col("f2_mean_walking", "g") if any(x["walking_fraction"] > 0 for x in st) else "-1",
                              col("f1_mean_walking", "g") if any(x["walking_fraction"] > 0 for x in st) else "-1",
                              col("best_wv", "g")])
        lines += [_md_table(["algorithm", "strategy", "seeds", "initial-population evaluations",
                             "total evaluations", "total wall s", "hypervolume",
                             "hypervolume at equal evaluations", "success rate",
                             "walking fraction", "St (walking)", "1/Wv (walking)", "best Wv"], fbody), "",
                  "Last generation, median [IQR] over seeds; 'hypervolume at equal evaluations': at the "
                  "last generation within the smallest total budget of the algorithm's strategies (@ that "
                  "many evaluations). 'walking': neither fallen nor reversed; the "
                  "St and 1/Wv columns are means over walking individuals (the paper's Tables IV-V), -1 "
                  "where no individual walks.", ""]
        if study:
            lines += [tables.terrain_section(terrain, **study, plots=plots, level=3), ""]
        for a in algs:
            for kind, title in (("fronts", "final fronts (best 100 by non-dominated sorting; paper Figs. 5, 7, 8)"),
                                ("curves", "objective means and hypervolume against evaluations (paper Fig. 9)")):
                p = plots.get((terrain, a, kind))
                if p is not None:
                    lines += [f"![{ALG_LABEL.get(a, a)} {title}](plots/{p.name})", ""]
    path = root / "report.md"
    integrity.write_text(path, "\n".join(lines) + "\n", record=False)  # atomic: shards may write it at once
    return path


def make_plots(root: Path, cells: list[dict], benchmark_generation: int, penalty: float = 100.0) -> dict:
    from trgo_jax.viz import plots

    out = {}
    folder = Path(root) / "plots"
    folder.mkdir(parents=True, exist_ok=True)
    for (terrain, alg), by_strategy in sorted(_groups(cells).items()):
        by_strategy = {s: by_strategy[s] for s in _order(set(by_strategy), list(STRATEGY_LABEL))}
        fronts = {s: [seeds[k]["F"] for k in sorted(seeds)] for s, seeds in by_strategy.items()}
        p = folder / f"{terrain}__{alg}__fronts.png"
        plots.plot_fronts(p, fronts, title=f"{terrain}, {ALG_LABEL.get(alg, alg)}: final fronts",
                          best=100, penalty=penalty)
        out[(terrain, alg, "fronts")] = p
        curves = {s: [seeds[k]["history"] for k in sorted(seeds)] for s, seeds in by_strategy.items()}
        bench = None
        if "trgo" in by_strategy:
            hs = [c["history"] for c in by_strategy["trgo"].values()]
            g = min(benchmark_generation, len(hs[0]["f1_mean"]) - 1)
            bench = {"f1_mean": float(np.median([h["f1_mean"][g] for h in hs])),
                     "f2_mean": float(np.median([h["f2_mean"][g] for h in hs]))}
        p = folder / f"{terrain}__{alg}__curves.png"
        plots.plot_curves(p, curves, title=f"{terrain}, {ALG_LABEL.get(alg, alg)}", benchmark=bench)
        out[(terrain, alg, "curves")] = p
    return out


def write_all(root: Path, cfg) -> Path:
    """Rebuild summary.csv, plots/ and report.md from the finished cells of a run folder."""
    root = Path(root)
    skipped: list = []
    cells = load_cells(root, "target", skipped)
    sources = load_cells(root, "source", skipped)
    for name, why in skipped:
        print(f"report: left out {name}, which {why}", file=sys.stderr)
    rows = table3(cells, cfg.benchmark_generation)
    write_summary_csv(root / "summary.csv", cells, rows, 100.0)
    plots = make_plots(root, cells, cfg.benchmark_generation) if cells else {}
    study = None
    if cells:
        from trgo_jax.study import analysis
        from trgo_jax.viz.analysis_plots import write_analysis_plots

        bg = cfg.benchmark_generation
        study = dict(table3=analysis.paired_table3(cells, bg), table3_free=analysis.paired_table3(cells, bg, charged=False),
                     runtimes=analysis.fixed_target_runtimes(cells), curves=analysis.anytime_curves(cells, key="hv"),
                     quality=analysis.front_quality(cells, penalty=100.0))
        plots.update(write_analysis_plots(root / "plots", study["runtimes"], study["curves"]))
    return write_report(root, cfg, cells, sources, rows, plots, skipped, study)
