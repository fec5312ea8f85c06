"""Markdown tables of a study's quality analysis (`trgo_jax.study.analyse.quality`): hypervolume at equal
charged evaluations, anytime curves and the final populations, one per terrain, each with a
one-line note of how to read it (formatting as in `trgo_jax.study.analyse.tables`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from trgo_jax.study.analyse.comparison import verdict
from trgo_jax.study.analyse.tables import (ALGORITHM_LABEL, TEST_HEADER, equivalence_cell, fmt_mid, fmt_num, md_table,
                                   rows_of, strategy_cell, test_cells, tests_note, _label)

__all__ = ["hv_budget_markdown", "anytime_markdown", "front_quality_markdown"]

_HV_MARGIN = "±0.02 of the rescaled hypervolume"


def hv_budget_markdown(rows: Sequence[dict], terrain: str, reference: str = "Tr-GO") -> str:
    """`quality.hv_at_budget` rows of one terrain as Markdown."""
    rows = rows_of(rows, terrain)
    if not rows:
        return f"(no hypervolume rows for {terrain})"
    body = [[_label(r["algorithm"], ALGORITHM_LABEL),
             f"equal budget, {fmt_num(r['budget'], 'int')}" if r["at"] == "budget" else "end of run",
             strategy_cell(r), str(len(r["seeds"])), "" if r["placebo"] else fmt_mid(r["evals"], "int"),
             "" if r["placebo"] else fmt_mid(r["values"], "4"), *test_cells(r["test"])] for r in rows]
    r0 = rows[0]
    note = ("Hypervolume of the population against the fixed per-terrain reference point (the history's `hv`), "
            "rescaled by the range of every strategy, seed and generation of the algorithm: 0 is the worst "
            f"population of the study, 1 its best ({fmt_num(r0['lo'], 'hv')} and {fmt_num(r0['hi'], 'hv')} for "
            f"{_label(r0['algorithm'], ALGORITHM_LABEL)}), so ±0.02 is 2 % of the progress it spans. Equal "
            "budget: after each run's last generation completed within the smallest final charged budget of "
            "the algorithm's runs (the evaluations column: where that generation ended, initial population "
            "charged); end of run: after its last generation, whatever it "
            f"cost. The test compares the values with {reference}'s, larger is better. "
            + tests_note(rows, reference, margin=_HV_MARGIN, interval="the paired median difference"))
    return md_table(["algorithm", "at", "strategy", "seeds", "charged evaluations", "HV (rescaled)",
                     *TEST_HEADER, "equivalent within ±0.02? [95% CI of the difference]", "verdict"],
                    body) + "\n\n" + note


def anytime_markdown(rows: Sequence[dict], terrain: str,
                     fractions: Sequence[float] = (0.25, 0.5, 1.0)) -> str:
    """`quality.anytime_curves` rows of one terrain as Markdown: the median over seeds and its
    95 % bootstrap band at the grid points at or below `fractions` of the common budget (the
    largest at which every strategy of the algorithm has a value)."""
    rows = rows_of(rows, terrain)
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
            body.append([_label(alg, ALGORITHM_LABEL), strategy_cell(r), str(len(r["seeds"]))] + [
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


def _brief(t: dict | None) -> str:
    if t is None:
        return ""
    return f"A12 {fmt_num(t['a12'], '2')} ({t['magnitude']}), p {fmt_num(t['p'], 'p')} → {fmt_num(t['p_holm'], 'p')}"


def front_quality_markdown(rows: Sequence[dict], terrain: str, reference: str = "Tr-GO") -> str:
    """`quality.front_quality` rows of one terrain as Markdown."""
    rows = rows_of(rows, terrain)
    tested = list(dict.fromkeys(m for r in rows for m in r["tests"]))
    names = {"nhv": "HV", "igd_plus": "IGD+", "f1_walking": "1/Wv", "f2_walking": "St",
             "penalised": "penalised"}
    shown = (("nhv", "g"), ("igd_plus", "g"), ("f2_walking", "g"), ("f1_walking", "g"), ("penalised", "%"))
    header = ["algorithm", "strategy", "seeds", "HV (normalised)", "IGD+", "St (walking)", "1/Wv (walking)",
              "penalised"]
    for m in tested:
        header += [f"{names[m]} vs {reference}"] + (["HV within ±0.02? [95% CI]"] if m == "nhv" else []) + [
            f"{names[m]} verdict"]
    body = []
    for r in rows:
        v = r["values"] or {}
        cells = [fmt_mid(v[m], kind) if v else "" for m, kind in shown]
        for m in tested:
            t = r["tests"].get(m)
            cells += [_brief(t)] + ([equivalence_cell(t)] if m == "nhv" else []) + ["" if t is None else verdict(t)]
        body.append([_label(r["algorithm"], ALGORITHM_LABEL), strategy_cell(r), str(len(r["seeds"]))] + cells)
    note = ("Final populations, at each strategy's own final budget (the table above compares at equal "
            "budgets). HV: hypervolume after normalising by the ideal and nadir of the pooled walking front of "
            "every strategy and seed of the terrain and algorithm, reference point 1.1 (at most 1.21; larger "
            "is better); IGD+: to that pooled front in the same space (0 is best). St and 1/Wv: means over "
            "walking individuals (neither fallen nor reversed), with the penalised share beside them. Tests "
            f"against {reference}: A12 (magnitude of Cliff's δ), p → Holm-adjusted p. "
            + tests_note(rows, reference, margin="±0.02 in normalised HV", interval="the paired median difference"))
    return md_table(header, body) + "\n\n" + note
