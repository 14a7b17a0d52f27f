"""Performance profiles: how often each algorithm comes within a factor tau of the best plan.

A problem here is a group without its budget (arena x distance x ...); its best is the least
total energy that any run of any algorithm at any budget reached. A run's ratio is its
total energy over that best, and +inf for a run that did not reach the goal, so failures
count against an algorithm instead of dropping out. ``profiles`` tabulates, per algorithm
and budget, the fraction of runs within tau = 1.01, 1.05 and 1.10; ``plot_profiles`` draws
the profile against tau (Dolan & More 2002, over every run of every budget) and, when the
budget varies, the fraction within tau = 1.05 against the budget and against the median
planning CPU seconds per step.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .figures import save_png
from .naming import Names, colours, method_key, method_name

BUDGET_KEY = "budget.evaluations"
METRIC = "total_energy_J"
TAUS = (1.01, 1.05, 1.10)
TAU_SHOWN = 1.05


def ratios(frame: pd.DataFrame, keys: list[str]) -> pd.DataFrame:
    """The frame with ``problem`` (the group without its budget) and ``ratio`` columns."""
    problem_keys = [k for k in keys if k != BUDGET_KEY]
    out = frame.copy()
    out["problem"] = (out[problem_keys].astype(str).agg(" / ".join, axis=1)
                      if problem_keys else "all")
    reached = out[out["success"] == 1]
    best = reached.groupby("problem")[METRIC].min()
    b = out["problem"].map(best).to_numpy(dtype=float)
    r = out[METRIC].to_numpy(dtype=float) / b
    out["ratio"] = np.where((out["success"] == 1).to_numpy() & np.isfinite(r), r, np.inf)
    return out


def profiles(frame: pd.DataFrame, keys: list[str], baseline: str) -> pd.DataFrame:
    """Per algorithm and budget: runs, median CPU s per step, fraction within each tau."""
    data = ratios(frame, keys)
    by = ["algorithm", BUDGET_KEY] if BUDGET_KEY in keys else ["algorithm"]
    rows = []
    for key, g in data.groupby(by, sort=False):
        key = key if isinstance(key, tuple) else (key,)
        row = dict(zip(by, key, strict=True))
        if BUDGET_KEY not in keys:
            row[BUDGET_KEY] = ""
        row["runs"] = len(g)
        row["planning_cpu_s_per_step_median"] = float(g["planning_cpu_s_per_step"].median())
        for tau in TAUS:
            row[f"within_{tau:.2f}"] = float((g["ratio"] <= tau).mean())
        rows.append(row)
    out = pd.DataFrame(rows, columns=["algorithm", BUDGET_KEY, "runs",
                                      "planning_cpu_s_per_step_median",
                                      *(f"within_{t:.2f}" for t in TAUS)])
    order = sorted(range(len(out)), key=lambda i: (
        method_key(out["algorithm"].iat[i], baseline),
        float(out[BUDGET_KEY].iat[i]) if out[BUDGET_KEY].iat[i] != "" else 0.0))
    return out.iloc[order].reset_index(drop=True)


def plot_profiles(frame: pd.DataFrame, keys: list[str], table: pd.DataFrame, path: Path,
                  baseline: str, *, names: Names = method_name) -> bool:
    """The profile against tau, and (budget varying) the fraction within TAU_SHOWN of
    ``table`` (``profiles(frame, keys, baseline)``) against the budget and the CPU seconds.
    False (nothing drawn) without a reached run."""
    from matplotlib.figure import Figure

    data = ratios(frame, keys)
    if not np.isfinite(data["ratio"]).any():
        return False
    algorithms = sorted(set(data["algorithm"]), key=lambda a: method_key(a, baseline))
    colour = colours(algorithms)
    budgets = BUDGET_KEY in keys and data[BUDGET_KEY].nunique() > 1
    fig = Figure(figsize=(14.0 if budgets else 6.5, 4.5))
    axes = fig.subplots(1, 3 if budgets else 1, squeeze=False)[0]
    finite = data["ratio"][np.isfinite(data["ratio"])]
    top = max(1.2, min(float(finite.max()), 3.0)) if len(finite) else 1.2
    taus = np.linspace(1.0, top, 400)
    for alg in algorithms:
        r = np.sort(data.loc[data["algorithm"] == alg, "ratio"].to_numpy(dtype=float))
        frac = np.searchsorted(r, taus, side="right") / len(r)
        axes[0].step(taus, frac, where="post", color=colour[alg], label=names(alg))
    axes[0].set_xlabel("tau (total energy / best total energy of the problem)")
    axes[0].set_ylabel("fraction of runs within tau")
    axes[0].set_ylim(-0.02, 1.02)
    axes[0].legend(fontsize=8, loc="lower right")
    axes[0].set_title("performance profile, every run of every budget", fontsize=9)
    if budgets:
        col = f"within_{TAU_SHOWN:.2f}"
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
            ax.set_ylabel(f"fraction of runs within tau = {TAU_SHOWN}")
            ax.set_ylim(-0.02, 1.02)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.suptitle("Total energy within a factor tau of the best plan found for the problem "
                 "(a run that did not reach the goal is never within)", fontsize=10)
    fig.tight_layout()
    save_png(fig, path)
    return True
