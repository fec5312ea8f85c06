"""Compare two run folders of the same protocol cell by cell: does their physics (or code, or
machine) change the results?

``trgo compare A B [--out FILE.md]`` (``python -m experiments.compare``) reads each folder's target cells from its
``summary.csv`` (written by the sweep and by ``--report-only``) and its source runs from
``source/*.json[.gz]`` (the last generation of their histories), pairs the groups (phase, terrain,
algorithm, strategy) that both folders hold, and for every metric gives both medians over seeds
and a paired comparison over the seeds both hold (seed i of one folder against seed i of the
other: they start from the same keys): the two-sided Wilcoxon signed-rank p (exact), its
Holm-adjusted value over the whole table, A12 and Cliff's delta with its magnitude
(trgo_jax.study.analyse.comparison.compare).

Two runs of one protocol with different physics are never equal seed for seed (the gaits
diverge), so the question is whether the differences lean one way. The smallest attainable
paired p with n seeds is 2^(1-n) (0.0625 for 5, 0.00195 for 10), so with few seeds read the
effect sizes; the summary line sets the count below 0.05 against what chance alone would put
there.
"""

from __future__ import annotations

import argparse
import csv
import math
import statistics
import sys
from pathlib import Path

from trgo_jax.study.analyse.comparison import compare as paired
from trgo_jax.study.analyse.stats import holm
from trgo_jax.study.analyse.tables import ALGORITHM_LABEL, STRATEGY_LABEL, md_table
from trgo_jax.study.core import integrity
from trgo_jax.study.core.cell import json_files, read_cell

# metrics compared, with how they read; target cells come from summary.csv, source runs from
# their JSON history (which has no walking-only means)
TARGET_METRICS = (("hv", "hypervolume"), ("success_rate", "success rate"),
                  ("walking_fraction", "walking fraction"), ("f1_mean_walking", "1/Wv (walking)"),
                  ("f2_mean_walking", "St (walking)"), ("best_wv", "best Wv"),
                  ("gens_to_f2", "generations to the St benchmark"),
                  ("gens_to_f1", "generations to the 1/Wv benchmark"))
SOURCE_METRICS = (("hv", "hypervolume"), ("success_rate", "success rate"),
                  ("f1_mean", "mean 1/Wv"), ("f2_mean", "mean St"))
ALPHA = 0.05


def _float(v: str) -> float:
    return float(v) if v not in ("", None) else math.nan


def load_folder(root: Path) -> tuple[dict, dict]:
    """({(phase, terrain, algorithm, strategy): {seed: {metric: value}}}, physics description)
    of a run folder (or a committed results folder)."""
    root = Path(root)
    summary = root / "summary.csv"
    if not root.is_dir():
        raise FileNotFoundError(f"{root}: no such run folder")
    if not summary.exists():
        raise FileNotFoundError(f"{summary} is missing: build it with "
                                f"`trgo report {root}`")
    groups: dict = {}
    try:
        with open(summary, newline="") as f:
            for row in csv.DictReader(f):
                key = ("target", row["terrain"], row["algorithm"], row["strategy"])
                groups.setdefault(key, {})[int(row["seed"])] = {m: _float(row.get(m, "")) for m, _ in TARGET_METRICS}
    except (KeyError, TypeError, ValueError, UnicodeDecodeError, csv.Error) as err:
        raise ValueError(f"{summary} cannot be read ({type(err).__name__}: {err}); rebuild it with "
                         f"`trgo report {root}`") from None
    physics = set()
    for path in json_files(root / "source"):
        problem = integrity.verify(path, record=False)
        if problem is None:
            try:
                c = read_cell(path)
            except ValueError:
                c = None
            if c is None or not c.history:
                problem = "is not a source run's summary (no history)"
        if problem is not None:
            print(f"compare: left out {path}, which {problem}", file=sys.stderr)
            continue
        key = ("source", c.terrain, c.algorithm, c.strategy)
        groups.setdefault(key, {})[int(c.seed)] = {m: float(c.history[m][-1]) for m, _ in SOURCE_METRICS}
        physics.add((c.backend or "?", c.impl, c.solver or "?"))
    return groups, {"physics": sorted(physics)}


def compare(a: dict, b: dict) -> list[dict]:
    """One row per (group, metric) that both folders hold: medians over each folder's seeds and,
    over the seeds both hold, the paired test (``p``, ``p_holm`` over all rows, ``a12``, ``delta``,
    ``magnitude``; A12 > 0.5: b's values tend to be larger than a's). NaN p where no seed pairs."""
    rows = []
    for key in sorted(set(a) & set(b)):
        metrics = SOURCE_METRICS if key[0] == "source" else TARGET_METRICS
        for m, label in metrics:
            va = {s: v[m] for s, v in a[key].items() if not math.isnan(v[m])}
            vb = {s: v[m] for s, v in b[key].items() if not math.isnan(v[m])}
            if not va or not vb:
                continue
            common = sorted(set(va) & set(vb))
            t = paired([vb[s] for s in common], [va[s] for s in common]) if common else None
            rows.append({"phase": key[0], "terrain": key[1], "algorithm": key[2], "strategy": key[3],
                         "metric": m, "label": label, "n_a": len(va), "n_b": len(vb), "pairs": len(common),
                         "median_a": statistics.median(va.values()), "median_b": statistics.median(vb.values()),
                         "p": t["p"] if t else math.nan, "a12": t["a12"] if t else math.nan,
                         "delta": t["delta"] if t else math.nan, "magnitude": t["magnitude"] if t else "",
                         "p_holm": math.nan})
    tested = [r for r in rows if not math.isnan(r["p"])]
    for r, q in zip(tested, holm([r["p"] for r in tested])):
        r["p_holm"] = float(q)
    return rows


