"""The report of a run folder: summary.csv, plots/ and report.md, rebuilt from its finished
cells (``trgo report RUN``, or ``trgo sweep --report-only``: both are :func:`rebuild`, and nothing
it imports imports JAX).

report.md gives where and with which code the cells were computed, the source runs and their
cost, the paper's tables beside this run's numbers (trgo_jax.study.analyse.paper), and per target terrain
the paired analysis against the reference (trgo_jax.study.analyse.sections: fixed targets first, Table
III both ways in three accountings, hypervolume at equal budgets, final populations), then the
per-strategy Table III analogue (trgo_jax.study.analyse.speedup) and final populations (Tables IV-V
analogue), and the plots.
"""

from __future__ import annotations

import argparse
import csv
import datetime as _dt
import io
import math
import sys
from pathlib import Path

import numpy as np

from trgo_jax.study.analyse import sections
from trgo_jax.study.analyse.overview import opening, throughput_section
from trgo_jax.study.analyse.paper import beside_the_paper
from trgo_jax.study.analyse.results import final_stats, groups, penalty_of, value_at_evals
from trgo_jax.study.analyse.speedup import OBJECTIVES, table3
from trgo_jax.study.analyse.tables import ALGORITHM_LABEL, STRATEGY_LABEL, fmt_mid, md_table, order
from trgo_jax.study.core import config as config_mod
from trgo_jax.study.core import integrity
from trgo_jax.study.core.cell import Cell, load_cells
from trgo_jax.study.core.runfolder import (RunFolder, check_writable, config_must_be_written, prepare_run_folder,
                                           recorded_config)
from trgo_jax.study.core.schema import ConfigError, terrain_name


# --------------------------------------------------------------------------- outputs

SUMMARY_FIELDS = ("terrain", "algorithm", "strategy", "seed", "generations", "evals", "wall_s",
                  "init_evals", "init_wall_s", "f1_mean", "f2_mean", "hv", "success_rate",
                  "walking_fraction", "f1_mean_walking", "f2_mean_walking", "best_wv",
                  "benchmark_f2", "gens_to_f2", "evals_to_f2", "wall_to_f2",
                  "benchmark_f1", "gens_to_f1", "evals_to_f1", "wall_to_f1")


def _walking_mean(key: str):
    """history, generation -> the walking-only mean of `key`'s objective there (NaN if not recorded)."""
    wk = key.replace("_mean", "_mean_walking")

    def value(h: dict, g: int) -> float:
        return float(h[wk][min(g, len(h[wk]) - 1)]) if wk in h else math.nan
    return value


def _penalised(h: dict, g: int) -> float:
    """history, generation -> the population's penalised share there (NaN if not recorded)."""
    w = h.get("walking_fraction")
    return 1.0 - float(w[min(g, len(w) - 1)]) if w is not None else math.nan


def write_summary_csv(path: Path, cells: list[Cell], rows: list[dict], *, penalty: float | None) -> None:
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
    for c in sorted(cells, key=lambda c: (c.terrain, c.algorithm, c.strategy, c.seed)):
        row = {"terrain": c.terrain, "algorithm": c.algorithm, "strategy": c.strategy,
               "seed": c.seed, **final_stats(c, penalty)}
        row.update(reach.get((c.terrain, c.algorithm, c.strategy, c.seed), {}))
        w.writerow({k: row.get(k, "") for k in SUMMARY_FIELDS})
    integrity.write_text(path, f.getvalue(), record=False)  # atomic: shards may write it at once



