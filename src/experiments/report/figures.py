"""The report's figures: trajectories and first-step fronts per arena, budget curves, CD diagrams.

Figures are drawn on matplotlib ``Figure`` objects (no pyplot state) and saved atomically
without a timestamp, so the same sweep gives the same PNG bytes.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from boxpush.atomic import atomic_write
from experiments.rundir.layout import FRONTS
from experiments.rundir.reading import first_line

from .naming import Names, colours, method_key, method_name, value_key
from .runtables import read_fronts
from .stats import ALPHA, Ranks
from .sweep import Run, Sweep

MAX_DRAWN = 20  # runs per algorithm and arena drawn in the trajectory and front figures


def _spread(runs: list[Run]) -> list[Run]:
    """At most MAX_DRAWN runs, evenly spread over the list (so over every group)."""
    if len(runs) <= MAX_DRAWN:
        return runs
    return [runs[i] for i in np.linspace(0, len(runs) - 1, MAX_DRAWN).round().astype(int)]
BUDGET_KEY = "budget.evaluations"


def save_png(fig: Any, path: Path, dpi: int = 110) -> None:
    """A matplotlib Figure as a PNG, atomically, with no metadata that differs between
    machines (no matplotlib version): the same figure gives the same bytes."""
    atomic_write(path, lambda tmp: fig.savefig(tmp, format="png", dpi=dpi,
                                               metadata={"Software": None}))


def _algorithms(sweep: Sweep, arena: str, baseline: str) -> list[str]:
    return sorted({r.algorithm for r in sweep.runs if r.arena == arena and r.algorithm},
                  key=lambda a: method_key(a, baseline))


def plot_trajectories(sweep: Sweep, arena: str, path: Path, baseline: str, *,
                      names: Names = method_name) -> bool:
    """Box-centre paths of the finished runs on one arena (at most MAX_DRAWN per algorithm)
    over its walls and obstacles."""
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, Polygon, Rectangle

    from boxpush import ModelParams
    from boxpush.kinematics import box_corners

    warn = sweep.warnings
    done = [r for r in sweep.runs if r.arena == arena and r.finished]
    ref = next((r for r in done if isinstance(r.summary.get("arena_geometry"), dict)), None)
    if ref is None:
        return False
    geo = ref.summary["arena_geometry"]
    for r in done:
        if r.summary.get("arena_geometry") != geo:
            warn.append(f"{r.name}: arena_geometry differs from {ref.name} on the same arena "
                        f"{arena} (the figure shows {ref.name}'s)")
    try:
        xmin, ymin, xmax, ymax = (float(v) for v in geo["bounds"])
        obstacles = [np.asarray(o, dtype=float) for o in geo.get("obstacles", [])]
        start = np.asarray(geo["start"], dtype=float)
        goal = np.asarray(geo["goal"], dtype=float)
    except (KeyError, TypeError, ValueError) as exc:
        warn.append(f"{ref.name}/summary.json: arena_geometry unusable ({first_line(exc)}); "
                    f"no trajectory figure for {arena}")
        return False
    model = ref.summary.get("model") or {}
    epsilon = model.get("epsilon_m")
    algorithms = _algorithms(sweep, arena, baseline)
    colour = colours(algorithms)
    w = 7.5  # axes width in inches; the legend sits to the right, outside the arena
    h = min(12.0, max(3.5, w * (ymax - ymin) / (xmax - xmin)))
    fig = Figure(figsize=(w + 3.2, h + 1.0))
    ax = fig.add_axes((0.7 / (w + 3.2), 0.6 / (h + 1.0), w / (w + 3.2), h / (h + 1.0)))
    ax.add_patch(Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, fill=False, lw=2.0,
                           ec="black"))
    for o in obstacles:
        ax.add_patch(Polygon(o, closed=True, fc="0.6", ec="0.2", lw=1.0))
    handles = []
    params_cache: dict[str, Any] = {}
    for g in algorithms:
        mine = _spread([r for r in done if r.algorithm == g and r.step_rows is not None])
        for r in mine:
            d = sweep.steps_of(r)
            if d is None or not len(d):
                continue
            segs = np.stack([d[["x", "y"]].to_numpy(), d[["x_next", "y_next"]].to_numpy()], 1)
            ax.add_collection(LineCollection(segs, colors=colour[g], lw=1.2, alpha=0.8))
            key = json.dumps(r.summary.get("model"), sort_keys=True)
            if key not in params_cache:
                try:
                    params_cache[key] = ModelParams.from_mapping(r.summary.get("model") or {})
                except (ValueError, TypeError) as exc:
                    warn.append(f"{r.name}/summary.json: model unusable for box outlines "
                                f"({first_line(exc)})")
                    params_cache[key] = None
            if params_cache[key] is not None:
                poses = np.vstack([d[["x", "y", "heading"]].to_numpy(),
                                   d[["x_next", "y_next", "heading_next"]].to_numpy()[-1:]])
                ax.add_collection(PolyCollection(box_corners(poses, params_cache[key]),
                                                 facecolors="none", edgecolors=colour[g],
                                                 lw=0.5, alpha=0.3))
            end = d[["x_next", "y_next"]].to_numpy()[-1]
            ax.plot(*end, marker="o" if r.reached else "x", color=colour[g], ms=5,
                    ls="none")
        n_all = sum(r.algorithm == g for r in done)
        handles.append(Line2D([], [], color=colour[g],
                              label=f"{names(g)} ({len(mine)} of {n_all} runs drawn)"))
    ax.plot(*start[:2], marker="s", color="green", ms=8, ls="none")
    ax.plot(*goal, marker="*", color="red", ms=12, ls="none")
    if isinstance(epsilon, (int, float)) and not isinstance(epsilon, bool):
        ax.add_patch(Circle(tuple(goal), float(epsilon), fill=False, ec="red", ls="--"))
    handles += [Line2D([], [], marker="s", color="green", ls="none", label="start"),
                Line2D([], [], marker="*", color="red", ls="none",
                       label=f"goal (circle: epsilon = {epsilon} m)"),
                Line2D([], [], marker="o", color="0.3", ls="none", label="end: reached"),
                Line2D([], [], marker="x", color="0.3", ls="none", label="end: not reached")]
    ax.set_xlim(xmin - 0.3, xmax + 0.3)
    ax.set_ylim(ymin - 0.3, ymax + 0.3)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{arena}: box centre after each step (straight segments between poses; "
                 "thin: box outlines)", fontsize=9)
    # a fixed place: loc="best" costs a search over every drawn artist
    ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    save_png(fig, path)
    return True


def plot_fronts(sweep: Sweep, arena: str, path: Path, baseline: str, *,
                names: Names = method_name) -> bool:
    """Fronts of the first step (f1 s on x, f2 J on y) of the finished runs on one arena (at
    most MAX_DRAWN per algorithm; fronts.csv is read only for these)."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    algorithms = _algorithms(sweep, arena, baseline)
    chosen_runs: list[Run] = []
    for g in algorithms:
        chosen_runs += _spread([r for r in sweep.runs if r.arena == arena and r.algorithm == g
                                and r.finished and FRONTS in r.files])
    read_fronts(sweep, chosen_runs)
    done = [r for r in chosen_runs if r.fronts is not None]
    if not done:
        return False
    colour = colours(algorithms)
    fig = Figure(figsize=(8.0, 5.5))
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.1, top=0.93)
    ax = fig.add_subplot()
    handles = []
    for g in algorithms:
        n = 0
        for r in (r for r in done if r.algorithm == g):
            f = r.fronts[r.fronts["step"] == 1].sort_values(["f1", "f2"], kind="stable")
            if not len(f):
                continue
            n += 1
            ax.plot(f["f1"], f["f2"], marker=".", ms=4, lw=0.6, color=colour[g], alpha=0.7)
            c = f[f["chosen"] == 1]
            ax.plot(c["f1"], c["f2"], marker="*", ms=11, ls="none", color=colour[g],
                    mec="black", mew=0.7)
        handles.append(Line2D([], [], marker=".", color=colour[g],
                              label=f"{names(g)} ({n} runs)"))
    handles.append(Line2D([], [], marker="*", ms=11, ls="none", color="white", mec="black",
                          label="chosen solution"))
    ax.set_xlabel("f1: time of the step incl. predicted remainder t3 (s)")
    ax.set_ylabel("f2: energy of the step incl. E3 and penalty E4 (J)")
    ax.set_title(f"{arena}: fronts of the first step (all seeds)", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(handles=handles, fontsize=8, loc="upper right")
    save_png(fig, path)
    return True


def plot_budget(frame: pd.DataFrame, keys: list[str], arena: str, path: Path,
                baseline: str, *, names: Names = method_name) -> bool:
    """Success rate and median total energy against the budget (left) and against the
    median planning CPU seconds per step (right), one line per algorithm (and per value of
    any other group key)."""
    from matplotlib.figure import Figure

    sub = frame[frame["arena"] == arena]
    if BUDGET_KEY not in keys or sub[BUDGET_KEY].nunique() < 2:
        return False
    others = [k for k in keys if k not in ("arena", BUDGET_KEY)]
    algorithms = sorted(set(sub["algorithm"]), key=lambda a: method_key(a, baseline))
    colour = colours(algorithms)
    styles = ("-", "--", ":", "-.")
    fig = Figure(figsize=(11.0, 7.5))
    fig.subplots_adjust(left=0.08, right=0.78, bottom=0.08, top=0.93, hspace=0.3, wspace=0.25)
    axes = fig.subplots(2, 2)
    cpu_known = sub["planning_cpu_s_per_step"].notna().any()
    lines = 0
    for (alg, *rest), g in sub.groupby(["algorithm", *others], sort=False):
        style_i = 0
        if others:
            combos = sorted({tuple(v) for v in sub[others].itertuples(index=False)},
                            key=lambda c: tuple(value_key(x) for x in c))
            style_i = combos.index(tuple(rest)) % len(styles)
        per = []
        for b, gb in g.groupby(BUDGET_KEY, sort=False):
            ok = gb[gb["success"] == 1]
            per.append((float(b), gb["success"].mean(),
                        ok["total_energy_J"].median() / 1e3 if len(ok) else np.nan,
                        gb["planning_cpu_s_per_step"].median()))
        per.sort()
        a = np.array(per, dtype=float)
        label = names(alg) + "".join(f", {k}={v}" for k, v in zip(others, rest,
                                                                         strict=True))
        kw = {"color": colour[alg], "ls": styles[style_i], "marker": "o", "ms": 4}
        axes[0, 0].plot(a[:, 0], 100 * a[:, 1], label=label, **kw)
        axes[1, 0].plot(a[:, 0], a[:, 2], **kw)
        if cpu_known:
            axes[0, 1].plot(a[:, 3], 100 * a[:, 1], **kw)
            axes[1, 1].plot(a[:, 3], a[:, 2], **kw)
        lines += 1
    for ax in axes[:, 0]:
        ax.set_xscale("log")
        ax.set_xlabel("budget.evaluations per step")
    for ax in axes[:, 1]:
        ax.set_xscale("log")
        ax.set_xlabel("median planning CPU s per step")
        if not cpu_known:
            ax.text(0.5, 0.5, "planning CPU not measured\n(summary.json planning_cpu_s)",
                    ha="center", va="center", transform=ax.transAxes)
    for ax in axes[0]:
        ax.set_ylabel("success rate (%)")
        ax.set_ylim(-5, 105)
    for ax in axes[1]:
        ax.set_ylabel("median total energy (kJ), reached runs")
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"{arena}: success rate and total energy against the budget and the CPU "
                 "time", fontsize=10)
    axes[0, 0].legend(fontsize=7, loc="upper left", bbox_to_anchor=(2.3, 1.0))
    save_png(fig, path)
    return lines > 0


