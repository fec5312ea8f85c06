"""The paper's Tables III-V (../shared/paper/tr-go.tex), as data, for the report's "Beside the paper".

Table III: hours in Webots for each strategy to reach the mean objectives of Tr-GO's 10th
generation on E1 (``inf``: never reached). Tables IV-V: NSGA-II's final population means over
individuals that walk forward without falling, on hills of 6, 8 and 11 octaves (E1 and E3
style) and rocks of height 0.6, 0.8 and 1.0 (E2 style); ``-1``: no individual walks.
"""

import math

INF = math.inf
STRATEGIES = ("random", "platdata", "trgo")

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

# family -> (our terrains, St per strategy, 1/Wv per strategy), strategies in STRATEGIES order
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
