"""The paper's Tables III-V (Tr-GO, "Evolutionary Gait Transfer of Multi-Legged Robots in Complex
Terrains"), as data, and the report's section that sets them beside a run's numbers.

Table III: hours in Webots for each strategy to reach the mean objectives of Tr-GO's 10th
generation on E1 (``inf``: never reached). Tables IV-V: NSGA-II's final population means over
individuals that walk forward without falling, on hills of 6, 8 and 11 octaves (E1 and E3
style) and rocks of height 0.6, 0.8 and 1.0 (E2 style); ``-1``: no individual walks.
"""

from __future__ import annotations

import math

from trgo_jax.study.analyse.results import final_stats
from trgo_jax.study.analyse.speedup import OBJECTIVES, summarise
from trgo_jax.study.analyse.tables import ALGORITHM_LABEL, STRATEGY_LABEL, fmt_mid, fmt_num, md_table, order
from trgo_jax.study.core.cell import Cell
from trgo_jax.study.core.schema import PAPER_STRATEGIES  # the paper's, in its tables' order

INF = math.inf

# (objective, algorithm) -> hours per strategy
TABLE_III = {
    ("stability", "nsga2"): {"random": 60.41, "platdata": INF, "trgo": 7.04},
    ("stability", "rmmeda"): {"random": 31.22, "platdata": 34.29, "trgo": 6.24},
    ("stability", "mopso"): {"random": 53.28, "platdata": 22.86, "trgo": 7.61},
    ("velocity", "nsga2"): {"random": 28.42, "platdata": 42.26, "trgo": 7.68},
    ("velocity", "rmmeda"): {"random": INF, "platdata": INF, "trgo": 6.81},
    ("velocity", "mopso"): {"random": 21.97, "platdata": 32.98, "trgo": 7.33},
}
TABLE_III_TERRAIN = "E1"

# family -> (our terrains, St per strategy, 1/Wv per strategy), strategies in PAPER_STRATEGIES order
TABLES_IV_V = {
    "hills, 6 octaves": (("E1_oct6", "E3_oct6"), (15.57, 15.21, 16.32), (2.23, 2.12, 2.17)),
    "hills, 8 octaves": (("E1_oct8", "E3_oct8"), (19.98, 20.34, 26.33), (2.38, 2.45, 3.63)),
    "hills, 11 octaves": (("E1_oct11", "E3_oct11"), (-1, -1, -1), (-1, -1, -1)),
    "rocks, height 0.6": (("E2_h0.6",), (29.34, 31.98, 32.33), (2.93, 3.05, 3.16)),
    "rocks, height 0.8": (("E2_h0.8",), (43.33, -1, -1), (4.45, -1, -1)),
    "rocks, height 1.0": (("E2_h1.0",), (-1, -1, -1), (-1, -1, -1)),
}
TABLES_IV_V_ALGORITHM = "nsga2"


def paper_speedup(objective: str, algorithm: str, baseline: str) -> str:
    """Table III's hours as the speed-up of Tr-GO over ``baseline``: "60.41 / 7.04 → 8.6×"."""
    h = TABLE_III[(objective, algorithm)]
    other, trgo = h[baseline], h["trgo"]
    fmt = lambda v: "∞" if math.isinf(v) else f"{v:.2f}"
    ratio = "∞" if math.isinf(other) else f"{other / trgo:.1f}×"
    return f"{fmt(other)} / {fmt(trgo)} → {ratio}"


def family_of(terrain: str) -> str | None:
    """The Tables IV-V column a terrain of ours stands for, or None."""
    for family, (ours, _, _) in TABLES_IV_V.items():
        if terrain in ours:
            return family
    return None


def beside_the_paper(cells: list[Cell], rows: list[dict], penalty: float) -> list[str]:
    """Report lines setting the paper's Table III (E1) and Tables IV-V (the failure terrains,
    NSGA-II) beside this run's numbers, for the terrains and algorithms the run has."""
    lines: list[str] = []
    index = {(r["terrain"], r["algorithm"], r["strategy"], r["objective"]): r for r in rows}
    e1 = TABLE_III_TERRAIN
    algs = order({a for (t, a, _, _) in index if t == e1}, list(ALGORITHM_LABEL))
    body = []
    for a in algs:
        if ("stability", a) not in TABLE_III:
            continue
        for obj, _, sym in OBJECTIVES:
            for base in ("random", "platdata"):
                r = index.get((e1, a, base, obj))
                if r is None:
                    continue
                body.append([f"{ALGORITHM_LABEL.get(a, a)} {obj}, vs {STRATEGY_LABEL[base]}",
                             paper_speedup(obj, a, base), fmt_mid(r["speedup_evals"], "x"),
                             fmt_mid(r["speedup_gens"], "x")])
    if body:
        lines += [f"### Table III on {e1}: speed-up of Tr-GO", "",
                  md_table(["", "paper (hours in Webots: other / Tr-GO)", "ours, evaluations",
                             "ours, generations (initial population not charged)"], body), "",
                  "Ours: the other strategy's cost to reach Tr-GO's benchmark over Tr-GO's, median "
                  "[25th, 75th percentile] over seeds (> 1: Tr-GO is faster).", ""]
    body = []
    a = TABLES_IV_V_ALGORITHM
    terrains = order({c.terrain for c in cells if c.algorithm == a and family_of(c.terrain)},
                      [t for fam in TABLES_IV_V.values() for t in fam[0]])
    for t in terrains:
        family = family_of(t)
        _, p_st, p_wv = TABLES_IV_V[family]
        ours = {}
        for s in PAPER_STRATEGIES:
            st = [final_stats(c, penalty) for c in cells if (c.terrain, c.algorithm, c.strategy) == (t, a, s)]
            if not st:
                ours[s] = ("n/a", "n/a")
                continue
            walk = [x for x in st if x["walking_fraction"] > 0]
            ours[s] = tuple(fmt_num(summarise([x[k] for x in walk])[0], "g") if walk else "-1"
                            for k in ("f2_mean_walking", "f1_mean_walking"))
        fmt = lambda vals: " / ".join("-1" if v == -1 else f"{v:g}" for v in vals)
        body.append([family, t, fmt(p_st), " / ".join(ours[s][0] for s in PAPER_STRATEGIES),
                     fmt(p_wv), " / ".join(ours[s][1] for s in PAPER_STRATEGIES)])
    if body:
        lines += [f"### Tables IV-V: {ALGORITHM_LABEL[a]}'s final populations on the failure terrains", "",
                  md_table(["paper's terrain", "ours", "paper St: Random / PlatData / Tr-GO", "ours St",
                             "paper 1/Wv", "ours 1/Wv"], body), "",
                  "Means over the individuals that walk (neither fallen nor reversed) of the last "
                  "generation; ours: median over seeds; -1: no individual walks (in any seed). The "
                  "paper's St and 1/Wv are in Webots' units, so compare the pattern, not the values.", ""]
    return (["## Beside the paper", ""] + lines) if lines else []