NOISE_LEVEL_KEY = "noise.pose_xy_m"  # the x axis of the noise figure (conf/noise levels)


def plot_noise(frame: pd.DataFrame, keys: list[str], arena: str, path: Path,
               baseline: str, *, names: Names = method_name) -> bool:
    """Success rate and collision rate against the noise level (``noise.pose_xy_m``; the
    levels of conf/noise/ raise every noise key together), one line per algorithm and per
    value of every other group key that is not a noise key (e.g. resampling)."""
    from matplotlib.figure import Figure

    sub = frame[frame["arena"] == arena]
    if NOISE_LEVEL_KEY not in keys or sub[NOISE_LEVEL_KEY].nunique() < 2:
        return False
    others = [k for k in keys if k not in ("arena",) and not k.startswith("noise.")
              or k == "noise.resample_evaluations"]
    algorithms = sorted(set(sub["algorithm"]), key=lambda a: method_key(a, baseline))
    colour = colours(algorithms)
    styles = ("-", "--", ":", "-.")
    combos = sorted({tuple(v) for v in sub[others].itertuples(index=False)},
                    key=lambda c: tuple(value_key(x) for x in c)) if others else [()]
    # the legend goes below both panels, two entries per row, so long labels never clip
    rows = math.ceil(len(algorithms) * len(combos) / 2)
    height = 4.2 + 0.2 * rows
    fig = Figure(figsize=(10.0, height))
    fig.subplots_adjust(left=0.07, right=0.98, bottom=(0.75 + 0.2 * rows) / height,
                        top=1 - 0.5 / height, wspace=0.25)
    axes = fig.subplots(1, 2)
    lines = 0
    for (alg, *rest), g in sub.groupby(["algorithm", *others], sort=False):
        per = sorted((float(level), gl["success"].mean(), gl["collided"].mean())
                     for level, gl in g.groupby(NOISE_LEVEL_KEY, sort=False))
        a = np.array(per, dtype=float)
        label = names(alg) + "".join(f", {k}={v}" for k, v in zip(others, rest,
                                                                         strict=True))
        kw = {"color": colour[alg], "ls": styles[combos.index(tuple(rest)) % len(styles)],
              "marker": "o", "ms": 4}
        axes[0].plot(a[:, 0], 100 * a[:, 1], label=label, **kw)
        axes[1].plot(a[:, 0], 100 * a[:, 2], **kw)
        lines += 1
    for ax, what in zip(axes, ("success rate (%)", "runs with a collision (%)"), strict=True):
        ax.set_xlabel(f"noise level: {NOISE_LEVEL_KEY} [m]")
        ax.set_ylabel(what)
        ax.set_ylim(-5, 105)
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"{arena}: success and collision rate against the noise", fontsize=10)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="lower center", ncol=2, frameon=False,
               bbox_to_anchor=(0.5, 0.01))
    save_png(fig, path)
    return lines > 0


