"""Markdown tables of a study's analysis (`trgo_jax.study.analysis`), one per terrain, compact
enough for a results page to include: each is a table and a paragraph that says how to read it.

Per-seed values are summarised as median [25th, 75th percentile] over seeds, infinities (never
reached) included as values; ∞ marks them, n/a a value that cannot be computed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = ["STRATEGY_LABEL", "ALGORITHM_LABEL", "quantile", "fmt_num", "fmt_mid", "md_table", "order", "table3_markdown",
           "terrain_section",
           "fixed_target_markdown", "anytime_markdown", "front_quality_markdown"]

STRATEGY_LABEL = {"random": "Random", "platdata": "PlatData", "trgo": "Tr-GO", "mutation": "POP_S+mutation",
                  "best_of_k": "Best-of-k", "trgo_lean": "Tr-GO lean", "trgo_surrogate": "Tr-GO surrogate",
                  "trgo_nearest": "Tr-GO nearest", "trgo_identity": "Tr-GO identity map"}
ALGORITHM_LABEL = {"nsga2": "NSGA-II", "rmmeda": "RM-MEDA", "mopso": "MOPSO"}
OBJECTIVE_LABEL = {"stability": "St", "velocity": "1/Wv"}

_TESTS = ("A12 > 0.5 and Cliff's δ > 0: the strategy's values tend to be larger than the reference's "
          "(magnitude by Romano et al. 2006); p: two-sided Wilcoxon signed-rank test by seed, exact "
          "(the smallest attainable with n seeds is 2^(1-n): 0.0625 for 5, 0.00195 for 10); Holm: "
          "adjusted over this table's comparisons, the A/A placebo row left out. A/A placebo: "
          "{placebo} of seed i in the strategy's role against {placebo} of seed i + 1 in the "
          "reference's (its reference column holds seed i + 1's values), computed like the other "
          "rows: what seed-to-seed variation alone produces under this design.")


def _tests_note(rows: Sequence[dict]) -> str:
    placebo = next((r["strategy"] for r in rows if r["placebo"]), "random")
    return _TESTS.format(placebo=_label(placebo, STRATEGY_LABEL))


def _label(name: str, table: dict) -> str:
    return table.get(name, name)


def quantile(values, q: float) -> float:
    """Linear-interpolation quantile of the non-NaN values that keeps +inf a value."""
    x = np.sort(np.asarray(values, np.float64).ravel())
    x = x[~np.isnan(x)]
    if x.size == 0:
        return math.nan
    pos = q * (x.size - 1)
    lo, hi = int(math.floor(pos)), int(math.ceil(pos))
    if math.isinf(x[hi]):
        return math.inf if (pos > lo or math.isinf(x[lo])) else float(x[lo])
    return float(x[lo] + (pos - lo) * (x[hi] - x[lo]))


def fmt_num(v, kind: str = "g") -> str:
    if v is None or math.isnan(v):
        return "n/a"
    if math.isinf(v):
        return "∞" if v > 0 else "-∞"
    if kind == "s":  # seconds
        return f"{v:.1f}" if v < 1000 else f"{v:,.0f}"
    # hv: areas of order f1_ref * f2_ref, whose differences show in the first decimals
    return {"int": f"{v:,.0f}", "x": f"{v:.2f}×", "p": f"{v:.3g}", "2": f"{v:.2f}", "hv": f"{v:.2f}",
            "4": f"{v:.4g}", "%": f"{100 * v:.0f}%"}.get(kind, f"{v:.3g}")


def fmt_mid(values, kind: str = "g") -> str:
    v = np.asarray(values, np.float64).ravel() if values is not None else np.zeros(0)
    if v.size == 0 or np.all(np.isnan(v)):
        return "n/a"
    if v.size == 1:
        return fmt_num(float(v[0]), kind)
    m, lo, hi = (fmt_num(quantile(v, q), kind) for q in (0.5, 0.25, 0.75))
    return f"{m} [{lo}, {hi}]"


def md_table(header: list[str], body: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in body])


def order(names, preferred):
    """``names`` in the order of ``preferred``, the others after them, sorted."""
    return [n for n in preferred if n in names] + sorted(n for n in names if n not in preferred)


def _test_cells(t: dict | None) -> list[str]:
    if t is None:
        return ["", "", "", ""]
    delta = "n/a" if math.isnan(t["delta"]) else f"{t['delta']:+.2f} {t['magnitude']}"
    return [fmt_num(t["a12"], "2"), delta, fmt_num(t["p"], "p"), fmt_num(t["p_holm"], "p")]


def _strategy(r: dict) -> str:
    name = _label(r["strategy"], STRATEGY_LABEL)
    return f"A/A placebo: {name} i vs i+1" if r.get("placebo") else name


def _objective(name: str) -> str:
    return f"{name} ({OBJECTIVE_LABEL[name]})" if name in OBJECTIVE_LABEL else name


def _rows_of(rows: Sequence[dict], terrain: str) -> list[dict]:
    return [r for r in rows if r["terrain"] == terrain]


def table3_markdown(rows: Sequence[dict], terrain: str, reference: str = "Tr-GO") -> str:
    """`analysis.paired_table3` rows of one terrain (one view, charged or not) as Markdown."""
    rows = _rows_of(rows, terrain)
    if not rows:
        return f"(no {reference} benchmark for {terrain}: no rows)"
    body = [[_label(r["algorithm"], ALGORITHM_LABEL), _objective(r["objective"]), _strategy(r),
             str(len(r["seeds"])), fmt_mid(r["evals"], "int"), fmt_mid(r["ref_evals"], "int"),
             fmt_mid(r["ratio_evals"], "x"), fmt_mid(r["ratio_gens"], "x"), fmt_mid(r["ratio_wall_s"], "x"),
             *_test_cells(r["test"])] for r in rows]
    charged = rows[0]["charged"]
    view = ("Charged: evaluations and wall time include every simulation of the initial population "
            "(target samples, inner solver)." if charged else
            "Not charged: the initial population's evaluations and wall time are subtracted (the "
            "paper's hours cover the evolution only).")
    note = (f"{view} Per seed, the benchmark is {reference}'s population mean of the objective at the "
            f"benchmark generation; 'evaluations' is the first generation's cumulative count with the "
            f"mean at or below it (∞: never). Ratios: strategy / {reference} per seed (> 1: {reference} "
            f"is faster). The test compares the evaluations. " + _tests_note(rows))
    return md_table(["algorithm", "objective", "strategy", "seeds", "evaluations", reference,
                   "ratio, evaluations", "ratio, generations", "ratio, wall time", "A12", "Cliff's δ",
                   "p", "p (Holm)"], body) + "\n\n" + note


def fixed_target_markdown(rows: Sequence[dict], terrain: str, reference: str = "Tr-GO") -> str:
    """`analysis.fixed_target_runtimes` rows of one terrain as Markdown."""
    rows = _rows_of(rows, terrain)
    body = []
    for r in rows:
        rt = r["runtimes"]
        reached = "" if r["placebo"] else f"{int(np.sum(np.isfinite(rt)))}/{len(rt)}"
        body.append([_label(r["algorithm"], ALGORITHM_LABEL), _objective(r["objective"]), fmt_num(r["target"]),
                     _strategy(r), reached, "" if r["placebo"] else fmt_mid(rt, "int"), *_test_cells(r["test"])])
    note = ("Target: common to all strategies of a terrain, algorithm and objective (by default the "
            "median over Random's seeds of its final population mean). Runtime: charged evaluations "
            "(initial population included) until the population mean is at or below the target (∞: "
            f"never within the run); 'reached': seeds that got there. The test compares runtimes with "
            f"{reference}'s. " + _tests_note(rows))
    return md_table(["algorithm", "objective", "target", "strategy", "reached", "evaluations to target",
                   "A12", "Cliff's δ", "p", "p (Holm)"], body) + "\n\n" + note


def anytime_markdown(rows: Sequence[dict], terrain: str,
                     fractions: Sequence[float] = (0.25, 0.5, 1.0)) -> str:
    """`analysis.anytime_curves` rows of one terrain as Markdown: the median over seeds and its
    95 % bootstrap band at the grid points at or below `fractions` of the common budget (the
    largest at which every strategy of the algorithm has a value)."""
    rows = _rows_of(rows, terrain)
    if not rows:
        return f"(no curves for {terrain})"
    body, key = [], rows[0]["key"]
    for alg in dict.fromkeys(r["algorithm"] for r in rows):
        group = [r for r in rows if r["algorithm"] == alg]
        g = group[0]["grid"]
        ok = np.all([np.isfinite(r["median"]) for r in group], axis=0)
        end = g[ok].max() if ok.any() else math.nan
        cols = [int(np.flatnonzero(g <= f * end)[-1]) if ok.any() else None for f in fractions]
        for r in group:
            body.append([_label(alg, ALGORITHM_LABEL), _strategy(r), str(len(r["seeds"]))] + [
                "n/a" if i is None else "–" if np.isnan(r["median"][i]) else
                f"{fmt_num(r['median'][i], '4')} [{fmt_num(r['lo'][i], '4')}, {fmt_num(r['hi'][i], '4')}]"
                for i in cols] + [fmt_num(end, "int")])
    note = (f"Median over seeds of the per-generation `{key}` after the last generation completed within "
            "the budget (charged evaluations, initial population included), with the 95 % percentile-"
            "bootstrap band of the median, at fractions of the common budget (the largest at which "
            "every strategy of the algorithm has a value); –: the strategy's initial population is "
            "not complete at that budget.")
    return md_table(["algorithm", "strategy", "seeds"] + [f"at {f:g} × common" for f in fractions]
                  + ["common budget"], body) + "\n\n" + note


def front_quality_markdown(rows: Sequence[dict], terrain: str, reference: str = "Tr-GO") -> str:
    """`analysis.front_quality` rows of one terrain as Markdown."""
    rows = _rows_of(rows, terrain)
    tested = list(dict.fromkeys(m for r in rows for m in r["tests"]))
    names = {"nhv": "HV", "igd_plus": "IGD+", "f1_walking": "1/Wv", "f2_walking": "St",
             "penalised": "penalised"}
    shown = (("nhv", "g"), ("igd_plus", "g"), ("f2_walking", "g"), ("f1_walking", "g"), ("penalised", "%"))
    body = []
    for r in rows:
        v = r["values"] or {}
        summary = [fmt_mid(v[m], kind) if v else "" for m, kind in shown]
        tests = [("" if t is None else f"A12 {fmt_num(t['a12'], '2')} ({t['magnitude']}), "
                  f"p {fmt_num(t['p'], 'p')} → {fmt_num(t['p_holm'], 'p')}")
                 for t in (r["tests"].get(m) for m in tested)]
        body.append([_label(r["algorithm"], ALGORITHM_LABEL), _strategy(r), str(len(r["seeds"]))]
                    + summary + tests)
    note = ("Final populations. HV: hypervolume after normalising by the ideal and nadir of the pooled "
            "walking front of every strategy and seed of the terrain and algorithm, reference point 1.1 "
            "(at most 1.21; larger is better); IGD+: to that pooled front in the same space (0 is best). "
            "St and 1/Wv: means over walking individuals (neither fallen nor reversed), with the "
            f"penalised share beside them. Tests against {reference}: A12, magnitude of Cliff's δ, "
            "p → Holm-adjusted p. " + _tests_note(rows))
    return md_table(["algorithm", "strategy", "seeds", "HV (normalised)", "IGD+", "St (walking)",
                   "1/Wv (walking)", "penalised"] + [f"{names[m]} vs {reference}" for m in tested],
                  body) + "\n\n" + note


def terrain_section(terrain: str, table3=(), table3_free=(), runtimes=(), curves=(), quality=(),
                    plots: dict | None = None, level: int = 3, reference: str = "trgo") -> str:
    """One terrain's analysis as a block of Markdown subsections (heading level `level`): the
    paired Table III charged and not charged, runtimes to the common target, anytime curves
    and final-population quality, each table followed by the figures of `plots` (as returned by
    `trgo_jax.viz.analysis_plots.write_analysis_plots`, linked as ``plots/<file name>``).
    Sections whose rows are empty are left out. ``reference``: the strategy the tables compare
    with (the analysis's)."""
    h = "#" * level
    plots = plots or {}
    ref = STRATEGY_LABEL.get(reference, reference)

    def figures(kind: str, rows) -> list[str]:
        out = []
        for alg in dict.fromkeys(r["algorithm"] for r in rows if r["terrain"] == terrain):
            p = plots.get((terrain, alg, kind))
            if p is not None:
                out += [f"![{_label(alg, ALGORITHM_LABEL)}, {kind}](plots/{p.name})", ""]
        return out

    parts = [
        (table3, f"Table III, paired by seed: cost to reach {ref}'s benchmark, initial population "
         "charged", lambda r, t: table3_markdown(r, t, reference=ref), None),
        (table3_free, "Table III, paired by seed: the same, initial population not charged",
         lambda r, t: table3_markdown(r, t, reference=ref), None),
        (runtimes, "Runtime to a common target", lambda r, t: fixed_target_markdown(r, t, reference=ref), "ecdf"),
        (curves, "Anytime curves", anytime_markdown, "anytime"),
        (quality, "Final populations: normalised hypervolume, IGD+ and walking means",
         lambda r, t: front_quality_markdown(r, t, reference=ref), None),
    ]
    lines: list[str] = []
    for rows, title, render, kind in parts:
        if any(r["terrain"] == terrain for r in rows):
            lines += [f"{h} {title}", "", render(rows, terrain), ""] + (figures(kind, rows) if kind else [])
    return "\n".join(lines)
