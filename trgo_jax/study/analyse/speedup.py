"""The Table III analogue: the cost for each strategy to reach Tr-GO's mean objectives after
``benchmark_generation`` generations, per target terrain and algorithm, per seed.

- benchmark (per seed, per objective): Tr-GO's population mean of that objective after
  ``benchmark_generation`` generations (the blue line of the paper's Fig. 9);
- for each strategy: the first generation whose population mean is <= the benchmark, and the
  cumulative evaluations and wall time at that generation (initial-population cost included);
  infinity where the strategy never gets there within the run;
- speed-up = strategy's cost / Tr-GO's cost, per seed;
- Mann-Whitney U (two-sided, scipy.stats.mannwhitneyu with its exact permutation null, which
  stays correct under ties) between Tr-GO's per-seed evaluations to the benchmark and each
  other strategy's, infinity ranked above every finite value. The paired tests, effect sizes and
  the A/A placebo are trgo_jax.study.analyse.analysis's.

Objective means include penalised (fallen or reversed) individuals at the penalty value, as a
population mean must; so a mean falls both by walking better and by falling less.
"""

from __future__ import annotations

import math

import numpy as np

from trgo_jax.study.analyse.results import cost_at, first_reach, groups
from trgo_jax.study.analyse.tables import quantile
from trgo_jax.study.core.cell import Cell

OBJECTIVES = (("stability", "f2_mean", "St"), ("velocity", "f1_mean", "1/Wv"))


def summarise(values) -> tuple[float, float, float]:
    """(median, 25th, 75th percentile), +inf kept as a value."""
    return quantile(values, 0.5), quantile(values, 0.25), quantile(values, 0.75)


def rank_sum(a, b) -> float:
    """Two-sided Mann-Whitney U p-value; +inf ranks above every finite value. NaN if n < 2."""
    from scipy.stats import PermutationMethod, mannwhitneyu

    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    if a.size < 2 or b.size < 2:
        return math.nan
    finite = np.concatenate([a[np.isfinite(a)], b[np.isfinite(b)]])
    big = (np.max(np.abs(finite)) * 2 + 1) if finite.size else 1.0
    a, b = np.where(np.isfinite(a), a, big), np.where(np.isfinite(b), b, big)
    if np.all(a == a[0]) and np.all(b == a[0]):
        return 1.0
    # permutation null: exact for small samples (all C(n+m, n) splits when fewer than 9999)
    # and correct with ties, which "never reached" produces; seeded when it has to resample
    method = PermutationMethod(n_resamples=9999, random_state=0)
    return float(mannwhitneyu(a, b, alternative="two-sided", method=method).pvalue)


def table3(cells: list[Cell], benchmark_generation: int) -> list[dict]:
    """Rows of the Table III analogue, one per (terrain, algorithm, strategy, objective).

    Each row holds per-seed lists `gens`, `evals`, `wall_s`, `speedup_evals`, `speedup_wall`,
    `speedup_gens` (generations alone: what the initial population costs is not counted; seeds
    that have a Tr-GO cell only), the benchmark values and the rank-sum p-values against Tr-GO's
    evaluations (`p_value`) and generations (`p_value_gens`). Tr-GO reaches its own benchmark
    by the benchmark generation at the latest, by construction, as in the paper's Table III.
    """
    rows = []
    for (terrain, alg), by_strategy in sorted(groups(cells).items()):
        trgo = by_strategy.get("trgo", {})
        for obj, key, _ in OBJECTIVES:
            per = {}
            for strategy, seeds in by_strategy.items():
                r = {"gens": [], "evals": [], "wall_s": [], "seeds": [], "benchmark": []}
                for seed in sorted(seeds):
                    if seed not in trgo:
                        continue
                    th = trgo[seed].history
                    g = min(benchmark_generation, len(th[key]) - 1)
                    bench = float(th[key][g])
                    h = seeds[seed].history
                    gen, ev, wall = cost_at(h, first_reach(h, key, bench))
                    r["gens"].append(gen)
                    r["evals"].append(ev)
                    r["wall_s"].append(wall)
                    r["seeds"].append(seed)
                    r["benchmark"].append(bench)
                per[strategy] = r
            for strategy, r in per.items():
                base = per.get("trgo")
                sp_e, sp_w, sp_g = [], [], []
                if base is not None:
                    bmap = dict(zip(base["seeds"], zip(base["evals"], base["wall_s"], base["gens"])))
                    for seed, ev, wall, gen in zip(r["seeds"], r["evals"], r["wall_s"], r["gens"]):
                        be, bw, bg = bmap[seed]
                        sp_e.append(ev / be if be > 0 else math.inf)
                        sp_w.append(wall / bw if bw > 0 else math.inf)
                        # Tr-GO's initial population may meet the benchmark already (generation 0)
                        sp_g.append(gen / bg if bg > 0 else (1.0 if gen == 0 else math.inf))
                vs = base is not None and strategy != "trgo"
                p = rank_sum(base["evals"], r["evals"]) if vs else math.nan
                p_g = rank_sum(base["gens"], r["gens"]) if vs else math.nan
                rows.append(dict(terrain=terrain, algorithm=alg, strategy=strategy, objective=obj,
                                 speedup_evals=sp_e, speedup_wall=sp_w, speedup_gens=sp_g, p_value=p,
                                 p_value_gens=p_g, **r))
    return rows
