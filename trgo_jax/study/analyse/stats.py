"""Statistics for comparing initial-population strategies over seeds (docs/experiments.md).

Seeds are the unit of replication. The strategies of one seed share its source run, so two
strategies' per-seed values form pairs, and every table is tested pair by pair. Host code over
numpy arrays, no jit; S = seeds, G = generations, B = budgets on a common axis, M = objectives.

- paired test: `wilcoxon_paired`, Wilcoxon's signed-rank test with an exact null for n <= 25,
  two-sided or one-sided (the one-sided form is the building block of the equivalence test in
  `trgo_jax.study.analyse.equivalence`);
- effect sizes: `a12` (Vargha & Delaney 2000), `cliffs_delta` (Cliff 1993), `magnitude`
  (Romano et al. 2006), and the matched-pairs rank-biserial correlation (Kerby 2014) that the
  Wilcoxon result carries as the paired effect size;
- multiplicity: `holm` (Holm 1979) over the comparisons of one table;
- design control: `placebo_pairs`, an A/A comparison of one strategy with itself across seeds;
- runtime to a fixed target: `runtime_to_target`, `ecdf` (the runtime distributions of COCO,
  Hansen et al. 2021);
- anytime curves: `interpolate_to_grid`, `bootstrap_band` (percentile bootstrap, Efron &
  Tibshirani 1993).
"""

from __future__ import annotations

import numbers
import warnings
from collections.abc import Mapping
from typing import NamedTuple

import numpy as np
from scipy.stats import norm, rankdata

__all__ = ["WilcoxonResult", "wilcoxon_paired", "a12", "cliffs_delta", "magnitude", "holm",
           "placebo_pairs", "runtime_to_target", "ecdf", "interpolate_to_grid", "Band",
           "bootstrap_band", "EXACT_MAX_N", "MAGNITUDE_THRESHOLDS", "ALTERNATIVES"]

EXACT_MAX_N = 25  # the exact null enumerates sums of at most 25 ranks (2^25 sign patterns)
# |Cliff's delta| below each bound: negligible, small, medium; above the last: large
MAGNITUDE_THRESHOLDS = (0.147, 0.33, 0.474)
ALTERNATIVES = ("two-sided", "greater", "less")  # of a - b, as scipy.stats.wilcoxon's


def _vector(x, name: str) -> np.ndarray:
    x = np.asarray(x, np.float64)
    if x.ndim != 1:
        raise ValueError(f"{name} must be one value per seed, shape (S,), got {x.shape}")
    return x


# --------------------------------------------------------------------------- paired test

class WilcoxonResult(NamedTuple):
    statistic: float  # two-sided: min(W+, W-); one-sided: W+ (scipy's statistics)
    pvalue: float  # of the alternative asked for
    n: int  # pairs with a nonzero difference (the ones that carry a sign)
    rank_biserial: float  # (W+ - W-) / (W+ + W-) in [-1, 1]; > 0: a tends to exceed b


