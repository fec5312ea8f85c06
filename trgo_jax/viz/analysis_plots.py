"""Figures of a study's analysis (`trgo_jax.study.analyse.analysis`), one PNG per terrain × algorithm.

- `ecdf_figure`: runtime ECDFs to the fixed target, one panel per objective (COCO's runtime
  distributions: the share of seeds that reached the target within each budget);
- `anytime_figure`: the median per-generation metric (hypervolume by default) against charged
  simulations, with its bootstrap band.

The figures are built with `matplotlib.figure.Figure` (Agg canvas, no pyplot state), returned so
a caller can read their data, and written by `write_analysis_plots`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from trgo_jax.study.analyse.tables import ALGORITHM_LABEL, STRATEGY_LABEL
from trgo_jax.viz.plots import COLORS, save_figure

__all__ = ["ecdf_figure", "anytime_figure", "write_analysis_plots"]


def _title(terrain: str, algorithm: str) -> str:
    return f"{terrain}, {ALGORITHM_LABEL.get(algorithm, algorithm)}"


def ecdf_figure(rows: Sequence[dict], terrain: str, algorithm: str) -> Figure:
    """`fixed_target_runtimes` rows -> one panel per objective, one step line per strategy
    (x: the row's grid, y: its ECDF); placebo rows carry no curve and are skipped."""
    rows = [r for r in rows if (r["terrain"], r["algorithm"]) == (terrain, algorithm) and not r["placebo"]]
    objectives = list(dict.fromkeys(r["objective"] for r in rows))
    fig = Figure(figsize=(5 * max(1, len(objectives)), 4))
    axes = fig.subplots(1, max(1, len(objectives)), squeeze=False)[0]
    for ax, obj in zip(axes, objectives):
        target, sense = None, "min"
        for r in (r for r in rows if r["objective"] == obj):
            target, sense = r["target"], r.get("sense", "min")
            ax.step(r["grid"], r["ecdf"], where="post", color=COLORS.get(r["strategy"]), lw=1.8,
                    label=f"{STRATEGY_LABEL.get(r['strategy'], r['strategy'])} ({len(r['seeds'])} seeds)")
        ax.set_title(f"{obj}: " + (f"hv >= {target:.5g}" if sense == "max" else f"mean <= {target:.3g}"))
        ax.set_xlabel("evaluations, initial population charged")
        ax.set_ylabel("share of seeds at the target")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
    fig.suptitle(f"{_title(terrain, algorithm)}: runtime to a common target")
    fig.tight_layout()
    return fig


def anytime_figure(rows: Sequence[dict], terrain: str, algorithm: str) -> Figure:
    """`anytime_curves` rows -> one line per strategy (the median over seeds) and a shaded band
    between its bootstrap bounds."""
    rows = [r for r in rows if (r["terrain"], r["algorithm"]) == (terrain, algorithm)]
    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    for r in rows:
        color = COLORS.get(r["strategy"])
        ax.plot(r["grid"], r["median"], color=color, lw=1.8,
                label=f"{STRATEGY_LABEL.get(r['strategy'], r['strategy'])} ({len(r['seeds'])} seeds)")
        ok = np.isfinite(r["lo"]) & np.isfinite(r["hi"])
        ax.fill_between(r["grid"][ok], r["lo"][ok], r["hi"][ok], color=color, alpha=0.2, lw=0)
    key = rows[0]["key"] if rows else ""
    ax.set_xlabel("evaluations, initial population charged")
    ax.set_ylabel(f"{key}: median over seeds, 95 % bootstrap band")
    ax.set_title(f"{_title(terrain, algorithm)}: anytime {key}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def write_analysis_plots(folder: Path, runtimes: Sequence[dict] = (), curves: Sequence[dict] = (),
                         dpi: int = 110) -> dict[tuple[str, str, str], Path]:
    """Write ``{terrain}__{algorithm}__ecdf.png`` and ``__anytime.png`` into folder; returns
    (terrain, algorithm, "ecdf" | "anytime") -> path."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = {}
    for kind, rows, make in (("ecdf", runtimes, ecdf_figure), ("anytime", curves, anytime_figure)):
        for terrain, alg in dict.fromkeys((r["terrain"], r["algorithm"]) for r in rows):
            path = folder / f"{terrain}__{alg}__{kind}.png"
            save_figure(make(rows, terrain, alg), path, dpi=dpi)
            out[(terrain, alg, kind)] = path
    return out