def plot_cd(all_ranks: list[Ranks], path: Path, baseline: str, *,
            names: Names = method_name) -> bool:
    """Critical-difference diagrams, one panel per metric (scikit-posthocs, Nemenyi); a
    metric on which every algorithm has the same mean rank (all ties) gets no panel."""
    import scikit_posthocs as sp
    from matplotlib.figure import Figure

    all_ranks = [r for r in all_ranks if r.mean_ranks.nunique() > 1]
    if not all_ranks:
        return False
    k = max(len(r.mean_ranks) for r in all_ranks)
    panel = 0.9 + 0.3 * k
    fig = Figure(figsize=(8.0, panel * len(all_ranks)))
    for j, ranks in enumerate(all_ranks):
        shown = {a: names(a) for a in ranks.mean_ranks.index}
        if len(set(shown.values())) < len(shown):  # two configs with one label: name both
            shown = {a: f"{label} ({a})" for a, label in shown.items()}
        mean = ranks.mean_ranks.rename(index=shown)
        sig = ranks.pairwise.rename(index=shown, columns=shown)
        order = sorted(ranks.mean_ranks.index, key=lambda a: method_key(a, baseline))
        palette = {shown[a]: c for a, c in colours(order).items()}
        top = 1 - j / len(all_ranks)
        ax = fig.add_axes((0.25, top - 0.75 / len(all_ranks), 0.5, 0.45 / len(all_ranks)))
        sp.critical_difference_diagram(mean, sig, ax=ax, alpha=ALPHA, color_palette=palette,
                                       label_fmt_left="{label} ({rank:.2f})",
                                       label_fmt_right="({rank:.2f}) {label}")
        ax.set_title(f"{ranks.metric}: mean rank over {ranks.blocks} problems (1 = best); bars "
                     f"join ranks not different at alpha {ALPHA} (Nemenyi)", fontsize=8)
    save_png(fig, path)
    return True