def wilcoxon_paired(a, b, *, zero_method: str = "wilcox", alternative: str = "two-sided") -> WilcoxonResult:
    """Wilcoxon signed-rank test of a - b over pairs (Wilcoxon 1945).

    a, b: (S,) one value per seed, same seed order (b may be a scalar: a one-sample test of a
    against it). A pair with a NaN is dropped; equal values, infinities included ("never
    reached" on both sides), are a zero difference, and an infinite difference ranks above every
    finite one. |a - b| is ranked with midranks for ties.

    alternative: "two-sided" (default), "greater" (a - b tends to be positive: the p-value is
    P(W+ >= w+) under the null) or "less" (P(W+ <= w+)), as scipy.stats.wilcoxon's.
    zero_method: "wilcox" (default, scipy's): zero differences are dropped before ranking;
    "pratt" (Pratt 1959): they are ranked, then left out of the sums. With n <= EXACT_MAX_N
    nonzero differences the p-value is exact: the null gives each nonzero difference either sign
    with probability 1/2, conditional on the observed (mid)ranks, so it stays exact under ties
    and zeros. Above that, the normal approximation with variance sum(r^2)/4 (the tie-corrected
    variance), no continuity correction. All-zero differences give p = 1 and n = 0.
    The smallest exact p with n pairs is 2^(1-n) two-sided (0.0625 for 5, 0.00195 for 10) and
    2^-n one-sided.
    """
    if zero_method not in ("wilcox", "pratt"):
        raise ValueError(f"zero_method must be 'wilcox' or 'pratt', got {zero_method!r}")
    if alternative not in ALTERNATIVES:
        raise ValueError(f"alternative must be one of {ALTERNATIVES}, got {alternative!r}")
    a = _vector(a, "a")
    b = np.broadcast_to(np.asarray(b, np.float64), a.shape) if np.ndim(b) == 0 else _vector(b, "b")
    if a.shape != b.shape:
        raise ValueError(f"a and b must pair seed by seed, got shapes {a.shape} and {b.shape}")
    keep = ~(np.isnan(a) | np.isnan(b))
    a, b = a[keep], b[keep]
    with np.errstate(invalid="ignore"):
        d = np.where(a == b, 0.0, a - b)  # inf - inf is a tie, not NaN
    if zero_method == "wilcox":
        d = d[d != 0]
    r = rankdata(np.abs(d))
    r, positive = r[d != 0], d[d != 0] > 0
    n = int(r.size)
    if n == 0:
        return WilcoxonResult(0.0, 1.0, 0, 0.0)
    total, w_plus = float(r.sum()), float(r[positive].sum())
    w_minus = total - w_plus
    if n <= EXACT_MAX_N:
        counts = _null_counts(r)
        w = int(np.rint(2 * w_plus))
        low, high = counts[: w + 1].sum() / 2.0**n, counts[w:].sum() / 2.0**n  # P(W+ <= w), P(W+ >= w)
    else:
        z = (w_plus - total / 2) / np.sqrt(np.sum(r**2) / 4)
        low, high = float(norm.cdf(z)), float(norm.sf(z))
    p = {"two-sided": 2 * min(low, high), "greater": high, "less": low}[alternative]
    stat = min(w_plus, w_minus) if alternative == "two-sided" else w_plus
    return WilcoxonResult(stat, min(1.0, float(p)), n, (w_plus - w_minus) / total)


def _null_counts(r: np.ndarray) -> np.ndarray:
    """counts[s] = the number of the 2^n sign patterns on the ranks r (midranks: halves) with
    2 W+ = s; exact in float64 up to 2^53."""
    k = np.rint(2 * r).astype(np.int64)  # midranks are multiples of 1/2
    counts = np.zeros(int(k.sum()) + 1)
    counts[0] = 1.0
    for ki in k:
        counts[ki:] = counts[ki:] + counts[:-ki]
    return counts


# --------------------------------------------------------------------------- effect sizes

def a12(a, b) -> float:
    """Vargha-Delaney A12 = P(X > Y) + P(X = Y) / 2, X from a and Y from b, over all pairs.

    a: (Sa,), b: (Sb,); NaNs are dropped, infinities compare as values (inf = inf is a tie).
    0.5: no tendency; for a minimised quantity A12 < 0.5 means a tends to be better. Unpaired:
    it ignores which seed a value came from (the usual report beside a paired test, Arcuri &
    Briand 2011). NaN when either sample is empty.
    """
    a, b = _vector(a, "a"), _vector(b, "b")
    a, b = a[~np.isnan(a)], b[~np.isnan(b)]
    if a.size == 0 or b.size == 0:
        return float("nan")
    gt = np.mean(a[:, None] > b[None, :])
    eq = np.mean(a[:, None] == b[None, :])
    return float(gt + eq / 2)


def cliffs_delta(a, b) -> float:
    """Cliff's delta = P(X > Y) - P(X < Y) = 2 A12 - 1, in [-1, 1] (same conventions as `a12`)."""
    return 2 * a12(a, b) - 1