def write_report(root: Path, cfg, cells: list[Cell], *, sources: list[Cell], rows: list[dict],
                 plots: dict, skipped: list | None = None, study: dict | None = None) -> Path:
    root = Path(root)
    sources_text = sections.source_note(cells, sources, cfg.source_algorithm)
    penalty = penalty_of(cells + sources)
    lines = opening(root, cfg, cells, sources=sources, penalty=penalty, skipped=skipped or (),
                    sources_text=sources_text)
    lines += beside_the_paper(cells, rows, penalty)
    lines += throughput_section(root)
    by_terrain: dict = {}
    for r in rows:
        by_terrain.setdefault(r["terrain"], []).append(r)
    for terrain in order({c.terrain for c in cells}, [terrain_name(t) for t in cfg.targets]):
        trows = by_terrain.get(terrain, [])
        algs = order({r["algorithm"] for r in trows} | {c.algorithm for c in cells if c.terrain == terrain},
                      list(cfg.algorithms))
        strategies = order({c.strategy for c in cells if c.terrain == terrain}, list(cfg.strategies))
        cols = [(a, s) for a in algs for s in strategies]
        header = ["objective", "to reach the benchmark"] + [
            f"{ALGORITHM_LABEL.get(a, a)} {STRATEGY_LABEL.get(s, s)}" for a, s in cols]
        lines += [f"## {terrain}", ""]
        if study:
            lines += [sections.terrain_section(terrain, **study, plots=plots, level=3, sources_text=sources_text), ""]
        lines += [f"### Table III analogue: cost to reach Tr-GO's generation-{cfg.benchmark_generation} mean "
                  "objective, per strategy", ""]
        if not trows:
            lines += ["(no Tr-GO cells finished for this terrain yet: no benchmark)", ""]
        else:
            index = {(r["algorithm"], r["strategy"], r["objective"]): r for r in trows}
            body = []
            for obj, _, sym in OBJECTIVES:
                for measure, kind, label in (("evals", "int", "evaluations"), ("gens", "int", "generations"),
                                             ("wall_s", "s", "wall time (s)")):
                    body.append([f"{obj} ({sym})", label] + [
                        fmt_mid(index[(a, s, obj)][measure], kind) if (a, s, obj) in index else "n/a"
                        for a, s in cols])
            for obj, key, sym in OBJECTIVES:
                body.append([f"{obj} ({sym})", "benchmark value"] + [
                    fmt_mid(index[(a, "trgo", obj)]["benchmark"], "g") if (a, "trgo", obj) in index and s == "trgo"
                    else "" for a, s in cols])
                for label, kind, value in (("benchmark population, walking-only mean", "g", _walking_mean(key)),
                                           ("benchmark population, penalised share", "%", _penalised)):
                    body.append([f"{obj} ({sym})", label] + [
                        fmt_mid([value(c.history, cfg.benchmark_generation) for c in cells
                                 if (c.terrain, c.algorithm, c.strategy) == (terrain, a, "trgo")], kind)
                        if s == "trgo" else "" for a, s in cols])
            lines += [md_table(header, body), "",
                      "Median [25th, 75th percentile] over seeds; ∞: the strategy's population mean never "
                      "reached the benchmark. Evaluations and wall time include the initial population "
                      "(random samples, POP_S re-evaluation, Tr-GIGP's target samples and inner solver). The "
                      "benchmark is a population mean with the penalty included; beside it the same population's "
                      "mean over walking individuals and its penalised share (n/a: not recorded in these cells). "
                      "The paired tests, effect sizes, equivalence and the A/A placebo are in the tables above.", ""]
        lines += ["### Final populations (Tables IV-V analogue)", ""]
        fbody = []
        for a in algs:
            group = [c for c in cells if c.terrain == terrain and c.algorithm == a]
            budget = min(int(c.history["evals"][-1]) for c in group) if group else 0
            for s in strategies:
                cs = [c for c in group if c.strategy == s]
                if not cs:
                    continue
                st = [final_stats(c, penalty) for c in cs]
                for x, c in zip(st, cs):
                    x["hv_budget"] = value_at_evals(c.history, "hv", budget)

                def col(k, kind):
                    return fmt_mid([x[k] for x in st if not math.isnan(x[k])], kind)

                fbody.append([ALGORITHM_LABEL.get(a, a), STRATEGY_LABEL.get(s, s), str(len(cs)),
                              col("init_evals", "int"), col("evals", "int"), col("wall_s", "s"),
                              col("hv", "hv"), f"{col('hv_budget', 'hv')} @ {budget:,}",
                              col("success_rate", "g"), col("walking_fraction", "g"),
                              col("f2_mean_walking", "g") if any(x["walking_fraction"] > 0 for x in st) else "-1",
                              col("f1_mean_walking", "g") if any(x["walking_fraction"] > 0 for x in st) else "-1",
                              col("best_wv", "g")])
        lines += [md_table(["algorithm", "strategy", "seeds", "initial-population evaluations",
                             "total evaluations", "total wall s", "hypervolume",
                             "hypervolume at equal evaluations", "success rate",
                             "walking fraction", "St (walking)", "1/Wv (walking)", "best Wv"], fbody), "",
                  "Last generation, median [IQR] over seeds; 'hypervolume at equal evaluations': at the "
                  "last generation within the smallest total budget of the algorithm's strategies (@ that "
                  "many evaluations). 'walking': neither fallen nor reversed; the "
                  "St and 1/Wv columns are means over walking individuals (the paper's Tables IV-V), -1 "
                  "where no individual walks.", ""]
        for a in algs:
            for kind, title in (("fronts", "final fronts (best 100 by non-dominated sorting; paper Figs. 5, 7, 8)"),
                                ("curves", "objective means and hypervolume against evaluations (paper Fig. 9)")):
                p = plots.get((terrain, a, kind))
                if p is not None:
                    lines += [f"![{ALGORITHM_LABEL.get(a, a)} {title}](plots/{p.name})", ""]
    path = root / "report.md"
    integrity.write_text(path, "\n".join(lines) + "\n", record=False)  # atomic: shards may write it at once
    return path


