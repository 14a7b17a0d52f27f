"""Performance profiles: how often each algorithm comes within a factor tau of the best plan.

A problem here is a group without its budget (arena x distance x ...); its best is the least
value of a metric that any run of any algorithm at any budget reached, for the paper's total
energy and for the physical energy and time (the primary endpoints a least value makes
sense for; ``METRICS``). A run's ratio is its value over that best, and +inf for a run that
did not reach the goal, so failures count against an algorithm instead of dropping out.
``profiles`` tabulates, per algorithm and budget, the fraction of runs within tau = 1.01,
1.05 and 1.10 of each; ``plot_profiles`` draws, per metric, the profile against tau (Dolan &
More 2002, over every run of every budget) and, when the budget varies, the fraction within
tau = 1.05 against the budget and against the median planning CPU seconds per step.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .figures import save_png
from .naming import Names, colours, method_key, method_name

BUDGET_KEY = "budget.evaluations"
METRIC = "total_energy_J"  # the first profile: its columns are within_<tau>
# (metric, prefix of its profiles.csv columns, what the figure calls it): total energy's
# columns keep the names they had before the physical ones were added after them
METRICS: tuple[tuple[str, str, str], ...] = (
    (METRIC, "", "total energy"),
    ("physical_energy_J", "physical_energy_J_", "physical energy"),
    ("physical_time_s", "physical_time_s_", "physical time"))
TAUS = (1.01, 1.05, 1.10)
TAU_SHOWN = 1.05


def ratios(frame: pd.DataFrame, keys: list[str], metric: str = METRIC) -> pd.DataFrame:
    """The frame with ``problem`` (the group without its budget) and ``ratio`` (of
    ``metric``) columns."""
    problem_keys = [k for k in keys if k != BUDGET_KEY]
    out = frame.copy()
    out["problem"] = (out[problem_keys].astype(str).agg(" / ".join, axis=1)
                      if problem_keys else "all")
    reached = out[out["success"] == 1]
    best = reached.groupby("problem")[metric].min()
    b = out["problem"].map(best).to_numpy(dtype=float)
    r = out[metric].to_numpy(dtype=float) / b
    out["ratio"] = np.where((out["success"] == 1).to_numpy() & np.isfinite(r), r, np.inf)
    return out


def within_columns(prefix: str | None = None) -> list[str]:
    """profiles.csv's fraction columns, of one metric's ``prefix`` or (None) of every one."""
    prefixes = [m[1] for m in METRICS] if prefix is None else [prefix]
    return [f"{p}within_{t:.2f}" for p in prefixes for t in TAUS]


def profiles(frame: pd.DataFrame, keys: list[str], baseline: str) -> pd.DataFrame:
    """Per algorithm and budget: runs, median CPU s per step, fraction within each tau."""
    data = ratios(frame, keys)
    for metric, prefix, _ in METRICS[1:]:
        data[f"{prefix}ratio"] = ratios(frame, keys, metric)["ratio"]
    by = ["algorithm", BUDGET_KEY] if BUDGET_KEY in keys else ["algorithm"]
    rows = []
    for key, g in data.groupby(by, sort=False):
        key = key if isinstance(key, tuple) else (key,)
        row = dict(zip(by, key, strict=True))
        if BUDGET_KEY not in keys:
            row[BUDGET_KEY] = ""
        row["runs"] = len(g)
        row["planning_cpu_s_per_step_median"] = float(g["planning_cpu_s_per_step"].median())
        for _, prefix, _ in METRICS:
            for tau in TAUS:
                row[f"{prefix}within_{tau:.2f}"] = float((g[f"{prefix}ratio"] <= tau).mean())
        rows.append(row)
    out = pd.DataFrame(rows, columns=["algorithm", BUDGET_KEY, "runs",
                                      "planning_cpu_s_per_step_median",
                                      *within_columns()])
    order = sorted(range(len(out)), key=lambda i: (
        method_key(out["algorithm"].iat[i], baseline),
        float(out[BUDGET_KEY].iat[i]) if out[BUDGET_KEY].iat[i] != "" else 0.0))
    return out.iloc[order].reset_index(drop=True)


def plot_profiles(frame: pd.DataFrame, keys: list[str], table: pd.DataFrame, path: Path,
                  baseline: str, *, names: Names = method_name) -> bool:
    """One row per metric (``METRICS``): the profile against tau, and (budget varying) the
    fraction within TAU_SHOWN of ``table`` (``profiles(frame, keys, baseline)``) against the
    budget and the CPU seconds. False (nothing drawn) without a reached run."""
    from matplotlib.figure import Figure

    data = ratios(frame, keys)
    if not np.isfinite(data["ratio"]).any():
        return False
    algorithms = sorted(set(data["algorithm"]), key=lambda a: method_key(a, baseline))
    colour = colours(algorithms)
    budgets = BUDGET_KEY in keys and data[BUDGET_KEY].nunique() > 1
    fig = Figure(figsize=(14.0 if budgets else 6.5, 4.0 * len(METRICS)))
    grid = fig.subplots(len(METRICS), 3 if budgets else 1, squeeze=False)
    for axes, (metric, prefix, what) in zip(grid, METRICS, strict=True):
        data = ratios(frame, keys, metric)
        finite = data["ratio"][np.isfinite(data["ratio"])]
        top = max(1.2, min(float(finite.max()), 3.0)) if len(finite) else 1.2
        taus = np.linspace(1.0, top, 400)
        for alg in algorithms:
            r = np.sort(data.loc[data["algorithm"] == alg, "ratio"].to_numpy(dtype=float))
            frac = np.searchsorted(r, taus, side="right") / len(r)
            axes[0].step(taus, frac, where="post", color=colour[alg], label=names(alg))
        axes[0].set_xlabel(f"tau ({what} / best {what} of the problem)")
        axes[0].set_ylabel("fraction of runs within tau")
        axes[0].set_ylim(-0.02, 1.02)
        axes[0].legend(fontsize=8, loc="lower right")
        axes[0].set_title(f"{what}: performance profile, every run of every budget",
                          fontsize=9)
        if budgets:
            col = f"{prefix}within_{TAU_SHOWN:.2f}"
            for alg in algorithms:
                g = table[table["algorithm"] == alg].copy()
                g["b"] = g[BUDGET_KEY].astype(float)
                g = g.sort_values("b")
                kw = {"color": colour[alg], "marker": "o", "ms": 4}
                axes[1].plot(g["b"], g[col], **kw)
                if g["planning_cpu_s_per_step_median"].notna().any():
                    axes[2].plot(g["planning_cpu_s_per_step_median"], g[col], **kw)
            axes[1].set_xlabel("budget.evaluations per step")
            axes[2].set_xlabel("median planning CPU s per step (measured)")
            for ax in axes[1:]:
                ax.set_xscale("log")
                ax.set_ylabel(f"fraction within tau = {TAU_SHOWN} ({what})")
                ax.set_ylim(-0.02, 1.02)
        for ax in axes:
            ax.grid(True, alpha=0.3)
    fig.suptitle("Within a factor tau of the best plan found for the problem\n(a run that "
                 "did not reach the goal is never within)", fontsize=10)
    fig.tight_layout()
    save_png(fig, path)
    return True