def magnitude(delta: float) -> str:
    """Label of |Cliff's delta| by Romano et al. (2006): negligible < 0.147 <= small < 0.33 <=
    medium < 0.474 <= large. "n/a" for NaN. The thresholds were set for Cliff's delta; apply
    them to the rank-biserial correlation only as a rough reading."""
    if np.isnan(delta):
        return "n/a"
    d = abs(delta)
    for label, bound in zip(("negligible", "small", "medium"), MAGNITUDE_THRESHOLDS):
        if d < bound:
            return label
    return "large"


# --------------------------------------------------------------------------- multiplicity

def holm(pvalues) -> np.ndarray:
    """Holm-Bonferroni adjusted p-values (Holm 1979), same shape as pvalues.

    With the m non-NaN p-values sorted, p_(1) <= ... <= p_(m), the adjusted value is
    max_{j <= i} min(1, (m - j + 1) p_(j)): monotone in p, at least p, capped at 1, and
    m p_(1) for the smallest. Rejecting where the adjusted value is <= alpha controls the
    family-wise error at alpha. NaNs pass through and do not count towards m.
    """
    p = np.asarray(pvalues, np.float64)
    flat = p.ravel()
    if np.any((flat < 0) | (flat > 1)):
        raise ValueError(f"p-values must lie in [0, 1], got {flat[(flat < 0) | (flat > 1)]}")
    idx = np.flatnonzero(~np.isnan(flat))
    order = idx[np.argsort(flat[idx], kind="stable")]
    m = order.size
    out = flat.copy()
    out[order] = np.minimum(1.0, np.maximum.accumulate((m - np.arange(m)) * flat[order]))
    return out.reshape(p.shape)


# --------------------------------------------------------------------------- A/A placebo

def placebo_pairs(values_by_seed, disjoint: bool = False):
    """A/A placebo: pair seed i of one strategy with seed i + 1 of the same strategy (cyclic).

    values_by_seed: (S, ...) array, a sequence in seed order, or a mapping seed -> value (sorted
    by seed); the values may be numbers, arrays or whole histories. Returns (a, b) with
    b[i] = a[(i + 1) % S]: an array or numbers as float arrays, anything else as lists. Whatever the
    table computes for a strategy pair (a per-seed ratio, a test, an effect size), computed on
    these, shows what seed-to-seed variation alone produces under the same design.

    The cyclic pairs overlap (every seed is in two), and the differences of a plain per-seed
    value sum to zero around the cycle, so a test on them is conservative; the placebo row is
    for reading effect sizes and ratios. disjoint=True pairs (0, 1), (2, 3), ... instead:
    S // 2 independent pairs, on which the paired test keeps its level.
    """
    if isinstance(values_by_seed, Mapping):
        values_by_seed = [values_by_seed[k] for k in sorted(values_by_seed)]
    numeric = isinstance(values_by_seed, np.ndarray) or all(
        isinstance(v, numbers.Real) for v in values_by_seed)
    items = np.asarray(values_by_seed, np.float64) if numeric else list(values_by_seed)
    s = len(items)
    if s < 2:
        raise ValueError(f"an A/A placebo needs at least 2 seeds, got {s}")
    first = np.arange(0, s - 1, 2) if disjoint else np.arange(s)
    second = (first + 1) % s
    if numeric:
        return items[first], items[second]
    return [items[i] for i in first], [items[i] for i in second]


# --------------------------------------------------------------------------- runtimes

def _series(x, name: str) -> list[np.ndarray]:
    rows = [np.asarray(v, np.float64) for v in x]
    if any(v.ndim != 1 for v in rows):
        raise ValueError(f"{name} must be one 1-D series per seed, (S, G) or a list of (G_s,)")
    return rows


