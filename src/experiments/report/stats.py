"""Statistics of a sweep: each algorithm against a baseline (U test, Holm, A12, Fisher) and ranks.

``compare`` tests, per group and metric, every algorithm against the baseline: two-sided
Mann-Whitney U (scipy, ``method="auto"``: exact for small samples without ties, else the
normal approximation with continuity correction), the Vargha-Delaney A12 = P(X > Y) +
P(X = Y) / 2 of the algorithm's value X against the baseline's Y with its magnitude label,
and for the 0/1 column ``success`` Fisher's exact test (U and A12 empty; the median
columns then hold the success rates). All p values of one call are Holm-adjusted together.

``rank_comparison`` ranks three or more algorithms in blocks (one block = one group and
seed: the same arena, budget, ... and planner seed) with Friedman's test and the Nemenyi
post-hoc test (scikit-posthocs), the input of a critical-difference diagram.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from boxpush.errors import InputError, Typed

COLUMNS: tuple[str, ...] = ("metric", "algorithm", "baseline", "n", "n_baseline", "median",
                            "median_baseline", "U", "p", "p_holm", "a12", "magnitude")
SUCCESS = "success"  # the 0/1 column tested with Fisher's exact test
# Vargha & Delaney (2000): upper bounds of max(A12, 1 - A12) for each label
MAGNITUDES: tuple[tuple[float, str], ...] = ((0.56, "negligible"), (0.64, "small"),
                                             (0.71, "medium"))
ALPHA = 0.05  # significance level of the verdicts and the CD diagram


def a12(x: Sequence[float], y: Sequence[float]) -> float:
    """Vargha-Delaney A12: P(X > Y) + 0.5 P(X = Y) over all pairs (nan if a sample is empty)."""
    xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if not len(xa) or not len(ya):
        return math.nan
    # via ranks, O((n + m) log(n + m)): the rank sum of x less its minimum is the pair count
    from scipy.stats import rankdata

    ranks = rankdata(np.concatenate([xa, ya]))
    u = ranks[:len(xa)].sum() - len(xa) * (len(xa) + 1) / 2
    return float(u / (len(xa) * len(ya)))


def magnitude(value: float) -> str:
    """negligible < 0.56 <= small < 0.64 <= medium < 0.71 <= large, symmetric below 0.5."""
    if value is None or not math.isfinite(value):
        return ""
    d = round(max(value, 1.0 - value), 12)  # 1 - 0.44 is 0.56000000000000005 in floats
    for bound, label in MAGNITUDES:
        if d < bound:
            return label
    return "large"


def holm(p: Sequence[float]) -> np.ndarray:
    """Holm-Bonferroni adjusted p values; nan entries stay nan and are not counted."""
    p = np.asarray(p, dtype=float)
    out = np.full(p.shape, math.nan)
    idx = np.flatnonzero(np.isfinite(p))
    m = len(idx)
    if not m:
        return out
    order = idx[np.argsort(p[idx], kind="stable")]
    adj = np.minimum(1.0, (m - np.arange(m)) * p[order])
    out[order] = np.maximum.accumulate(adj)
    return out


def mann_whitney(x: Sequence[float], y: Sequence[float]) -> tuple[float, float]:
    """Two-sided Mann-Whitney U of x (the algorithm) against y, and its p value."""
    if not len(x) or not len(y):
        return math.nan, math.nan
    from scipy.stats import mannwhitneyu

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = mannwhitneyu(np.asarray(x, dtype=float), np.asarray(y, dtype=float),
                           alternative="two-sided")
    return float(res.statistic), float(res.pvalue)


def fisher(success_x: int, n_x: int, success_y: int, n_y: int) -> float:
    """Two-sided Fisher's exact test of two success counts."""
    if not n_x or not n_y:
        return math.nan
    from scipy.stats import fisher_exact

    table = [[success_x, n_x - success_x], [success_y, n_y - success_y]]
    return float(fisher_exact(table, alternative="two-sided").pvalue)


def _order(values: Sequence[Any]) -> list[Any]:
    seen: dict[Any, None] = {}
    for v in values:
        seen.setdefault(v, None)
    return list(seen)