def _fmt(v: float) -> str:
    if math.isinf(v):
        return "∞"
    return f"{v:.2f}" if abs(v) >= 100 else f"{v:.3g}"


def to_markdown(rows: list[dict], *, names: tuple[str, str], infos: tuple[dict, dict]) -> str:
    """The comparison of folders ``names`` (a, b) as Markdown; ``infos``: their `load_folder` physics."""
    (name_a, name_b), (info_a, info_b) = names, infos
    tested = [r for r in rows if not math.isnan(r["p"])]
    low = [r for r in tested if r["p"] < ALPHA]
    held = [r for r in tested if r["p_holm"] < ALPHA]
    groups = {(r["phase"], r["terrain"], r["algorithm"], r["strategy"]) for r in rows}
    pairs = max((r["pairs"] for r in tested), default=0)
    lines = [f"# {name_a} against {name_b}", "",
             f"- {name_a}: physics (backend, impl, solver) {info_a['physics'] or 'n/a'}",
             f"- {name_b}: physics (backend, impl, solver) {info_b['physics'] or 'n/a'}",
             f"- {len(groups)} groups held by both (source runs and target cells), {len(tested)} paired comparisons "
             f"(up to {pairs} seeds a pair; the smallest attainable p with {pairs} is {2.0 ** (1 - pairs):.3g})",
             f"- **{len(low)} of {len(tested)} at p < {ALPHA}** (two-sided Wilcoxon signed-rank by seed); with no "
             f"difference at all about {ALPHA * len(tested):.1f} would fall there by chance; "
             f"**{len(held)} after Holm's correction** over the table", ""]
    if low:
        lines += [f"Below p = {ALPHA}:", ""]
        lines += [f"- {r['phase']} {r['terrain']} {ALGORITHM_LABEL.get(r['algorithm'], r['algorithm'])} "
                  f"{STRATEGY_LABEL.get(r['strategy'], r['strategy'])}, {r['label']}: "
                  f"{_fmt(r['median_a'])} against {_fmt(r['median_b'])} (p = {r['p']:.3g}, Holm {r['p_holm']:.3g}, "
                  f"A12 {r['a12']:.2f}, {r['magnitude']})" for r in low]
        lines.append("")
    header = ["phase", "terrain", "algorithm", "strategy", "metric", "seeds (paired)", f"median {name_a}",
              f"median {name_b}", "A12", "Cliff's δ", "p", "Holm"]
    num = lambda v, f: "n/a" if math.isnan(v) else format(v, f)
    lines.append(md_table(header, [
        [r["phase"], r["terrain"], ALGORITHM_LABEL.get(r["algorithm"], r["algorithm"]),
         STRATEGY_LABEL.get(r["strategy"], r["strategy"]), r["label"], f"{r['n_a']} / {r['n_b']} ({r['pairs']})",
         _fmt(r["median_a"]), _fmt(r["median_b"]), num(r["a12"], ".2f"),
         "n/a" if math.isnan(r["delta"]) else f"{r['delta']:+.2f} {r['magnitude']}",
         num(r["p"], ".3g"), num(r["p_holm"], ".3g")] for r in rows]))
    lines += ["", f"Medians over each folder's seeds; ∞: the benchmark was never reached. A12 > 0.5 and δ > 0: "
              f"{name_b}'s values tend to be larger than {name_a}'s, seed for seed (magnitude by Romano et al. "
              "2006). The 'generations to the benchmark' rows compare each folder against its own Tr-GO "
              "benchmark."]
    return "\n".join(lines) + "\n"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="trgo compare", description=__doc__.split("\n\n")[0])
    p.add_argument("a", help="run folder (or committed results folder) with summary.csv")
    p.add_argument("b", help="the other folder")
    p.add_argument("--out", default=None, help="write the Markdown here (default: print it)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        (ga, ia), (gb, ib) = load_folder(Path(args.a)), load_folder(Path(args.b))
        rows = compare(ga, gb)
        if not rows:
            raise ValueError(f"{args.a} and {args.b} hold no group (phase, terrain, algorithm, strategy) in common")
    except (ValueError, FileNotFoundError, KeyError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    text = to_markdown(rows, names=(Path(args.a).name, Path(args.b).name), infos=(ia, ib))
    if args.out is None:
        sys.stdout.write(text)
    else:
        out = Path(args.out)
        integrity.write_text(out, text, record=False)
        low = sum(1 for r in rows if not math.isnan(r["p"]) and r["p"] < ALPHA)
        held = sum(1 for r in rows if not math.isnan(r["p_holm"]) and r["p_holm"] < ALPHA)
        print(f"{out}: {len(rows)} comparisons, {low} at p < {ALPHA}, {held} after Holm's correction", file=sys.stderr)
    return 0