def runtime_to_target(series, target, cost=None) -> np.ndarray:
    """First point at which each seed's series is <= target: (S,), inf if never.

    series: (S, G) per-generation values of a minimised quantity (for a maximised one such as
    hypervolume, pass -series and -target), or a list of (G_s,); target: scalar or (S,), one per
    seed; cost: like series, cumulative evaluations (or wall seconds) at each generation, or None
    for the generation index (0 = the initial population). NaN never meets the target.
    """
    rows = _series(series, "series")
    targets = np.broadcast_to(np.asarray(target, np.float64), (len(rows),))
    if cost is None:
        costs = [np.arange(v.size, dtype=np.float64) for v in rows]
    else:
        costs = _series(cost, "cost")
    out = np.full(len(rows), np.inf)
    for s, (v, c, t) in enumerate(zip(rows, costs, targets)):
        if c.shape != v.shape:
            raise ValueError(f"cost of seed {s} has shape {c.shape}, its series {v.shape}")
        hit = np.flatnonzero(v <= t)
        if hit.size:
            out[s] = c[hit[0]]
    return out


def ecdf(runtimes, grid) -> np.ndarray:
    """Share of seeds whose runtime is <= each budget: runtimes (S,) (inf: never; NaN counts as
    never), grid (B,) budgets -> (B,) in [0, 1], nondecreasing along an increasing grid."""
    r = _vector(runtimes, "runtimes")
    g = np.asarray(grid, np.float64)
    if r.size == 0:
        return np.full(g.shape, np.nan)
    return np.mean(r[None, :] <= g.reshape(-1, 1), axis=1).reshape(g.shape)


# --------------------------------------------------------------------------- anytime curves

def interpolate_to_grid(evals, values, grid) -> np.ndarray:
    """Put seeds with different evaluation counts on one axis: (S, B).

    evals: (S, G) cumulative evaluations (simulations) at each generation, nondecreasing per
    seed, or a list of (G_s,); values: the per-generation value, same shapes; grid: (B,)
    budgets. A step function: out[s, b] = the value after the last generation completed within
    grid[b] evaluations, NaN before the first (the initial population) is complete.
    """
    ev, va = _series(evals, "evals"), _series(values, "values")
    g = np.asarray(grid, np.float64).ravel()
    if len(ev) != len(va):
        raise ValueError(f"evals has {len(ev)} seeds, values {len(va)}")
    out = np.full((len(ev), g.size), np.nan)
    for s, (e, v) in enumerate(zip(ev, va)):
        if e.shape != v.shape:
            raise ValueError(f"seed {s}: evals {e.shape} and values {v.shape} differ")
        if np.any(np.diff(e) < 0):
            raise ValueError(f"evals of seed {s} must be nondecreasing (cumulative)")
        i = np.searchsorted(e, g, side="right") - 1
        out[s] = np.where(i >= 0, v[np.maximum(i, 0)], np.nan)
    return out


class Band(NamedTuple):
    median: np.ndarray  # (G,) median over seeds
    lo: np.ndarray  # (G,) lower percentile of the bootstrapped median
    hi: np.ndarray  # (G,) upper percentile


def bootstrap_band(curves, q=(0.025, 0.975), *, n_boot: int = 2000, seed=0) -> Band:
    """Median curve over seeds with a percentile-bootstrap band of the median (Efron &
    Tibshirani 1993, ch. 13).

    curves: (S, G), e.g. `interpolate_to_grid` output; seeds are resampled with replacement
    n_boot times and the band is the q quantiles, per grid point, of the resampled medians
    (order statistics, so infinite values stay infinite). NaNs are left out of each median; a
    column with no value is NaN. seed: int or numpy Generator, so the band is reproducible.
    """
    C = np.asarray(curves, np.float64)
    if C.ndim != 2 or C.shape[0] == 0:
        raise ValueError(f"curves must have shape (S, G) with S >= 1, got {C.shape}")
    lo_q, hi_q = q
    if not 0 <= lo_q <= hi_q <= 1:
        raise ValueError(f"q must be two quantiles 0 <= lo <= hi <= 1, got {q}")
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, C.shape[0], size=(n_boot, C.shape[0]))
    with warnings.catch_warnings():  # all-NaN columns are expected before a seed's first point
        warnings.simplefilter("ignore", RuntimeWarning)
        med = np.nanmedian(C, axis=0)
        boot = np.nanmedian(C[idx], axis=1)  # (n_boot, G)
        lo, hi = np.nanquantile(boot, [lo_q, hi_q], axis=0, method="inverted_cdf")
    return Band(med, lo, hi)