def compare(df: pd.DataFrame, *, metrics: Sequence[str], group_keys: Sequence[str],
            baseline: str, algorithm_col: str = "algorithm",
            higher_is_better: Mapping[str, bool] | None = None) -> pd.DataFrame:
    """Every algorithm against ``baseline``, per group and metric (see the module docstring).

    ``df``: one row per run with ``algorithm_col``, the ``group_keys`` and the metric columns.
    When it has a ``success`` column, runs with success 0 are left out of every other metric
    (as in Table III) and n counts what was compared. Groups and algorithms keep the order in
    which they first appear in ``df``; ``p_holm`` adjusts every p of the result together.
    ``higher_is_better`` (default: only ``success``) is kept in ``result.attrs`` for
    ``verdict``. Raises InputError if no run has the baseline algorithm.
    """
    group_keys = list(group_keys)
    better = {m: m == SUCCESS for m in metrics}
    better.update(higher_is_better or {})
    algorithms = _order(df[algorithm_col])
    if baseline not in algorithms:
        raise InputError("report.baseline", Typed(str(baseline)),
                         "must be one of the algorithms compared: "
                         + (", ".join(map(str, algorithms)) or "none"))
    rows: list[list[Any]] = []
    groups = (df.groupby(group_keys, sort=False, dropna=False) if group_keys
              else [((), df)])
    for key, g in groups:
        key = key if isinstance(key, tuple) else (key,)
        by_alg = {a: sub for a, sub in g.groupby(algorithm_col, sort=False)}
        base = by_alg.get(baseline)
        for alg in algorithms:
            if alg == baseline or alg not in by_alg or base is None:
                continue
            mine = by_alg[alg]
            for metric in metrics:
                if metric == SUCCESS:
                    sx, sy = mine[SUCCESS].dropna(), base[SUCCESS].dropna()
                    n, nb = len(sx), len(sy)
                    p = fisher(int(sx.sum()), n, int(sy.sum()), nb)
                    rows.append([metric, alg, baseline, n, nb,
                                 float(sx.mean()) if n else math.nan,
                                 float(sy.mean()) if nb else math.nan,
                                 math.nan, p, math.nan, math.nan, "", *key])
                    continue
                xs, ys = mine, base
                if SUCCESS in df.columns and metric != SUCCESS:
                    xs, ys = xs[xs[SUCCESS] == 1], ys[ys[SUCCESS] == 1]
                x = xs[metric].dropna().to_numpy(dtype=float)
                y = ys[metric].dropna().to_numpy(dtype=float)
                u, p = mann_whitney(x, y)
                a = a12(x, y)
                rows.append([metric, alg, baseline, len(x), len(y),
                             float(np.median(x)) if len(x) else math.nan,
                             float(np.median(y)) if len(y) else math.nan,
                             u, p, math.nan, a, magnitude(a), *key])
    out = pd.DataFrame(rows, columns=[*COLUMNS, *group_keys])
    out["n"] = out["n"].astype(int)
    out["n_baseline"] = out["n_baseline"].astype(int)
    for c in ("median", "median_baseline", "U", "p", "p_holm", "a12"):
        out[c] = out[c].astype(float)
    out["p_holm"] = holm(out["p"].to_numpy())
    out.attrs["higher_is_better"] = better
    return out


def _p_text(p: float) -> str:
    return "< 0.001" if p < 0.001 else f"{p:.3f}"


def verdict(row: Mapping[str, Any], higher_is_better: bool = False,
            alpha: float = ALPHA) -> str:
    """A short verdict of one compare() row: "worse, large, p_holm 0.003"."""
    p = row["p_holm"]
    if p is None or not math.isfinite(p):
        return "n/a (no reached runs to compare)"
    if row["metric"] == SUCCESS:
        label = ""
        higher = row["median"] > row["median_baseline"]
    else:
        label = row["magnitude"]
        higher = row["a12"] > 0.5
    parts = [("better" if higher == higher_is_better else "worse") if p < alpha
             else "no sig. difference"]
    if label:
        parts.append(label)
    parts.append(f"p_holm {_p_text(p)}")
    return ", ".join(parts)


@dataclass
class Ranks:
    """Friedman test and Nemenyi post-hoc of one metric over complete blocks."""

    metric: str
    mean_ranks: pd.Series  # per algorithm, 1 = best
    blocks: int
    statistic: float  # Friedman's chi-square
    p: float
    pairwise: pd.DataFrame  # Nemenyi p values, algorithms x algorithms
    cd: float  # Nemenyi critical difference of mean ranks at ALPHA


def rank_comparison(df: pd.DataFrame, *, metric: str, block_keys: Sequence[str],
                    algorithm_col: str = "algorithm", higher_is_better: bool = False,
                    alpha: float = ALPHA) -> Ranks | None:
    """Friedman + Nemenyi of all algorithms over the blocks where every one has a value.

    A block is one combination of ``block_keys`` (the group keys and the seed). Returns
    None with fewer than three algorithms or two complete blocks.
    """
    import scikit_posthocs as sp
    from scipy.stats import friedmanchisquare, studentized_range

    data = df.dropna(subset=[metric])
    algorithms = _order(data[algorithm_col])
    if len(algorithms) < 3:
        return None
    table = (data.groupby([*block_keys, algorithm_col], sort=False, dropna=False)[metric]
             .first().unstack(algorithm_col))
    table = table.reindex(columns=algorithms).dropna()
    n, k = len(table), len(algorithms)
    if n < 2:
        return None
    values = table.to_numpy(dtype=float)
    ranked = pd.DataFrame(values if not higher_is_better else -values,
                          columns=algorithms).rank(axis=1)
    mean_ranks = ranked.mean()
    if (values == values[:, :1]).all():
        # every block a full tie: no evidence of any difference (scipy gives 0/0 here)
        stat, p = 0.0, 1.0
        pair = pd.DataFrame(1.0, index=algorithms, columns=algorithms)
    else:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            stat, p = friedmanchisquare(*(values[:, j] for j in range(k)))
            pair = sp.posthoc_nemenyi_friedman(values)
    pair.index = pair.columns = algorithms
    q = float(studentized_range.ppf(1 - alpha, k, np.inf)) / math.sqrt(2)
    cd = q * math.sqrt(k * (k + 1) / (6 * n))
    return Ranks(metric=metric, mean_ranks=mean_ranks, blocks=n, statistic=float(stat),
                 p=float(p), pairwise=pair.astype(float), cd=cd)
