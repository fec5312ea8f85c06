"""A study's paired analysis, assembled from its cells and rendered per terrain (the report's
sections; docs/experiments.md): the fixed-target table first (the primary comparison), then
Table III in both directions and three accountings, hypervolume at equal charged evaluations and
at the end, anytime curves and the final populations.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Sequence

import numpy as np

from trgo_jax.study.analyse import analysis, quality
from trgo_jax.study.analyse.budget import source_shares, uses_source
from trgo_jax.study.analyse.quality_tables import anytime_markdown, front_quality_markdown, hv_budget_markdown
from trgo_jax.study.analyse.tables import ALGORITHM_LABEL, STRATEGY_LABEL, fixed_target_markdown, fmt_num, table3_markdown
from trgo_jax.study.core.cell import Cell

__all__ = ["PARTS", "build_study", "source_note", "terrain_section"]

# the study's parts in the order a terrain's section shows them
PARTS = ("runtimes", "runtimes_share", "table3", "table3_free", "table3_share", "hv_budget", "curves", "quality")


def build_study(cells: Sequence[Cell], benchmark_generation: int, *, penalty: float | None = None,
                reference: str = "trgo", sources: Sequence[Cell] = (),
                source_algorithm: Callable[[str], str] | None = None, n_boot: int = 2000) -> dict:
    """``PARTS`` -> rows: every table of the paired analysis against `reference`. The
    source-share views (``runtimes_share``, ``table3_share``) are empty without `sources`;
    ``penalty``: the failure penalty (default: the one the cells record)."""
    bg, kw = benchmark_generation, dict(reference=reference, n_boot=n_boot)
    both = ("paper", "reversed")
    study = dict(runtimes=analysis.fixed_target_runtimes(cells, **kw), runtimes_share=[],
                 table3=analysis.paired_table3(cells, bg, directions=both, **kw),
                 table3_free=analysis.paired_table3(cells, bg, view="uncharged", directions=both, **kw),
                 table3_share=[], hv_budget=quality.hv_at_budget(cells, **kw),
                 curves=quality.anytime_curves(cells, key="hv", n_boot=n_boot),
                 quality=quality.front_quality(cells, penalty=penalty, **kw))
    if sources:
        shares = source_shares(cells, sources, source_algorithm)
        study["runtimes_share"] = analysis.fixed_target_runtimes(cells, view="source_share", shares=shares, **kw)
        study["table3_share"] = analysis.paired_table3(cells, bg, view="source_share", directions=both,
                                                       shares=shares, **kw)
    return study


def source_note(cells: Sequence[Cell], sources: Sequence[Cell],
                source_algorithm: Callable[[str], str] | None = None) -> str:
    """One sentence: per source algorithm, what its source runs cost (median over seeds), how many
    target cells of a seed start from each, and the share each is charged (`budget.source_shares`)."""
    if not sources:
        return ""
    src_of = source_algorithm or (lambda a: a)
    users = Counter((src_of(c.algorithm), c.seed) for c in cells if uses_source(c.strategy))
    parts = []
    for alg in sorted({s.algorithm for s in sources}):
        runs = [s for s in sources if s.algorithm == alg]
        ev = np.array([float(s.history["evals"][-1]) for s in runs])
        n = np.array([users[(alg, s.seed)] for s in runs])
        share = ev[n > 0] / n[n > 0]
        parts.append(f"{ALGORITHM_LABEL.get(alg, alg)} {fmt_num(float(np.median(ev)), 'int')} evaluations a seed "
                     f"(median over {len(runs)} source runs), shared by {fmt_num(float(np.median(n)), 'int')} target "
                     f"cells of the seed, {fmt_num(float(np.median(share)), 'int') if share.size else 'n/a'} each")
    return ("Source run's cost (on the source terrain): " + "; ".join(parts) + ". Every strategy but Random "
            "starts from POP_S, so this cost is spent for them and not for Random; the charged and not-charged "
            "views leave it out, the views 'charged with the source run's share' add each cell's share.")


def terrain_section(terrain: str, *, plots: dict | None = None, level: int = 3, reference: str = "trgo",
                    sources_text: str = "", **study) -> str:
    """One terrain's analysis as a block of Markdown subsections (heading level `level`) in the
    order of ``PARTS`` (`study`: `build_study`'s keys, any subset), each table followed by the
    figures of `plots` (as `trgo_jax.viz.analysis_plots.write_analysis_plots` returns them,
    linked as ``plots/<file name>``). Parts whose rows are empty are left out. ``reference``:
    the strategy the tables compare with (the analysis's); ``sources_text``: `source_note`,
    set under the source-share tables."""
    unknown = set(study) - set(PARTS)
    if unknown:
        raise ValueError(f"terrain_section takes parts among {PARTS}, got {sorted(unknown)}")
    h = "#" * level
    plots = plots or {}
    ref = STRATEGY_LABEL.get(reference, reference)

    def figures(kind: str, rows) -> list[str]:
        out = []
        for alg in dict.fromkeys(r["algorithm"] for r in rows if r["terrain"] == terrain):
            p = plots.get((terrain, alg, kind))
            if p is not None:
                out += [f"![{ALGORITHM_LABEL.get(alg, alg)}, {kind}](plots/{p.name})", ""]
        return out

    costs = lambda r, t: fixed_target_markdown(r, t, reference=ref)  # noqa: E731
    table3 = lambda r, t: table3_markdown(r, t, reference=ref)  # noqa: E731
    titles = {
        "runtimes": ("Fixed targets: cost to reach a target common to all strategies, initial population charged",
                     costs, "ecdf"),
        "runtimes_share": ("Fixed targets: the same, charged with the source run's share", costs, None),
        "table3": (f"Table III, paired by seed: cost to reach {ref}'s benchmark (the paper's direction) and each "
                   "strategy's own (reversed), initial population charged", table3, None),
        "table3_free": ("Table III, paired by seed: the same, initial population not charged", table3, None),
        "table3_share": ("Table III, paired by seed: the same, charged with the source run's share", table3, None),
        "hv_budget": ("Hypervolume at equal charged evaluations and at the end",
                      lambda r, t: hv_budget_markdown(r, t, reference=ref), None),
        "curves": ("Anytime curves", anytime_markdown, "anytime"),
        "quality": ("Final populations: normalised hypervolume, IGD+ and walking means",
                    lambda r, t: front_quality_markdown(r, t, reference=ref), None),
    }
    lines: list[str] = []
    for part in PARTS:
        rows = study.get(part, ())
        if any(r["terrain"] == terrain for r in rows):
            title, render, kind = titles[part]
            extra = [sources_text, ""] if part.endswith("_share") and sources_text else []
            lines += [f"{h} {title}", "", render(rows, terrain), ""] + extra + (figures(kind, rows) if kind else [])
    return "\n".join(lines)
