"""Equivalence of two strategies over paired seeds (docs/experiments.md): a percentile-bootstrap
interval of the paired median difference and the two one-sided tests (TOST) against margins fixed
before the data.

Non-significance of a difference test is not evidence of equivalence: a test with ten seeds
misses most moderate differences. Equivalence is claimed only where both one-sided tests reject,
i.e. the data place the location of the paired differences inside (lower, upper) (Schuirmann
1987; the signed-rank form: Wellek 2010, ch. 5). Host code over numpy arrays, S = seeds.

- `log_ratio`: per-seed log(a / b) of two costs, the scale of a cost margin;
- `bootstrap_interval`: percentile bootstrap of the median of the paired differences (Efron &
  Tibshirani 1993, ch. 13), pairs resampled together, seeded;
- `tost`: two exact one-sided Wilcoxon signed-rank tests on the shifted differences;
- `equivalence`: both, as one `Equivalence` record.

Margins, stated in advance: a cost within ±25 % (`COST_MARGIN`: the log-ratio within
±log 1.25, i.e. the ratio within [0.8, 1.25]) and a normalised hypervolume within ±0.02
(`HV_MARGIN`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from trgo_jax.study.analyse.stats import bootstrap_band, wilcoxon_paired

__all__ = ["COST_MARGIN", "HV_MARGIN", "ALPHA", "Equivalence", "log_ratio", "bootstrap_interval", "tost",
           "equivalence"]

COST_MARGIN = math.log(1.25)  # |log(cost ratio)| below it: within ±25 %
HV_MARGIN = 0.02  # |difference of normalised hypervolume| below it
ALPHA = 0.05


class Equivalence(NamedTuple):
    scale: str  # "log-ratio" (costs) or "difference" (hypervolume)
    estimate: float  # median over seeds of the paired differences d
    lo: float  # 2.5th percentile of the bootstrapped median
    hi: float  # 97.5th percentile
    lower: float  # margins: equivalence means the location of d lies in (lower, upper)
    upper: float
    p_lower: float  # one-sided signed-rank p of H0: location <= lower
    p_upper: float  # one-sided signed-rank p of H0: location >= upper
    p_tost: float  # max(p_lower, p_upper)
    n: int  # pairs with a defined difference
    equivalent: bool  # p_tost <= ALPHA


def log_ratio(a, b) -> np.ndarray:
    """log(a / b) per seed, a and b (S,) costs >= 0 (evaluations, seconds; inf: never reached).

    Equal costs give 0 (both 0 included); a cost of 0 against a positive one gives -inf, a
    censored cost (inf) against a finite one +inf: legitimate extreme values, which a rank test
    ranks beyond every finite one. Censored on both sides (or a NaN) gives NaN: no ratio, the
    pair is left out of the interval and the TOST.
    """
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    for name, x in (("a", a), ("b", b)):
        if np.any(x < 0):
            raise ValueError(f"{name} must hold costs >= 0 (inf: never reached), got {x[x < 0]}")
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.log(a / b)
    both_inf = np.isinf(a) & np.isinf(b)
    return np.where((a == b) & ~both_inf, 0.0, np.where(both_inf, np.nan, d))


def bootstrap_interval(d, q=(0.025, 0.975), *, n_boot: int = 2000, seed=0) -> tuple[float, float, float]:
    """(median, lo, hi) of the paired differences d (S,): the median over seeds and the q
    percentiles of the medians of n_boot resamples of the seeds with replacement (percentile
    bootstrap; the pairs were reduced to d first, so they are resampled together). NaNs are
    left out; infinities stay values (order statistics), and a median between -inf and +inf is
    undefined (NaN), left out of the percentiles. All NaN if no difference is defined.
    seed: int or numpy Generator, so the interval is reproducible."""
    d = np.asarray(d, np.float64).ravel()
    d = d[~np.isnan(d)]
    if d.size == 0:
        return math.nan, math.nan, math.nan
    with np.errstate(invalid="ignore"):  # -inf and +inf in the middle: NaN, as documented
        band = bootstrap_band(d[:, None], q=q, n_boot=n_boot, seed=seed)
        return float(np.median(d)), float(band.lo[0]), float(band.hi[0])


def tost(d, lower: float, upper: float) -> tuple[float, float]:
    """(p_lower, p_upper) of the two one-sided exact Wilcoxon signed-rank tests (Schuirmann
    1987) on the paired differences d (S,): H0 location <= lower against "greater" on d - lower,
    and H0 location >= upper against "less" on d - upper. Equivalence at level alpha: both <=
    alpha, i.e. max(p_lower, p_upper) <= alpha. NaNs are dropped; a difference exactly at a
    margin is a zero of that test, dropped as zeros are (`wilcoxon_paired`, zero_method
    "wilcox")."""
    if not lower < upper:
        raise ValueError(f"the margins must satisfy lower < upper, got lower={lower}, upper={upper}")
    d = np.asarray(d, np.float64).ravel()
    d = d[~np.isnan(d)]
    p_lower = wilcoxon_paired(d, lower, alternative="greater").pvalue
    p_upper = wilcoxon_paired(d, upper, alternative="less").pvalue
    return p_lower, p_upper


def equivalence(d, margin: float, scale: str, *, n_boot: int = 2000, seed=0,
                alpha: float = ALPHA) -> Equivalence:
    """`bootstrap_interval` and `tost` of the paired differences d (S,) with the symmetric
    margins (-margin, margin); scale names what d is ("log-ratio" of costs, `log_ratio`, or
    "difference" of normalised hypervolumes)."""
    if scale not in ("log-ratio", "difference"):
        raise ValueError(f"scale must be 'log-ratio' or 'difference', got {scale!r}")
    if not margin > 0:
        raise ValueError(f"margin must be > 0, got {margin}")
    d = np.asarray(d, np.float64).ravel()
    est, lo, hi = bootstrap_interval(d, n_boot=n_boot, seed=seed)
    p_lo, p_hi = tost(d, -margin, margin)
    p = max(p_lo, p_hi)
    return Equivalence(scale, est, lo, hi, -margin, margin, p_lo, p_hi, p, int(np.sum(~np.isnan(d))),
                       bool(p <= alpha))