def make_plots(root: Path, cells: list[Cell], *, benchmark_generation: int, penalty: float) -> dict:
    from trgo_jax.viz import plots

    out = {}
    folder = Path(root) / "plots"
    folder.mkdir(parents=True, exist_ok=True)
    for (terrain, alg), by_strategy in sorted(groups(cells).items()):
        by_strategy = {s: by_strategy[s] for s in order(set(by_strategy), list(STRATEGY_LABEL))}
        fronts = {s: [seeds[k].F for k in sorted(seeds)] for s, seeds in by_strategy.items()}
        p = folder / f"{terrain}__{alg}__fronts.png"
        plots.plot_fronts(p, fronts, title=f"{terrain}, {ALGORITHM_LABEL.get(alg, alg)}: final fronts",
                          best=100, penalty=penalty)
        out[(terrain, alg, "fronts")] = p
        curves = {s: [seeds[k].history for k in sorted(seeds)] for s, seeds in by_strategy.items()}
        bench = None
        if "trgo" in by_strategy:
            hs = [c.history for c in by_strategy["trgo"].values()]
            g = min(benchmark_generation, len(hs[0]["f1_mean"]) - 1)
            bench = {"f1_mean": float(np.median([h["f1_mean"][g] for h in hs])),
                     "f2_mean": float(np.median([h["f2_mean"][g] for h in hs]))}
        p = folder / f"{terrain}__{alg}__curves.png"
        plots.plot_curves(p, curves, title=f"{terrain}, {ALGORITHM_LABEL.get(alg, alg)}", benchmark=bench)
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
    penalty = penalty_of(cells + sources)
    rows = table3(cells, cfg.benchmark_generation)
    write_summary_csv(root / "summary.csv", cells, rows, penalty=penalty)
    plots = make_plots(root, cells, benchmark_generation=cfg.benchmark_generation, penalty=penalty) if cells else {}
    study = None
    if cells:
        from trgo_jax.viz.analysis_plots import write_analysis_plots

        study = sections.build_study(cells, cfg.benchmark_generation, penalty=penalty, sources=sources,
                                     source_algorithm=cfg.source_algorithm)
        plots.update(write_analysis_plots(root / "plots", study["runtimes"], study["curves"]))
    return write_report(root, cfg, cells, sources=sources, rows=rows, plots=plots, skipped=skipped, study=study)


