"""Tests across problems: each algorithm against the baseline over every arena x budget x ...

A problem is one group of the sweep (the config keys that vary apart from the seed); its
value for an algorithm is the median over the seeds (for the success-only metrics, of the
runs that reached the goal). The comparison uses the relative difference per problem,
(median - baseline median) / |baseline median|, so that problems of different scale weigh
the same. Two tests: the Wilcoxon signed-rank test (exact, experiments.report.exact) and
the Bayesian signed-rank test of Benavoli et al. (2014) with a region of practical
equivalence (ROPE) of +-``rope``, computed as baycomp's SignedRankTest does (prior 0.5 on a
pseudo-difference of 0, 50,000 Dirichlet samples from ``numpy.random.RandomState(SEED)``),
vectorised; tests/test_stats_across.py checks it against baycomp itself.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd

from .exact import wilcoxon
from .stats import SUCCESS

SEED = 0
SAMPLES = 50_000
PRIOR = 0.5
COLUMNS = ("metric", "algorithm", "baseline", "problems", "median_rel_diff_pct",
           "wilcoxon_t_plus", "wilcoxon_p", "test", "rope_pct", "p_lower", "p_rope",
           "p_higher")


def problem_medians(frame: pd.DataFrame, metrics: Sequence[str], group_keys: Sequence[str],
                    all_runs: Sequence[str] = ()) -> pd.DataFrame:
    """One row per problem and algorithm: the median over seeds of each metric."""
    out = []
    keys = list(group_keys)
    for metric in metrics:
        data = frame if metric in all_runs else frame[frame[SUCCESS] == 1]
        med = (data.groupby([*keys, "algorithm"], sort=False, dropna=False)[metric]
               .median().rename("value").reset_index())
        med["metric"] = metric
        out.append(med)
    if not out:
        return pd.DataFrame(columns=[*keys, "algorithm", "value", "metric"])
    return pd.concat(out, ignore_index=True)


def relative_differences(medians: pd.DataFrame, metric: str, algorithm: str, baseline: str,
                         group_keys: Sequence[str]) -> np.ndarray:
    """(algorithm - baseline) / |baseline| per problem where both have a finite median."""
    keys = list(group_keys)
    m = medians[medians["metric"] == metric]
    a = m[m["algorithm"] == algorithm].set_index(keys)["value"]
    b = m[m["algorithm"] == baseline].set_index(keys)["value"]
    both = a.index.intersection(b.index)
    av, bv = a.loc[both].to_numpy(float), b.loc[both].to_numpy(float)
    ok = np.isfinite(av) & np.isfinite(bv) & (bv != 0)
    return (av[ok] - bv[ok]) / np.abs(bv[ok])


def bayesian_signed_rank(d: Sequence[float], rope: float, *, prior: float = PRIOR,
                         samples: int = SAMPLES, seed: int = SEED) -> tuple[float, float, float]:
    """(P(lower), P(rope), P(higher)): the share of posterior samples in which each region
    is the most probable, for differences ``d`` (algorithm - baseline).

    As baycomp.SignedRankTest: the differences get a pseudo-observation 0 with weight
    ``prior``; each sample draws Dirichlet weights w and sums w_i w_j over the pairs whose
    Walsh sum d_i + d_j is below -2 rope (lower) or above 2 rope (higher), ties counting half.
    """
    da = np.concatenate([[0.0], np.asarray(d, dtype=float)])
    sums = da[:, None] + da[None, :]

    def heaviside(a: np.ndarray, thresh: float) -> np.ndarray:
        return (a > thresh).astype(float) + 0.5 * (a == thresh).astype(float)

    weights = np.ones(len(da))
    weights[0] = prior
    w = np.random.RandomState(seed).dirichlet(weights, samples)
    if rope > 0:
        below, above = heaviside(-sums, 2 * rope), heaviside(sums, 2 * rope)
    else:
        above = heaviside(sums, 0.0)
        below = 1.0 - above
    p_low = np.einsum("si,ij,sj->s", w, below, w)
    p_high = np.einsum("si,ij,sj->s", w, above, w)
    if rope > 0:
        table = np.stack([p_low, 1.0 - p_low - p_high, p_high], axis=1)
        winners = np.bincount(np.argmax(table, axis=1), minlength=3) / samples
        return float(winners[0]), float(winners[1]), float(winners[2])
    table = np.stack([1.0 - p_high, p_high], axis=1)
    winners = np.bincount(np.argmax(table, axis=1), minlength=2) / samples
    return float(winners[0]), 0.0, float(winners[1])


def across_problems(frame: pd.DataFrame, *, metrics: Sequence[str], group_keys: Sequence[str],
                    baseline: str, rope: float, all_runs: Sequence[str] = ()) -> pd.DataFrame:
    """Per metric and algorithm: the Wilcoxon and Bayesian signed-rank tests over problems."""
    medians = problem_medians(frame, metrics, group_keys, all_runs)
    rows = []
    algorithms = [a for a in dict.fromkeys(frame["algorithm"]) if a != baseline]
    for metric in metrics:
        for alg in algorithms:
            d = relative_differences(medians, metric, alg, baseline, group_keys)
            if not len(d):
                continue
            w = wilcoxon(d)
            low, eq, high = bayesian_signed_rank(d, rope)
            rows.append([metric, alg, baseline, len(d), 100.0 * float(np.median(d)),
                         w.statistic, w.p if w.n else 1.0,
                         w.test or "none (every difference 0)", 100.0 * rope, low, eq, high])
    out = pd.DataFrame(rows, columns=list(COLUMNS))
    for c in ("wilcoxon_t_plus", "wilcoxon_p"):
        out[c] = out[c].astype(float)
    return out


def verdict(row: pd.Series, alpha: float = 0.05, decisive: float = 0.95) -> str:
    """"lower"/"higher" (Wilcoxon p < alpha), and the Bayesian region above ``decisive``."""
    parts = []
    if math.isfinite(row["wilcoxon_p"]) and row["wilcoxon_p"] < alpha:
        parts.append("lower" if row["median_rel_diff_pct"] < 0 else "higher")
    else:
        parts.append("no significant difference")
    for name, col in (("lower", "p_lower"), ("equivalent", "p_rope"), ("higher", "p_higher")):
        if row[col] >= decisive:
            parts.append(f"Bayesian: {name} (P = {row[col]:.3f})")
            break
    else:
        parts.append("Bayesian: undecided")
    return "; ".join(parts)
