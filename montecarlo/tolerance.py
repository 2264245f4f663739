"""Order-statistic (Wilks) tolerance bounds and requirement verdicts from a campaign's runs.

A requirement says that a per-run quantity ``x`` (a column of ``runs.parquet``) stays on one
side of a limit ``L`` in a fraction ``p`` (the *coverage*, e.g. 0.99) of all flights, shown
with confidence ``C`` (e.g. 0.95). Nothing is assumed about the distribution of ``x``: the
bounds are order statistics of the ``n`` runs (Wilks 1941; NASA/TP-2010-216447, Hanson,
Beard et al., "Nonparametric tolerance limits"; Guba, Makai & Pal 2003).

**Upper tolerance bound.** With ``x_(1) >= x_(2) >= ...`` the runs sorted from the largest,
the ``r``-th largest ``x_(r)`` exceeds the ``p``-quantile of ``x`` unless fewer than ``r`` of
the ``n`` runs lie above that quantile, so

    P(x_(r) >= x_p) = P(Y >= r),   Y ~ Binomial(n, 1 - p)                        (W1)

and ``x_(r)`` is a ``(p, C)`` upper tolerance bound when ``P(Y >= r) >= C``. The report uses
the largest such rank (the tightest bound the runs give); ``r = 1`` (the maximum) needs
``1 - p^n >= C``, i.e. ``n >= ln(1 - C) / ln p``: 59 runs for 95 %/95 %, 299 for 99 %/95 %.
A lower bound is the mirror image (the ``r``-th smallest). The two-sided interval
``[x_(r) smallest, x_(r) largest]`` has coverage ``Beta(n - 2r + 1, 2r)`` distributed, so its
confidence is ``P(Y >= 2r)``: 93 runs for 95 %/95 % with the extremes (``r = 1``).

**Verdict** (requirement ``x <= L``; ``x >= L`` mirrored). ``k`` runs violate it (``x > L``;
a run whose quantity is missing or non-finite, e.g. a failed flight, counts as violating).

* **met**: the ``(p, C)`` upper tolerance bound is within the limit, ``x_(r) <= L``, which is
  ``k < r`` (W1). This is the same statement as "the one-sided Clopper-Pearson upper bound
  of the violation probability ``k / n`` is at most ``1 - p``": ``P(Y <= k) <= 1 - C``.
* **failed**: shown not met at confidence ``C``: the lower confidence bound of the
  ``p``-quantile is beyond the limit, i.e. ``P(Y >= k) <= 1 - C`` (the exact one-sided lower
  bound of the violation probability exceeds ``1 - p``).
* **not shown**: neither (too few runs, or a violation rate near ``1 - p``).

Pure functions of integers and arrays (scipy's binomial distribution); the campaign's
stopping rule (:mod:`montecarlo.stopping`) and the report both use them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

MET = "met"
FAILED = "failed"
NOT_SHOWN = "not shown"


def _binom():
    """scipy's binomial distribution, imported on first use: ``scipy.stats`` takes ~0.4 s to
    import, and every campaign process imports this module (the campaign workers and a
    campaign without a requirement or stopping rule never call it)."""
    from scipy.stats import binom

    return binom


def _check(p: float, c: float) -> None:
    if not (0.0 < p < 1.0) or not (0.0 < c < 1.0):
        raise ValueError(f"coverage and confidence must be in (0, 1), got {p!r}, {c!r}")


def wilks_confidence(n: int, rank: int, coverage: float) -> float:
    """Confidence that the ``rank``-th largest of ``n`` runs bounds the ``coverage`` quantile (W1)."""
    if rank < 1 or rank > n:
        return 0.0
    return float(_binom().sf(rank - 1, n, 1.0 - coverage))


def wilks_rank(n: int, coverage: float, confidence: float) -> int:
    """Largest rank ``r`` (1 = the extreme) whose order statistic is a ``(coverage,
    confidence)`` one-sided tolerance bound among ``n`` runs; 0 when ``n`` is too small."""
    _check(coverage, confidence)
    if n < 1:
        return 0
    # P(Y >= r) decreases with r: the largest r with P(Y >= r) >= C, Y ~ Binomial(n, 1 - p)
    r = int(_binom().isf(confidence, n, 1.0 - coverage))  # ~ the (1 - C) quantile of Y
    r = max(min(r + 2, n), 0)
    while r > 0 and wilks_confidence(n, r, coverage) < confidence:
        r -= 1
    return r


def wilks_runs(coverage: float, confidence: float, rank: int = 1, two_sided: bool = False) -> int:
    """Smallest ``n`` whose ``rank``-th extreme (each end, ``two_sided``) is a ``(coverage,
    confidence)`` tolerance bound (interval): ``P(Y >= rank)`` (``P(Y >= 2 rank)``) ``>= C``."""
    _check(coverage, confidence)
    need = 2 * rank if two_sided else rank
    n = need
    while wilks_confidence(n, need, coverage) < confidence:
        n = n * 2 if n < 16 else int(n * 1.25) + 1
    lo = need  # bisect down to the smallest n that works (confidence increases with n)
    while lo < n:
        mid = (lo + n) // 2
        if wilks_confidence(mid, need, coverage) >= confidence:
            n = mid
        else:
            lo = mid + 1
    return n


@dataclass(frozen=True)
class Verdict:
    """One requirement on one model's runs."""

    n: int  #: runs judged
    violations: int  #: runs beyond the limit (or without a finite value)
    rank: int  #: Wilks rank r of the tolerance bound (0: n too small for any bound)
    bound: float  #: the (coverage, confidence) tolerance bound x_(r) (NaN when rank is 0)
    verdict: str  #: "met", "failed" or "not shown"
    runs_to_show: int  #: runs needed to show it met if no further run violates it


def verdict(values, limit: float, sense: str, coverage: float, confidence: float) -> Verdict:
    """Judge ``x <= limit`` (``sense="max"``) or ``x >= limit`` (``"min"``) over ``values``."""
    _check(coverage, confidence)
    if sense not in ("max", "min"):
        raise ValueError(f"sense must be 'max' or 'min', got {sense!r}")
    x = np.asarray(values, dtype=float)
    n = int(len(x))
    s = 1.0 if sense == "max" else -1.0
    y = s * x  # judge y <= s * limit
    finite = np.isfinite(y)
    k = int(np.count_nonzero(~finite | (y > s * limit)))
    r = wilks_rank(n, coverage, confidence)
    bound = math.nan
    if r >= 1:
        ordered = np.sort(np.where(finite, y, np.inf))[::-1]
        bound = float(s * ordered[r - 1])
    if r >= 1 and k < r:
        v = MET
    elif n and float(_binom().sf(k - 1, n, 1.0 - coverage)) <= 1.0 - confidence:
        v = FAILED  # P(Y >= k) <= 1 - C
    else:
        v = NOT_SHOWN
    return Verdict(n, k, r, bound, v, wilks_runs(coverage, confidence, rank=k + 1))
