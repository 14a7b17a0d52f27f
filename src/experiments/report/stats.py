"""Statistics of a sweep: every algorithm against a baseline, per group and metric.

``compare`` tests, per group and metric, every algorithm against the baseline with exact
p values (experiments.report.exact): the two-sided Mann-Whitney U test, exact without
ties, the exact conditional permutation test with ties (no random permutations: the
distribution is counted), the normal approximation only above ``exact.EXACT_LIMIT``; for
the 0/1 column ``success`` Fisher's exact test. The ``test`` column names which gave p.
Effect sizes: the Vargha-Delaney A12 = P(X > Y) + P(X = Y) / 2 with a seeded bootstrap 95 %
interval and its magnitude label, and the Hodges-Lehmann shift of the algorithm against
the baseline with its distribution-free 95 % interval, in the metric's units and in % of
the baseline's median. Equivalence: two one-sided Mann-Whitney tests (TOST) with a margin
of ``margin`` times the baseline's median. Comparisons where both samples hold one and the
same value are degenerate: reported, in no family. Every other comparison belongs to one
family (``family_of``); Holm adjusts the p values, and separately the TOST p values, within
each family, and the verdict is better, worse, equivalent or inconclusive.

``rank_comparison`` ranks three or more algorithms in blocks with Friedman's test and the
Nemenyi post-hoc test (scikit-posthocs), the input of a critical-difference diagram.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from boxpush.errors import InputError, Typed
from experiments.config.equivalence import DEFAULT_MARGIN

from . import exact
from .effects import a12, a12_interval  # noqa: F401  (a12: part of this module's API)

COLUMNS: tuple[str, ...] = (
    "metric", "algorithm", "baseline", "n", "n_baseline", "median", "median_baseline",
    "test", "U", "p", "family", "p_holm", "a12", "a12_low", "a12_high", "magnitude",
    "shift", "shift_low", "shift_high", "shift_pct", "shift_low_pct", "shift_high_pct",
    "margin", "p_tost", "p_tost_holm", "verdict")
SUCCESS = "success"  # the 0/1 column tested with Fisher's exact test
FISHER = "Fisher exact"
DEGENERATE = "none (no variation)"
CONFIRMATORY = "confirmatory"  # the family of a comparison of two equal constants
VERDICTS = ("better", "worse", "equivalent", "inconclusive")
# Vargha & Delaney (2000): upper bounds of max(A12, 1 - A12) for each label
MAGNITUDES: tuple[tuple[float, str], ...] = ((0.56, "negligible"), (0.64, "small"),
                                             (0.71, "medium"))
ALPHA = 0.05  # significance level of the verdicts, the intervals and the CD diagram
# default equivalence margin, a fraction of the baseline's median: the schema's, named once
MARGIN = DEFAULT_MARGIN

FamilyOf = Callable[[Mapping[str, Any]], str]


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
    """Two-sided Mann-Whitney U of x (the algorithm) against y and its exact p value."""
    res = exact.mann_whitney(x, y)
    return res.u, res.p_two_sided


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


def _pct(value: float, base: float) -> float:
    return 100.0 * value / abs(base) if base and math.isfinite(base) else math.nan


def _continuous(x: np.ndarray, y: np.ndarray, margin: float) -> dict[str, Any]:
    """The tests and effect sizes of one comparison of two samples of a continuous metric."""
    med_y = float(np.median(y)) if len(y) else math.nan
    row: dict[str, Any] = {
        "n": len(x), "n_baseline": len(y),
        "median": float(np.median(x)) if len(x) else math.nan, "median_baseline": med_y}
    if not len(x) or not len(y):
        return row
    res = exact.mann_whitney(x, y)
    a = res.u / (len(x) * len(y))  # A12 = U / (n m), U counting ties as halves
    lo, hi = a12_interval(x, y, 1 - ALPHA)
    row.update(test=res.test, U=res.u, p=res.p_two_sided, a12=a, a12_low=lo, a12_high=hi,
               magnitude=magnitude(a))
    if np.isfinite(x).all() and np.isfinite(y).all():
        sh = exact.hodges_lehmann(x, y, ALPHA)
        row.update(shift=sh.estimate, shift_low=sh.low, shift_high=sh.high,
                   shift_pct=_pct(sh.estimate, med_y), shift_low_pct=_pct(sh.low, med_y),
                   shift_high_pct=_pct(sh.high, med_y))
        if math.isfinite(med_y) and med_y:
            row["margin"] = margin * abs(med_y)
            row["p_tost"] = exact.tost(x, y, row["margin"])
    if np.unique(np.concatenate([x, y])).size == 1:
        row.update(family=DEGENERATE, test=f"{res.test} (no variation)")
    return row


def _one_family(_row: Mapping[str, Any]) -> str:
    return "exploratory"


def _verdict(row: Mapping[str, Any], higher_is_better: bool, alpha: float) -> str:
    p, p_eq = row["p_holm"], row["p_tost_holm"]
    if row["family"] == DEGENERATE:
        return "equivalent" if row["median"] == row["median_baseline"] else "inconclusive"
    if p is None or not math.isfinite(p):
        return ""
    if p < alpha:
        if row["metric"] == SUCCESS:
            higher = row["median"] > row["median_baseline"]
        else:
            higher = row["a12"] > 0.5
        return "better" if higher == higher_is_better else "worse"
    if p_eq is not None and math.isfinite(p_eq) and p_eq < alpha:
        return "equivalent"
    return "inconclusive"


def compare(df: pd.DataFrame, *, metrics: Sequence[str], group_keys: Sequence[str],
            baseline: str, algorithm_col: str = "algorithm",
            higher_is_better: Mapping[str, bool] | None = None,
            all_runs: Sequence[str] = (), family_of: FamilyOf | None = None,
            margin: float = MARGIN, alpha: float = ALPHA) -> pd.DataFrame:
    """Every algorithm against ``baseline``, per group and metric (see the module docstring).

    ``df``: one row per run with ``algorithm_col``, the ``group_keys`` and the metric columns.
    When it has a ``success`` column, runs with success 0 are left out of every other metric
    (as in Table III) except those named in ``all_runs`` (which hold every run, a failed one
    as +inf), and n counts what was compared. ``family_of(row)`` names the family of a
    comparison (default: one family, "exploratory"); Holm adjusts within each family. Groups and
    algorithms keep the order in which they first appear in ``df``. ``higher_is_better``
    (default: only ``success``) is kept in ``result.attrs``. Raises InputError if no run
    has the baseline algorithm.
    """
    group_keys = list(group_keys)
    better = {m: m == SUCCESS for m in metrics}
    better.update(higher_is_better or {})
    family_of = family_of or _one_family
    algorithms = _order(df[algorithm_col])
    if baseline not in algorithms:
        raise InputError("report.baseline", Typed(str(baseline)),
                         "must be one of the algorithms compared: "
                         + (", ".join(map(str, algorithms)) or "none"))
    rows: list[dict[str, Any]] = []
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
                row: dict[str, Any] = {"metric": metric, "algorithm": alg,
                                       "baseline": baseline,
                                       **dict(zip(group_keys, key, strict=True))}
                if metric == SUCCESS:
                    sx, sy = mine[SUCCESS].dropna(), base[SUCCESS].dropna()
                    n, nb = len(sx), len(sy)
                    row.update(n=n, n_baseline=nb,
                               median=float(sx.mean()) if n else math.nan,
                               median_baseline=float(sy.mean()) if nb else math.nan,
                               test=FISHER if n and nb else "",
                               p=fisher(int(sx.sum()), n, int(sy.sum()), nb))
                    if n and nb and np.unique(np.concatenate([sx, sy])).size == 1:
                        row["family"] = DEGENERATE
                else:
                    xs, ys = mine, base
                    if SUCCESS in df.columns and metric not in all_runs:
                        xs, ys = xs[xs[SUCCESS] == 1], ys[ys[SUCCESS] == 1]
                    x = xs[metric].dropna().to_numpy(dtype=float)
                    y = ys[metric].dropna().to_numpy(dtype=float)
                    row.update(_continuous(x, y, margin))
                if "family" not in row and math.isfinite(row.get("p", math.nan)):
                    row["family"] = family_of(row)
                rows.append(row)
    out = pd.DataFrame(rows, columns=[*COLUMNS, *group_keys])
    out["n"] = out["n"].fillna(0).astype(int)
    out["n_baseline"] = out["n_baseline"].fillna(0).astype(int)
    for c in ("test", "family", "magnitude", "verdict"):
        out[c] = ["" if not isinstance(v, str) else v for v in out[c]]
    for c in ("median", "median_baseline", "U", "p", "p_holm", "a12", "a12_low", "a12_high",
              "shift", "shift_low", "shift_high", "shift_pct", "shift_low_pct",
              "shift_high_pct", "margin", "p_tost", "p_tost_holm"):
        out[c] = out[c].astype(float)
    for fam in _order(out["family"]):
        if fam in ("", DEGENERATE):
            continue
        idx = out.index[out["family"] == fam]
        out.loc[idx, "p_holm"] = holm(out.loc[idx, "p"].to_numpy())
        out.loc[idx, "p_tost_holm"] = holm(out.loc[idx, "p_tost"].to_numpy())
    out["verdict"] = [_verdict(r, better.get(r["metric"], False), alpha)
                      for r in out.to_dict("records")]
    out.attrs["higher_is_better"] = better
    return out


def _p_text(p: float) -> str:
    return "< 0.001" if p < 0.001 else f"{p:.3f}"


def signed(v: float, fmt: str = ".1f") -> str:
    """v with its sign in ``fmt`` ("+0.3"), infinities as +inf / -inf."""
    if math.isinf(v):
        return "+inf" if v > 0 else "-inf"
    return format(v, "+" + fmt)


def verdict(row: Mapping[str, Any], higher_is_better: bool = False,
            alpha: float = ALPHA) -> str:
    """A short verdict of one compare() row: "worse, +2.1 % [+0.8, +3.5], p_holm 0.003 (C)".

    The shift is the Hodges-Lehmann estimate in % of the baseline's median with its 95 %
    interval; (C) marks the confirmatory family, (E) an exploratory one.
    """
    if row["family"] == DEGENERATE:
        return f"{row['verdict']} (every value the same)"
    p = row["p_holm"]
    if p is None or not math.isfinite(p):
        return "n/a (no reached runs to compare)"
    parts = [row["verdict"] or "inconclusive"]
    if math.isfinite(row.get("shift_pct", math.nan)):
        parts.append(f"{signed(row['shift_pct'])} % [{signed(row['shift_low_pct'])}, "
                     f"{signed(row['shift_high_pct'])}]")
    tag = " (C)" if row["family"] == CONFIRMATORY else " (E)"
    parts.append(f"p_holm {_p_text(p)}{tag}")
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
