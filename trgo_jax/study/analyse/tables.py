"""Markdown tables of a study's cost analysis (`trgo_jax.study.analyse.analysis`: fixed targets and
Table III), one per terrain, and the formatting every table of the study shares
(`trgo_jax.study.analyse.quality_tables` renders the quality analysis). Each is a table and a one-line
note of how to read it.

Per-seed values are summarised as median [25th, 75th percentile] over seeds, infinities (never
reached) included as values; ∞ marks them, n/a a value that cannot be computed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from trgo_jax.study.analyse.comparison import verdict

__all__ = ["STRATEGY_LABEL", "ALGORITHM_LABEL", "VIEW_NOTE", "quantile", "fmt_num", "fmt_mid", "md_table", "order",
           "test_cells", "equivalence_cell", "tests_note", "strategy_cell", "rows_of", "fixed_target_markdown",
           "table3_markdown"]

STRATEGY_LABEL = {"random": "Random", "platdata": "PlatData", "trgo": "Tr-GO", "mutation": "POP_S+mutation",
                  "best_of_k": "Best-of-k", "trgo_lean": "Tr-GO lean", "trgo_surrogate": "Tr-GO surrogate",
                  "trgo_nearest": "Tr-GO nearest", "trgo_identity": "Tr-GO identity map"}
ALGORITHM_LABEL = {"nsga2": "NSGA-II", "rmmeda": "RM-MEDA", "mopso": "MOPSO"}
OBJECTIVE_LABEL = {"stability": "St", "velocity": "1/Wv", "hypervolume": "hv"}
VIEW_NOTE = {
    "charged": "Costs charged: the evaluations and wall time include every simulation of the initial population "
               "(random samples, POP_S re-evaluated, target samples, inner solver).",
    "uncharged": "Costs not charged: the initial population's evaluations and wall time are subtracted (the "
                 "paper's hours cover the evolution only); a run's least cost is then 0.",
    "source_share": "Costs charged with the source run's share: charged, plus the source run's evaluations and "
                    "wall time divided by the target cells of its seed that start from POP_S (every strategy but "
                    "Random, which gets nothing added).",
}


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


# --------------------------------------------------------------------------- shared cells

def _med(values, kind: str = "g") -> str:
    v = np.asarray(values, np.float64).ravel() if values is not None else np.zeros(0)
    return "n/a" if v.size == 0 or np.all(np.isnan(v)) else fmt_num(quantile(v, 0.5), kind)


def equivalence_cell(t: dict | None, invert: bool = False) -> str:
    """"yes"/"no" of the TOST, its p, and the 95 % bootstrap interval: of the cost ratio a / b (the
    exponentiated log-ratio; b / a with `invert`, as the reversed Table III shows its ratio) or
    of the hypervolume difference; "" without an equivalence test. The margins are symmetric, so
    inverting the ratio leaves the TOST as it is."""
    eq = None if t is None else t.get("equivalence")
    if eq is None:
        return ""
    if eq.n == 0:
        return "n/a (no pair defined)"
    if eq.scale == "log-ratio":
        ends = (-eq.hi, -eq.lo) if invert else (eq.lo, eq.hi)
        lo, hi = (fmt_num(math.exp(v), "x") for v in ends)
    else:
        lo, hi = (f"{v:+.3f}" if math.isfinite(v) else fmt_num(v) for v in (eq.lo, eq.hi))
    return f"{'yes' if eq.equivalent else 'no'} (p {fmt_num(eq.p_tost, 'p')}) [{lo}, {hi}]"


def test_cells(t: dict | None, invert: bool = False) -> list[str]:
    """[A12, Cliff's δ, p, p (Holm), equivalence, verdict] of a `comparison.compare` result
    (`invert`: as `equivalence_cell`)."""
    if t is None:
        return ["", "", "", "", "", ""]
    delta = "n/a" if math.isnan(t["delta"]) else f"{t['delta']:+.2f} {t['magnitude']}"
    if t.get("budget_decided"):
        p, q = f"none: {t['budget_decided']}", "not in family"
    else:
        p, q = fmt_num(t["p"], "p"), fmt_num(t["p_holm"], "p")
    return [fmt_num(t["a12"], "2"), delta, p, q, equivalence_cell(t, invert), verdict(t)]


TEST_HEADER = ["A12", "Cliff's δ", "p", "p (Holm)"]


def tests_note(rows: Sequence[dict], reference: str, *, margin: str = "±25 % in cost (the ratio within [0.8, 1.25])",
               interval: str = "the paired median ratio") -> str:
    """The sentence every tested table ends with: what A12, p, Holm, the equivalence column, the
    verdict and the placebo row mean."""
    return (f"A12 > 0.5, δ > 0: the strategy's values tend to be larger than {reference}'s (magnitude: "
            "Romano et al. 2006); p: two-sided Wilcoxon signed-rank by seed, exact (smallest with n seeds: "
            "2^(1-n), 0.00195 for 10); Holm: over this table's comparisons, the placebo and rows decided by "
            f"the budget left out (p 'none': one side's least cost exceeds every cost of the other); "
            f"equivalent: TOST (two one-sided exact signed-rank tests, Schuirmann 1987) within {margin}, "
            f"margins fixed in advance, at 5 % per row, with the 95 % percentile-bootstrap interval of "
            f"{interval}; verdict: a direction where Holm p <= 0.05 (the placebo: its own p), 'equivalent' only "
            f"where the TOST says so, else 'inconclusive'. A/A placebo: {reference}'s seed i in the strategy's role against its "
            "seed i + 1, computed like the other rows: what seed-to-seed variation alone gives.")


def strategy_cell(r: dict) -> str:
    name = _label(r["strategy"], STRATEGY_LABEL)
    return f"A/A placebo: {name} i vs i+1" if r.get("placebo") else name


def _objective(name: str) -> str:
    return f"{name} ({OBJECTIVE_LABEL[name]})" if name in OBJECTIVE_LABEL else name


def rows_of(rows: Sequence[dict], terrain: str) -> list[dict]:
    return [r for r in rows if r["terrain"] == terrain]


def _walking_cell(mean, penalised) -> str:
    """"walking 1.62, 3 % penalised": medians over seeds; n/a where the history lacks them."""
    if mean is None:
        return ""
    if np.all(np.isnan(np.asarray(mean, np.float64))) and np.all(np.isnan(np.asarray(penalised, np.float64))):
        return "n/a"
    return f"walking {_med(mean)}, {_med(penalised, '%')} penalised"


# --------------------------------------------------------------------------- cost tables

def fixed_target_markdown(rows: Sequence[dict], terrain: str, reference: str = "Tr-GO") -> str:
    """`analysis.fixed_target_runtimes` rows of one terrain as Markdown."""
    rows = rows_of(rows, terrain)
    if not rows:
        return f"(no fixed-target rows for {terrain})"
    body = []
    for r in rows:
        rt = r["runtimes"]
        target = ("≥ " if r["sense"] == "max" else "≤ ") + fmt_num(r["target"], "hv" if r["sense"] == "max" else "g")
        body.append([_label(r["algorithm"], ALGORITHM_LABEL), _objective(r["objective"]), target, strategy_cell(r),
                     str(len(r["seeds"])), "" if r["placebo"] else f"{r['censored']}/{len(rt)}",
                     "" if r["placebo"] else fmt_mid(rt, "int"),
                     "" if r["placebo"] or r["sense"] == "max" else _walking_cell(r["walking_at_target"],
                                                                                   r["penalised_at_target"]),
                     *test_cells(r["test"])])
    note = (f"{VIEW_NOTE[rows[0]['view']]} Target: common to all strategies of a terrain and algorithm, the median "
            "over Random's seeds of its final value: of the population means of St and 1/Wv (penalty included; "
            "reached at or below) and of the hypervolume against the fixed per-terrain reference point (reached "
            "at or above). Evaluations: the cost at the first generation at the target, median [IQR] over seeds "
            "with ∞ for runs that never got there; censored: those runs, which rank above every finite cost in "
            "the tests. 'At the target': the walking-only mean and penalised share of the population that first "
            f"met the target (medians). The test compares the costs with {reference}'s. " + tests_note(rows, reference))
    return md_table(["algorithm", "objective", "target", "strategy", "seeds", "censored", "evaluations to target",
                     "at the target", *TEST_HEADER, f"equivalent within ±25%? [95% CI of strategy / {reference}]",
                     "verdict"],
                    body) + "\n\n" + note


def table3_markdown(rows: Sequence[dict], terrain: str, reference: str = "Tr-GO") -> str:
    """`analysis.paired_table3` rows of one terrain (one view, one or both directions) as Markdown."""
    rows = rows_of(rows, terrain)
    if not rows:
        return f"(no {reference} benchmark for {terrain}: no rows)"
    order_ = {d: i for i, d in enumerate(("paper", "reversed"))}
    rows = sorted(rows, key=lambda r: (r["algorithm"], r["objective"], r["placebo"], r["strategy"],
                                       order_[r["direction"]]))
    body = []
    for r in rows:
        owner = f"{reference}'s" if r["direction"] == "paper" else "its own"
        walk = _walking_cell(r["benchmark_walking"], r["benchmark_penalised"])
        bench = _med(r["benchmark"]) + ("" if walk == "n/a" else f" ({walk})")
        body.append([_label(r["algorithm"], ALGORITHM_LABEL), _objective(r["objective"]), strategy_cell(r), owner,
                     str(len(r["seeds"])), bench, fmt_mid(r["evals"], "int"), fmt_mid(r["ref_evals"], "int"),
                     fmt_mid(r["ratio_evals"], "x"), fmt_mid(r["ratio_gens"], "x"), fmt_mid(r["ratio_wall_s"], "x"),
                     *test_cells(r["test"], invert=r["direction"] == "reversed")])
    note = (f"{VIEW_NOTE[rows[0]['view']]} Benchmark, per seed: the population mean of the objective (penalty "
            f"included; beside it, where the cells record them, the same population's walking-only mean and "
            f"penalised share, medians) at the "
            f"benchmark generation of {reference} ({reference}'s, the paper's direction) or of the strategy (its "
            "own, reversed); evaluations: the cost at the first generation at or below it (∞: never). Ratio: the "
            "other side's cost over the benchmark owner's, per seed (paper: strategy / "
            f"{reference}; reversed: {reference} / strategy), so > 1 favours the owner in both directions, which "
            "reaches its own benchmark by construction. The test compares the evaluations. "
            + tests_note(rows, reference, interval="the paired median ratio, oriented as the ratio column"))
    return md_table(["algorithm", "objective", "strategy", "benchmark", "seeds", "benchmark mean", "evaluations",
                     reference, "ratio, evaluations", "ratio, generations", "ratio, wall time", *TEST_HEADER,
                     "equivalent within ±25%? [95% CI of the ratio]", "verdict"], body) + "\n\n" + note