def write_against(root: Path, cfg, reference: str) -> Path:
    """``report_vs_REFERENCE.md``: the paired analysis of every terrain (`sections.build_study`:
    fixed targets, Table III both ways in three accountings, hypervolume at equal budgets,
    anytime curves, final populations) with ``reference`` instead of Tr-GO as the strategy every
    other is tested against and whose seeds make the A/A placebo. Raises ValueError naming the
    strategies present when the folder holds no cell of ``reference``."""
    from trgo_jax.viz.analysis_plots import write_analysis_plots

    root = Path(root)
    cells = load_cells(root, "target", [])
    sources = load_cells(root, "source", [])
    present = order({c.strategy for c in cells}, list(cfg.strategies))
    if reference not in present:
        raise ValueError(f"--reference: no finished cell of strategy {reference!r}; strategies here: "
                         f"{', '.join(present) or 'none'}")
    study = sections.build_study(cells, cfg.benchmark_generation, penalty=penalty_of(cells + sources), reference=reference,
                                 sources=sources, source_algorithm=cfg.source_algorithm)
    plots = write_analysis_plots(root / "plots", study["runtimes"], study["curves"])
    sources_text = sections.source_note(cells, sources, cfg.source_algorithm)
    label = STRATEGY_LABEL.get(reference, reference)
    lines = [f"# {cfg.name}: every strategy against {label}", "",
             f"The paired tables of `report.md` with {label} as the reference: each strategy's seeds "
             f"against {label}'s, Holm-adjusted within each table, with {label}'s A/A placebo row. Written "
             f"{_dt.datetime.now(_dt.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')} from {len(cells)} target cells.", ""]
    for terrain in order({c.terrain for c in cells}, [terrain_name(t) for t in cfg.targets]):
        lines += [f"## {terrain}", "", sections.terrain_section(terrain, **study, plots=plots, level=3,
                                                                reference=reference, sources_text=sources_text), ""]
    path = root / f"report_vs_{reference}.md"
    integrity.write_text(path, "\n".join(lines) + "\n", record=False)
    return path


def write_and_say(root: Path, cfg) -> int:
    """:func:`write_all`, then say where it wrote (status 0), or name what is wrong (status 2)."""
    try:
        path = write_all(root, cfg)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(f"report: {path}")
    return 0


def rebuild(root: Path | None, config: str | None = None) -> int:
    """Rebuild a run folder's report with the config it recorded, or with ``config`` (a file or
    a built-in name; with no folder given, into runs/<its name>), checked against the schema
    alone; a folder of another config's results is refused. Says where, or names what is
    wrong (status 2)."""
    try:
        run = RunFolder(Path(root)) if root is not None else None
        if config is None and run is not None and (run.root / RunFolder.CONFIG).exists():
            raw, problem = recorded_config(run)  # the folder as it was run
            if problem is not None:
                raise ConfigError(f"{run.root / RunFolder.CONFIG} {problem}; pass --config to report with a "
                                  "config of your choice")
            cfg = config_mod.validate(raw, check_modules=False)
        else:
            cfg = config_mod.load(config, check_modules=False)
        run = run or RunFolder(Path("runs") / cfg.name)
        config_must_be_written(run, cfg)
        check_writable(run.root)
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    try:
        prepare_run_folder(run, cfg, fresh=False)
        return write_and_say(run.root, cfg)
    except OSError as err:
        return integrity.no_space(err, run.root)


def main(argv: list[str] | None = None) -> int:
    """``trgo report RUN [--config C] [--reference STRATEGY ...]``."""
    p = argparse.ArgumentParser(prog="trgo report", description="Rebuild a run folder's summary.csv, plots/ and "
                                "report.md from its finished cells.")
    p.add_argument("run_dir", help="a run folder written by trgo sweep (or a committed results folder)")
    p.add_argument("--config", default=None, help="report with this config instead of the folder's own")
    p.add_argument("--reference", action="append", default=[], metavar="STRATEGY",
                   help="also write report_vs_STRATEGY.md: the paired tables with STRATEGY instead of Tr-GO "
                        "as the reference (repeatable)")
    args = p.parse_args(argv)
    root = Path(args.run_dir)
    if not root.is_dir():
        print(f"error: {args.run_dir}: no such run folder", file=sys.stderr)
        return 2
    status = rebuild(root, args.config)
    if status != 0 or not args.reference:
        return status
    cfg = config_mod.load(args.config or str(root / RunFolder.CONFIG), check_modules=False)
    for ref in args.reference:
        try:
            print(f"report: {write_against(root, cfg, ref)}")
        except ValueError as err:
            print(f"error: {err}", file=sys.stderr)
            return 2
    return 0
