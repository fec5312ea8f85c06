"""Compare two run folders of the same protocol cell by cell: does their physics (or code, or
machine) change the results?

``python -m experiments.compare A B [--out FILE.md]`` reads each folder's target cells from its
``summary.csv`` (written by the sweep and by ``--report-only``) and its source runs from
``source/*.json`` (the last generation of their histories), pairs the groups (phase, terrain,
algorithm, strategy) that both folders hold, and for every metric gives both medians over seeds
and the two-sided rank-sum p over the seeds (``experiments.report.rank_sum``, exact).

Two runs of one protocol with different physics are never equal seed for seed (the gaits
diverge), so the question is whether their distributions over seeds differ. With 5 seeds a side
the smallest possible p is 0.0079, and among many comparisons about one in twenty falls below
0.05 by chance alone: the summary line sets the count against that expectation.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import statistics
import sys
from pathlib import Path

from experiments.report import ALG_LABEL, STRATEGY_LABEL, _md_table, rank_sum
from trgo_jax.study import integrity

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
                                f"`python -m experiments.sweep --out {root} --report-only`")
    groups: dict = {}
    try:
        with open(summary, newline="") as f:
            for row in csv.DictReader(f):
                key = ("target", row["terrain"], row["algorithm"], row["strategy"])
                groups.setdefault(key, {})[int(row["seed"])] = {m: _float(row.get(m, "")) for m, _ in TARGET_METRICS}
    except (KeyError, TypeError, ValueError, UnicodeDecodeError, csv.Error) as err:
        raise ValueError(f"{summary} cannot be read ({type(err).__name__}: {err}); rebuild it with "
                         f"`python -m experiments.sweep --out {root} --report-only`") from None
    physics = set()
    for path in sorted((root / "source").glob("*.json")):
        problem = integrity.verify(path, record=False)
        if problem is None:
            c = json.loads(path.read_text())
            if not (isinstance(c, dict) and isinstance(c.get("history"), dict)):
                problem = "is not a source run's summary (no history)"
        if problem is not None:
            print(f"compare: left out {path}, which {problem}", file=sys.stderr)
            continue
        h = c["history"]
        key = ("source", c["terrain"], c["algorithm"], c["strategy"])
        groups.setdefault(key, {})[int(c["seed"])] = {m: float(h[m][-1]) for m, _ in SOURCE_METRICS}
        physics.add((c.get("backend", "?"), c.get("impl", "jax"), c.get("solver", "?")))
    return groups, {"physics": sorted(physics)}


def compare(a: dict, b: dict) -> list[dict]:
    """One row per (group, metric) that both folders hold: medians, seeds and rank-sum p."""
    rows = []
    for key in sorted(set(a) & set(b)):
        metrics = SOURCE_METRICS if key[0] == "source" else TARGET_METRICS
        for m, label in metrics:
            va = [s[m] for s in a[key].values() if not math.isnan(s[m])]
            vb = [s[m] for s in b[key].values() if not math.isnan(s[m])]
            if not va or not vb:
                continue
            rows.append({"phase": key[0], "terrain": key[1], "algorithm": key[2], "strategy": key[3],
                         "metric": m, "label": label, "n_a": len(va), "n_b": len(vb),
                         "median_a": statistics.median(va), "median_b": statistics.median(vb),
                         "p": rank_sum(va, vb)})
    return rows


def _fmt(v: float) -> str:
    if math.isinf(v):
        return "∞"
    return f"{v:.2f}" if abs(v) >= 100 else f"{v:.3g}"


def to_markdown(rows: list[dict], name_a: str, name_b: str, info_a: dict, info_b: dict) -> str:
    tested = [r for r in rows if not math.isnan(r["p"])]
    low = [r for r in tested if r["p"] < ALPHA]
    groups = {(r["phase"], r["terrain"], r["algorithm"], r["strategy"]) for r in rows}
    lines = [f"# {name_a} against {name_b}", "",
             f"- {name_a}: physics (backend, impl, solver) {info_a['physics'] or 'n/a'}",
             f"- {name_b}: physics (backend, impl, solver) {info_b['physics'] or 'n/a'}",
             f"- {len(groups)} groups held by both (source runs and target cells), {len(tested)} comparisons "
             f"with 2 or more seeds a side",
             f"- **{len(low)} of {len(tested)} at p < {ALPHA}** (two-sided rank-sum over seeds); with no difference "
             f"at all about {ALPHA * len(tested):.1f} would fall there by chance", ""]
    if low:
        lines += ["Below p = 0.05:", ""]
        lines += [f"- {r['phase']} {r['terrain']} {ALG_LABEL.get(r['algorithm'], r['algorithm'])} "
                  f"{STRATEGY_LABEL.get(r['strategy'], r['strategy'])}, {r['label']}: "
                  f"{_fmt(r['median_a'])} against {_fmt(r['median_b'])} (p = {r['p']:.3g})" for r in low]
        lines.append("")
    header = ["phase", "terrain", "algorithm", "strategy", "metric", "seeds", f"median {name_a}", f"median {name_b}", "p"]
    lines.append(_md_table(header, [
        [r["phase"], r["terrain"], ALG_LABEL.get(r["algorithm"], r["algorithm"]),
         STRATEGY_LABEL.get(r["strategy"], r["strategy"]), r["label"], f"{r['n_a']} / {r['n_b']}",
         _fmt(r["median_a"]), _fmt(r["median_b"]), "n/a" if math.isnan(r["p"]) else f"{r['p']:.3g}"] for r in rows]))
    lines += ["", "Medians over each folder's seeds; ∞: the benchmark was never reached. The 'generations to the "
              "benchmark' rows compare each folder against its own Tr-GO benchmark."]
    return "\n".join(lines) + "\n"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m experiments.compare", description=__doc__.split("\n\n")[0])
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
    text = to_markdown(rows, Path(args.a).name, Path(args.b).name, ia, ib)
    if args.out is None:
        sys.stdout.write(text)
    else:
        out = Path(args.out)
        integrity.write_text(out, text, record=False)
        low = sum(1 for r in rows if not math.isnan(r["p"]) and r["p"] < ALPHA)
        print(f"{out}: {len(rows)} comparisons, {low} at p < {ALPHA}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
