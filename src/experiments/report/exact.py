"""Exact rank tests: Mann-Whitney (ties included), Hodges-Lehmann intervals, TOST, signed ranks.

The null distribution of a rank sum is counted, not approximated: with midranks doubled to
integers, a dynamic programme over the pooled values counts the subsets of each size with
each rank sum. For two samples without ties that is the exact Mann-Whitney distribution;
with ties it is the exact conditional permutation distribution (every assignment of the
pooled values to the two samples equally likely), so no random permutations and no seed
are needed. The signed-rank test counts sign flips the same way. Where the count would be
too large (``EXACT_LIMIT`` cells) the normal approximation with tie correction is used and
the returned ``test`` label says so.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.stats import norm, rankdata

# the counting's cost: values x table cells (about 0.1 s at the limit: 60 against 60 runs);
# above it the normal approximation
EXACT_LIMIT = 100_000_000
EXACT = "exact Mann-Whitney"
PERMUTATION = "exact permutation (ties)"
NORMAL = "normal approximation"
SIGNED_EXACT = "exact signed-rank"
SIGNED_NORMAL = "signed-rank, normal approximation"


def _subset_sum_counts(doubled: tuple[int, ...], size: int | None) -> np.ndarray:
    """Counts of subsets by the sum of their (doubled) ranks.

    ``size`` given: counts of subsets of exactly that size, shape (sum + 1,); None: of any
    size (the sign flips of a signed-rank test). float64 counts: exact up to 2**53, and the
    ratios the p values need are exact to rounding beyond that.
    """
    total = sum(doubled)
    if size is None:
        c = np.zeros(total + 1)
        c[0] = 1.0
        for r in doubled:
            if r:
                c[r:] = c[r:] + c[:-r].copy()
            else:
                c = 2 * c
        return c
    c = np.zeros((size + 1, total + 1))
    c[0, 0] = 1.0
    for r in doubled:
        # k from high to low: each value joins a subset at most once
        c[1:, r:] += c[:-1, :total + 1 - r].copy() if r else c[:-1].copy()
    return c[size]


@lru_cache(maxsize=256)
def _rank_sum_distribution(doubled: tuple[int, ...], size: int) -> np.ndarray:
    counts = _subset_sum_counts(doubled, size)
    return counts / counts.sum()


def _doubled_ranks(pooled: np.ndarray) -> tuple[tuple[int, ...], np.ndarray]:
    ranks = rankdata(pooled)  # midranks: integers or halves
    doubled = np.rint(2 * ranks).astype(np.int64)
    return tuple(sorted(doubled.tolist())), doubled


def _feasible(n_total: int, size: int) -> bool:
    return n_total * (size + 1) * (n_total * (n_total + 1) + 1) <= EXACT_LIMIT


@dataclass(frozen=True)
class RankTest:
    """Two-sample test of x (the algorithm) against y: U counts pairs x > y (+ 1/2 ties)."""

    u: float
    p_two_sided: float
    p_greater: float  # H1: x tends to be larger
    p_less: float
    test: str


def mann_whitney(x: Sequence[float], y: Sequence[float]) -> RankTest:
    """Mann-Whitney U of x against y with exact p values (see the module docstring).

    Two-sided p = min(1, 2 min(P(U >= u), P(U <= u))), the convention of scipy's exact
    method and of scipy.stats.permutation_test. Empty samples give nan.
    """
    xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    n, m = len(xa), len(ya)
    if not n or not m:
        return RankTest(math.nan, math.nan, math.nan, math.nan, "")
    pooled = np.concatenate([xa, ya])
    key, doubled = _doubled_ranks(pooled)
    u = (doubled[:n].sum() / 2.0) - n * (n + 1) / 2.0
    ties = len(set(key)) < len(key)
    small = min(n, m)
    if _feasible(n + m, small):
        dist = _rank_sum_distribution(key, small)
        # the rank sum of the smaller sample, doubled, as an index into dist
        s = int(doubled[:n].sum()) if small == n else int(doubled[n:].sum())
        ge, le = float(dist[s:].sum()), float(dist[:s + 1].sum())
        if small != n:  # larger y rank sum means smaller x values
            ge, le = le, ge
        test = PERMUTATION if ties else EXACT
    else:
        mu = n * m / 2.0
        _, counts = np.unique(pooled, return_counts=True)
        var = n * m / 12.0 * ((n + m + 1) - (counts ** 3 - counts).sum()
                              / ((n + m) * (n + m - 1)))
        if var <= 0:
            ge = le = 1.0
        else:
            sd = math.sqrt(var)
            ge = float(norm.sf((u - mu - 0.5) / sd))
            le = float(norm.cdf((u - mu + 0.5) / sd))
        test = NORMAL
    two = min(1.0, 2.0 * min(ge, le))
    return RankTest(float(u), two, min(1.0, ge), min(1.0, le), test)


def _no_tie_critical(n: int, m: int, alpha: float) -> int | None:
    """The largest k with P(U <= k - 1) <= alpha / 2 under the exact no-tie null, or None."""
    if _feasible(n + m, min(n, m)):
        small = min(n, m)
        dist = _rank_sum_distribution(tuple(range(2, 2 * (n + m) + 1, 2)), small)
        base = small * (small + 1)  # doubled minimal rank sum: U = 0 there
        cdf = np.cumsum(dist[base::2])  # P(U <= k) for k = 0, 1, ...
        k = int(np.searchsorted(cdf, alpha / 2.0, side="right"))
        return k if k >= 1 else None
    z = norm.ppf(1 - alpha / 2.0)
    k = int(math.floor(n * m / 2.0 - z * math.sqrt(n * m * (n + m + 1) / 12.0)))
    return k if k >= 1 else None


@dataclass(frozen=True)
class Shift:
    """Hodges-Lehmann shift of x against y with its distribution-free interval."""

    estimate: float
    low: float
    high: float


def hodges_lehmann(x: Sequence[float], y: Sequence[float], alpha: float = 0.05) -> Shift:
    """Median of the n*m differences x_i - y_j and the Moses interval [D(k), D(nm+1-k)].

    k is the exact no-tie Mann-Whitney critical value (``_no_tie_critical``), so the
    interval covers the true shift with probability >= 1 - alpha for continuous data.
    Where no k exists (too few values for that level) the interval is (-inf, inf).
    """
    xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if not len(xa) or not len(ya):
        return Shift(math.nan, math.nan, math.nan)
    d = np.sort((xa[:, None] - ya[None, :]).ravel())
    est = float(np.median(d))
    k = _no_tie_critical(len(xa), len(ya), alpha)
    if k is None:
        return Shift(est, -math.inf, math.inf)
    return Shift(est, float(d[k - 1]), float(d[len(d) - k]))


def tost(x: Sequence[float], y: Sequence[float], margin: float) -> float:
    """p of two one-sided Mann-Whitney tests that the shift of x against y is inside
    (-margin, margin): max(p of x vs y - margin "greater", p of x vs y + margin "less")."""
    xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if not len(xa) or not len(ya) or not margin > 0 or not math.isfinite(margin):
        return math.nan
    return max(mann_whitney(xa, ya - margin).p_greater, mann_whitney(xa, ya + margin).p_less)


@dataclass(frozen=True)
class SignedRank:
    """Wilcoxon signed-rank test of paired differences (zeros dropped, as scipy's "wilcox")."""

    statistic: float  # sum of the ranks of the positive differences
    p: float
    n: int  # differences that are not zero
    test: str


def wilcoxon(d: Sequence[float]) -> SignedRank:
    """Two-sided signed-rank test of ``d`` (exact sign-flip count, ties by midranks)."""
    da = np.asarray(d, dtype=float)
    da = da[np.isfinite(da) & (da != 0)]
    n = len(da)
    if not n:
        return SignedRank(math.nan, math.nan, 0, "")
    ranks = rankdata(np.abs(da))
    doubled = np.rint(2 * ranks).astype(np.int64)
    t_plus = float(ranks[da > 0].sum())
    s = int(doubled[da > 0].sum())
    total = int(doubled.sum())
    if (total + 1) * n <= EXACT_LIMIT:  # one row per value: n x (sum + 1)
        counts = _subset_sum_counts(tuple(sorted(doubled.tolist())), None)
        dist = counts / counts.sum()
        ge, le = float(dist[s:].sum()), float(dist[:s + 1].sum())
        test = SIGNED_EXACT
    else:
        mu = n * (n + 1) / 4.0
        _, c = np.unique(np.abs(da), return_counts=True)
        sd = math.sqrt(n * (n + 1) * (2 * n + 1) / 24.0 - (c ** 3 - c).sum() / 48.0)
        ge = float(norm.sf((t_plus - mu - 0.5) / sd))
        le = float(norm.cdf((t_plus - mu + 0.5) / sd))
        test = SIGNED_NORMAL
    return SignedRank(t_plus, min(1.0, 2.0 * min(ge, le)), n, test)


@lru_cache(maxsize=256)  # the null distribution depends on n only: counted once per n
def _signed_rank_critical(n: int, alpha: float) -> int | None:
    """The largest k with P(T+ <= k - 1) <= alpha / 2 under the exact no-tie signed-rank null."""
    counts = _subset_sum_counts(tuple(range(2, 2 * n + 1, 2)), None)  # doubled ranks 1..n
    cdf = np.cumsum(counts[::2] / counts.sum())  # P(T+ <= t) for t = 0, 1, ...
    k = int(np.searchsorted(cdf, alpha / 2.0, side="right"))
    return k if k >= 1 else None


def paired_shift(d: Sequence[float], alpha: float = 0.05) -> Shift:
    """Hodges-Lehmann estimate of paired differences ``d`` (the median of the Walsh averages
    (d_i + d_j) / 2, i <= j) and Tukey's interval [W(k), W(N + 1 - k)], N = n (n + 1) / 2,
    with k the exact no-tie signed-rank critical value: it covers the centre of a symmetric
    distribution with probability >= 1 - alpha. (-inf, inf) where no k exists."""
    da = np.asarray(d, dtype=float)
    da = da[np.isfinite(da)]
    n = len(da)
    if not n:
        return Shift(math.nan, math.nan, math.nan)
    i, j = np.triu_indices(n)
    w = np.sort((da[i] + da[j]) / 2.0)
    est = float(np.median(w))
    k = _signed_rank_critical(n, alpha)
    if k is None:
        return Shift(est, -math.inf, math.inf)
    return Shift(est, float(w[k - 1]), float(w[len(w) - k]))


def smallest_p(n: int, m: int) -> float:
    """The smallest two-sided exact p of n against m values (complete separation)."""
    if not n or not m:
        return math.nan
    # int / int is correctly rounded (the same bits everywhere), also for a C(n + m, n)
    # beyond a float's range, where the quotient underflows to 0
    return min(1.0, 2 / math.comb(n + m, n))
