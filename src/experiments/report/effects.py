"""Effect sizes and power: A12 with a seeded bootstrap interval, the smallest A12 a test sees.

Every random draw here comes from ``numpy.random.default_rng(SEED)`` made afresh for each
call, so a value depends only on its own samples, never on the order of the report's rows.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache

import numpy as np
from scipy.stats import norm, rankdata

from .exact import _no_tie_critical

SEED = 20041  # the report's one fixed seed (bootstrap resamples, power simulations)
BOOTSTRAP = 2000  # resamples of the A12 interval
POWER_SIMULATIONS = 4000  # fewer (at least 500) for large samples: 2e6 values in all
POWER = 0.8


def a12(x: Sequence[float], y: Sequence[float]) -> float:
    """Vargha-Delaney A12: P(X > Y) + 0.5 P(X = Y) over all pairs (nan if a sample is empty)."""
    xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if not len(xa) or not len(ya):
        return math.nan
    # via ranks, O((n + m) log(n + m)): the rank sum of x less its minimum is the pair count
    ranks = rankdata(np.concatenate([xa, ya]))
    u = ranks[:len(xa)].sum() - len(xa) * (len(xa) + 1) / 2
    return float(u / (len(xa) * len(ya)))


def _resample_counts(rng: np.random.Generator, n: int, resamples: int) -> np.ndarray:
    """(resamples, n) counts: how often each of n values is drawn in n draws with replacement."""
    draws = rng.integers(0, n, size=(resamples, n))
    flat = (draws + n * np.arange(resamples)[:, None]).ravel()
    return np.bincount(flat, minlength=resamples * n).reshape(resamples, n).astype(float)


def a12_interval(x: Sequence[float], y: Sequence[float], level: float = 0.95,
                 resamples: int = BOOTSTRAP) -> tuple[float, float]:
    """Percentile bootstrap interval of A12, x and y resampled independently (seeded).

    A resample draws n values of x and m of y with replacement (as counts per value); its
    A12 is sum_i c_i (C_y(< x_i) + C_y(= x_i) / 2) / (n m), with C_y the resampled y counts
    below and at x_i, read from cumulative sums over the sorted y: O(B (n + m)).
    """
    xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    n, m = len(xa), len(ya)
    if not n or not m:
        return math.nan, math.nan
    rng = np.random.default_rng(SEED)
    wx = _resample_counts(rng, n, resamples)
    wy = _resample_counts(rng, m, resamples)
    order = np.argsort(ya, kind="stable")
    ys = ya[order]
    cum = np.zeros((resamples, m + 1))
    np.cumsum(wy[:, order], axis=1, out=cum[:, 1:])
    below = np.searchsorted(ys, xa, side="left")
    upto = np.searchsorted(ys, xa, side="right")
    less, equal = cum[:, below], cum[:, upto] - cum[:, below]
    values = (wx * (less + 0.5 * equal)).sum(axis=1) / (n * m)
    tail = (1.0 - level) / 2.0
    low, high = np.quantile(values, [tail, 1.0 - tail])
    return float(low), float(high)


class _Simulated:
    """Seeded normal samples for the power of n against m values, y sorted once per row."""

    def __init__(self, n: int, m: int, sims: int) -> None:
        rng = np.random.default_rng(SEED)
        self.n, self.m, self.sims = n, m, sims
        self.z_x = rng.standard_normal((sims, n))
        z_y = np.sort(rng.standard_normal((sims, m)), axis=1)
        # rows apart by more than any value (|z| < 40 always), so one searchsorted serves all
        self.offset = 100.0 * np.arange(sims)[:, None]
        self.y_flat = (z_y + self.offset).ravel()

    def power(self, shift: float, k: int) -> float:
        """Fraction of samples (x = z_x + shift) where U <= k - 1 or U >= nm - k + 1."""
        pos = np.searchsorted(self.y_flat, (self.z_x + shift + self.offset).ravel())
        below = pos.reshape(self.sims, self.n) - self.m * np.arange(self.sims)[:, None]
        u = below.sum(axis=1)  # pairs with x > y (no ties: continuous draws)
        return float(np.mean((u <= k - 1) | (u >= self.n * self.m - k + 1)))


@lru_cache(maxsize=64)
def detectable_a12(n: int, m: int, alpha: float, power: float = POWER) -> float:
    """The smallest A12 (> 0.5) that a two-sided Mann-Whitney test of n against m values at
    level ``alpha`` detects with probability ``power``, under a normal location shift
    (A12 = Phi(shift / sqrt(2))), from seeded simulations with the test's exact critical
    value. nan when the level is below the smallest attainable p (no effect is detectable).
    """
    if n < 1 or m < 1 or not alpha > 0:
        return math.nan
    k = _no_tie_critical(n, m, alpha)
    if k is None:
        return math.nan
    sim = _Simulated(n, m, max(500, min(POWER_SIMULATIONS, 2_000_000 // (n + m))))
    lo, hi = 0.5, 1.0 - 1e-9
    if sim.power(math.sqrt(2) * norm.ppf(hi), k) < power:
        return math.nan
    for _ in range(30):  # bisection on A12 to 5e-4 (common random numbers)
        mid = (lo + hi) / 2
        if sim.power(math.sqrt(2) * norm.ppf(mid), k) >= power:
            hi = mid
        else:
            lo = mid
        if hi - lo < 5e-4:
            break
    return float(hi)
