"""The front-quality report of a ``fronts`` sweep: its CSV files, figures and Markdown page.

Files (in the sweep folder): ``front_quality.csv`` (one row per job and state; ``cpu_s`` in
its own last column, everything else byte-identical for the same sweep),
``front_states.csv``, ``front_anytime.csv``, ``front_eaf_<arena>_<distance>_<a>_vs_<b>.csv``,
``front_quality_stats.csv``, ``front_quality.md`` and ``fig_front_*.png``. The metrics are
experiments.fronts.quality's (front quality) and experiments.fronts.regret's (the decision).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from boxpush.atomic import atomic_write, atomic_write_text
from experiments.config.schema import DEFAULT_BASELINE
from experiments.report.figures import save_png
from experiments.report.stats import compare

from .quality import GROUP, METRICS, REF_POINT, RUN_KEYS, load, reference_fronts, score
from .regret import REGRET_COLUMNS, REGRET_METRICS, score_regret

# the decision's comparisons are Holm-adjusted apart from the front quality's, so that adding
# them leaves the front-quality family as it was
DECISION_FAMILY = "exploratory: decision"


def _family(row) -> str:
    return DECISION_FAMILY if row["metric"] in REGRET_METRICS else "exploratory"


def _stats(per_run: pd.DataFrame, baseline: str) -> tuple[pd.DataFrame | None, str]:
    """experiments.report.stats.compare on the per-run means."""
    if baseline not in set(per_run["algorithm"]):
        return None, f"statistics not computed: baseline {baseline!r} is not in the sweep"
    df = per_run.copy()
    stats = compare(df, metrics=[*METRICS, *REGRET_METRICS],
                    group_keys=[*GROUP, "budget.evaluations"], baseline=baseline,
                    algorithm_col="algorithm",
                    higher_is_better={**METRICS, **REGRET_METRICS}, family_of=_family)
    return stats, ""


def _fig_anytime(curves: pd.DataFrame, arena: str, distance: str, path: Path) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4))
    a1, a2 = fig.subplots(1, 2, sharey=True)
    for alg, g in curves.groupby("algorithm", sort=True):
        a1.plot(g["checkpoint"], g["median_hv_norm"], marker="o", label=alg)
        a2.plot(g["median_cpu_s"], g["median_hv_norm"], marker="o", label=alg)
    a1.set_xlabel("evaluations")
    a2.set_xlabel("CPU seconds (median, measured)")
    a2.set_xscale("log")
    a1.set_ylabel("median normalised HV")
    a1.legend()
    for a in (a1, a2):
        a.grid(alpha=0.3)
    fig.suptitle(f"Anytime front quality, {arena} ({distance} distance)")
    fig.tight_layout()
    save_png(fig, path, dpi=110)


def eaf_rectangles(xa: np.ndarray, xb: np.ndarray) -> np.ndarray:
    """moocore.eafdiff's rectangles (n, 5: x1, y1, x2, y2, difference) of two sets of runs
    (rows f1, f2, run), and none, shape (0, 5), where the two EAFs coincide."""
    import moocore

    try:
        return moocore.eafdiff(xa, xb, rectangles=True)
    except ValueError:
        # moocore 0.3 fails to reshape its empty result when no rectangle differs (e.g. two
        # algorithms with the same fronts); that case is told apart by the EAFs themselves
        ea, eb = (moocore.eaf(x[:, :2], x[:, 2]) for x in (xa, xb))
        if ea.shape == eb.shape and np.array_equal(ea, eb):
            return np.zeros((0, 5))
        raise


def _eaf(final: pd.DataFrame, refs: dict, quality: pd.DataFrame, arena: str, distance: str,
         a: str, baseline: str, sweep_dir: Path) -> tuple[list[Path], str]:
    """EAF difference of algorithm ``a`` against the baseline at their most different state."""
    import moocore

    med = quality.groupby(["algorithm", "state"])["hv_norm"].median().unstack(0)
    if a not in med or baseline not in med:
        return [], ""
    gap = (med[a] - med[baseline]).abs().dropna()
    if gap.empty:
        return [], ""
    state = int(gap.idxmax())
    ref = refs[(arena, distance, state)]
    sets = {}
    for alg in (a, baseline):
        g = final[(final["algorithm"] == alg) & (final["state"] == state)]
        seeds = sorted(g["seed"].unique())
        rows = []
        for k, s in enumerate(seeds, start=1):
            F = (g[g["seed"] == s][["f1_s", "f2_J"]].to_numpy(float) - ref["ideal"]) / ref["scale"]
            rows.append(np.column_stack([F, np.full(len(F), k)]))
        sets[alg] = (np.vstack(rows) if rows else np.zeros((0, 3)), len(seeds))
    (xa, na), (xb, nb) = sets[a], sets[baseline]
    if na == 0 or nb == 0 or len(xa) == 0 or len(xb) == 0:
        return [], ""
    rect = eaf_rectangles(xa, xb)
    surfaces = []
    for alg, (x, _) in sets.items():
        s = moocore.eaf(x[:, :2], x[:, 2], percentiles=[10, 50, 90])
        surfaces.append(pd.DataFrame({"algorithm": alg, "percentile": s[:, 2],
                                      "f1_norm": s[:, 0], "f2_norm": s[:, 1]}))
    stem = f"{arena}_{distance}_{a}_vs_{baseline}"
    csv = sweep_dir / f"front_eaf_{stem}.csv"
    eaf = pd.concat(surfaces, ignore_index=True)
    atomic_write(csv, lambda p: eaf.to_csv(p, index=False))

    from matplotlib import colormaps
    from matplotlib.collections import PolyCollection
    from matplotlib.figure import Figure

    n = max(na, nb)
    # bottom row: a zoom on the knee of the reference front (closest to the ideal point,
    # where the planner's decision rule picks), since the bands are thin at full scale
    knee = ref["front_n"][np.argmin(np.hypot(ref["front_n"][:, 0], ref["front_n"][:, 1]))]
    views = ((-0.05, REF_POINT[0] + 0.2, -0.05, REF_POINT[1] + 0.2),
             (knee[0] - 0.08, knee[0] + 0.08, knee[1] - 0.08, knee[1] + 0.08))
    fig = Figure(figsize=(11, 9))
    axes = fig.subplots(2, 2)
    medians = {}
    for alg in (a, baseline):
        s = moocore.eaf(sets[alg][0][:, :2], sets[alg][0][:, 2], percentiles=[50])
        medians[alg] = s[np.argsort(s[:, 0])]
    for row, (xl, xh, yl, yh) in enumerate(views):
        for col, (sign, who) in enumerate(((1, a), (-1, baseline))):
            ax = axes[row, col]
            r = rect[rect[:, 4] * sign > 0]
            x1, y1 = r[:, 0], r[:, 1]
            x2, y2 = np.minimum(r[:, 2], views[0][1]), np.minimum(r[:, 3], views[0][3])
            # one collection: tens of thousands of separate patches take minutes to draw
            verts = np.stack([np.column_stack(c) for c in
                              ((x1, y1), (x2, y1), (x2, y2), (x1, y2))], axis=1)
            ax.add_collection(PolyCollection(verts, facecolors=colormaps["Greys"](
                0.25 + 0.75 * np.abs(r[:, 4]) / n), edgecolors="none", linewidths=0))
            for alg, style in ((a, "-"), (baseline, "--")):
                ax.step(medians[alg][:, 0], medians[alg][:, 1], where="post", ls=style,
                        color="C0" if alg == a else "C3", label=f"{alg}: median attainment")
            ax.plot(ref["front_n"][:, 0], ref["front_n"][:, 1], ".", ms=3, color="k",
                    label="reference front")
            ax.set_xlim(xl, xh)
            ax.set_ylim(yl, yh)
            ax.set_xlabel("time f1 (normalised)")
            ax.set_ylabel("energy f2 (normalised)")
            ax.set_title(f"where {who} attains more often" + (" (zoom: knee)" if row else ""),
                         fontsize=10)
    axes[0, 0].legend(fontsize=8, loc="upper right")
    # advantage: area of the normalised box [0, 1.1]^2 weighted by the difference in the
    # fraction of runs attaining it
    cx1, cy1 = np.clip(rect[:, 0], 0, REF_POINT[0]), np.clip(rect[:, 1], 0, REF_POINT[1])
    cx2, cy2 = np.clip(rect[:, 2], 0, REF_POINT[0]), np.clip(rect[:, 3], 0, REF_POINT[1])
    weight = (cx2 - cx1) * (cy2 - cy1) * rect[:, 4] / n
    adv_a, adv_b = float(weight[weight > 0].sum()), float(-weight[weight < 0].sum())
    fig.suptitle(f"EAF difference {a} vs {baseline}, {arena} state {state} ({distance}), "
                 f"{na} vs {nb} seeds; darker: larger difference in runs attaining")
    fig.tight_layout()
    png = sweep_dir / f"fig_front_eaf_{stem}.png"
    save_png(fig, png, dpi=100)
    note = (f"{arena} ({distance}), state {state} (largest median hv_norm gap): {a} vs "
            f"{baseline}, attainment advantage (area x run fraction in the normalised "
            f"[0, 1.1]^2 box) {adv_a:.4f} for {a}, {adv_b:.4f} for {baseline}")
    return [csv, png], note


def write_front_quality(sweep_dir: str | Path, *, baseline: str = DEFAULT_BASELINE) -> list[Path]:
    """Write every front-quality file of a fronts sweep folder; returns the paths."""
    sweep_dir = Path(sweep_dir)
    points, cpu, jobs = load(sweep_dir)
    refs = reference_fronts(points)
    scores = score(points, refs, jobs)
    budgets = {j["budget.evaluations"] for j in jobs}
    is_final = scores["checkpoint"] == scores["budget.evaluations"]
    quality = scores[is_final].drop(columns="checkpoint").copy()
    quality = quality.merge(score_regret(points, refs, jobs, RUN_KEYS), on=[*RUN_KEYS, "state"],
                            how="left")
    cpu_final = cpu[cpu["checkpoint"] == cpu["budget.evaluations"]]
    quality = quality.merge(cpu_final[[*RUN_KEYS, "state", "cpu_s"]], on=[*RUN_KEYS, "state"],
                            how="left")
    quality = quality.sort_values([*RUN_KEYS, "state"], kind="stable").reset_index(drop=True)
    files = []
    path = sweep_dir / "front_quality.csv"
    atomic_write(path, lambda p: quality.to_csv(p, index=False))
    files.append(path)

    state_rows = []
    seen = set()
    for job in jobs:
        for st in job["states"]:
            key = (job["arena"], job["planner.distance"], st["index"])
            if key in seen:
                continue
            seen.add(key)
            ref = refs.get(key)
            state_rows.append({
                "arena": key[0], "planner.distance": key[1], "state": key[2],
                "kind": st["kind"], "note": st["note"], "x_m": st["pose"][0],
                "y_m": st["pose"][1], "heading_rad": st["pose"][2],
                "reference_points": 0 if ref is None else len(ref["front"]),
                "ideal_f1_s": math.nan if ref is None else ref["ideal"][0],
                "ideal_f2_J": math.nan if ref is None else ref["ideal"][1],
                "nadir_f1_s": math.nan if ref is None else ref["nadir"][0],
                "nadir_f2_J": math.nan if ref is None else ref["nadir"][1]})
    states = pd.DataFrame(state_rows).sort_values(["arena", "planner.distance", "state"])
    path = sweep_dir / "front_states.csv"
    atomic_write(path, lambda p: states.to_csv(p, index=False))
    files.append(path)

    # per run: the mean over states (igd_plus and the regrets over the states with a front)
    per_run = (quality.groupby(RUN_KEYS, sort=True)
               .agg(hv_norm=("hv_norm", "mean"), igd_plus=("igd_plus", "mean"),
                    **{c: (c, "mean") for c in REGRET_COLUMNS},
                    states=("state", "count"),
                    empty_states=("n_points", lambda s: int((s == 0).sum())),
                    cpu_s=("cpu_s", "sum"))
               .reset_index())

    # anytime: at the largest budget of each group, medians over seeds and states
    any_rows = []
    figures = []
    eaf_notes = []
    for (arena, distance), g in scores.groupby(GROUP, sort=True):
        top = g["budget.evaluations"].max()
        g = g[g["budget.evaluations"] == top]
        c = cpu[(cpu["arena"] == arena) & (cpu["planner.distance"] == distance)
                & (cpu["budget.evaluations"] == top)]
        hv_med = g.groupby(["algorithm", "checkpoint"])["hv_norm"].median()
        cpu_med = c.groupby(["algorithm", "checkpoint"])["cpu_s"].median()
        curves = pd.DataFrame({"median_hv_norm": hv_med, "median_cpu_s": cpu_med}).reset_index()
        curves.insert(0, "planner.distance", distance)
        curves.insert(0, "arena", arena)
        curves.insert(2, "budget.evaluations", top)
        any_rows.append(curves)
        png = sweep_dir / f"fig_front_anytime_{arena}_{distance}.png"
        _fig_anytime(curves, arena, distance, png)
        figures.append(png)
        fin = points[(points["arena"] == arena) & (points["planner.distance"] == distance)
                     & (points["budget.evaluations"] == top) & (points["checkpoint"] == top)]
        qual = quality[(quality["arena"] == arena) & (quality["planner.distance"] == distance)
                       & (quality["budget.evaluations"] == top)]
        algs = sorted(qual["algorithm"].unique())
        for a in (algs if baseline in algs else []):
            if a == baseline:
                continue
            made, note = _eaf(fin, refs, qual, arena, distance, a, baseline, sweep_dir)
            figures += made
            if note:
                eaf_notes.append(note)
    anytime = pd.concat(any_rows, ignore_index=True)
    path = sweep_dir / "front_anytime.csv"
    atomic_write(path, lambda p: anytime.to_csv(p, index=False))
    files.append(path)

    stats, stats_note = _stats(per_run, baseline)
    if stats is not None:
        path = sweep_dir / "front_quality_stats.csv"
        atomic_write(path, lambda p: stats.to_csv(p, index=False))
        files.append(path)

    path = sweep_dir / "front_quality.md"
    atomic_write_text(path, _markdown(per_run, states, stats, stats_note, eaf_notes, figures,
                                      sorted(budgets), baseline))
    files.append(path)
    return files + figures


def _markdown(per_run: pd.DataFrame, states: pd.DataFrame, stats: pd.DataFrame | None,
              stats_note: str, eaf_notes: list[str], figures: list[Path],
              budgets: list[int], baseline: str) -> str:
    table = (per_run.groupby([*GROUP, "budget.evaluations", "algorithm"], sort=True)
             .agg(runs=("seed", "count"), hv_norm_median=("hv_norm", "median"),
                  hv_norm_min=("hv_norm", "min"), igd_plus_median=("igd_plus", "median"),
                  **{f"{c}_median": (c, "median") for c in REGRET_METRICS},
                  empty_states=("empty_states", "sum"),
                  cpu_s_per_state=("cpu_s", lambda s: float(np.median(s)))))
    n_states = per_run.groupby(GROUP)["states"].max()
    table["cpu_s_per_state"] = [v / n_states[k[:2]] for k, v in table["cpu_s_per_state"].items()]
    lines = [
        "# Same-state front quality",
        "",
        "Every optimiser at the same fixed states of each arena (experiments/fronts/states.py).",
        "Per state, the reference front is the non-dominated union of every final front at "
        f"the largest budget ({max(budgets)} evaluations where present); objectives are "
        "normalised by its ideal and nadir points, reference point (1.1, 1.1). `hv_norm` = "
        "HV / HV(reference front), higher is better, 1 at best; `igd_plus` = IGD+ to the "
        "reference front, lower is better. Per run, both are means over the states "
        "(IGD+ over the states with a feasible front). CPU s per state are measured "
        "(median over runs) and are not part of the byte-identical values.",
        "",
        table.reset_index().to_markdown(index=False, floatfmt=".4g"),
        "",
        "## The decision",
        "",
        "How far the point each rule picks on an algorithm's front lies from the point it "
        "picks on the reference front, in one yardstick per state: g = the sum of objectives "
        "normalised by the reference front's ideal and nadir (experiments/fronts/regret.py). "
        "`regret` is the paper's rule (min-max over the algorithm's own front): g(its pick) - "
        "g(the rule's pick on the reference front) = `decision_loss` (g(its pick) - the least "
        "g on its front: the cost of normalising by the front's own extent) + `front_loss` "
        "(the least g on its front - the least on the reference front: the front's own "
        "shortfall). `regret_fixed` is the same for the fixed rule (planner.decision=fixed: "
        "objectives divided by the state's null-move objectives, or planner.decision_scale) "
        "= `decision_loss_fixed` + `front_loss` + `ref_offset_fixed` (the least g on the "
        "reference front - g of the fixed rule's pick there, <= 0). All lower is better, 0 "
        "at best; per run, means over the states with a front (front_quality.csv has them "
        "per state). The statistics Holm-adjust these comparisons as a family of their own "
        f"(`{DECISION_FAMILY}`).",
        "",
        "## Statistics",
        "",
    ]
    if stats is not None:
        from experiments.report.statspage import comparison_view

        keys = [*GROUP, "budget.evaluations"]
        lines += [f"Each algorithm against `{baseline}` on the per-run means "
                  "(experiments.report.stats.compare: exact Mann-Whitney U or the exact "
                  "permutation test with ties, Hodges-Lehmann shift and A12 with 95 % "
                  "intervals, TOST within +-1 % of the baseline median; Holm within "
                  "two exploratory families, `exploratory` (hv_norm, igd_plus) and "
                  f"`{DECISION_FAMILY}` (the decision's metrics); docs/statistics.md). "
                  "Every column: front_quality_stats.csv.", "",
                  comparison_view(stats, keys, baseline, str, with_keys=True)
                  .to_markdown(index=False, disable_numparse=True), ""]
    else:
        lines += [stats_note, ""]
    lines += ["## Empirical attainment", ""]
    lines += [f"- {n}" for n in eaf_notes] or ["- (needs the baseline and one other algorithm)"]
    lines += ["", "## States", "", states.to_markdown(index=False, floatfmt=".4g"), "",
              "## Figures", ""]
    lines += [f"![{f.stem}]({f.name})" for f in figures if f.suffix == ".png"]
    surfaces = [f for f in figures if f.suffix != ".png"]
    if surfaces:  # the EAF surfaces behind the figures: data, not images
        lines += ["", "The attainment surfaces behind the EAF figures: "
                  + ", ".join(f"[{f.name}]({f.name})" for f in surfaces) + "."]
    return "\n".join(lines) + "\n"
