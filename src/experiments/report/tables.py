"""The report's tables as DataFrames: Table III per group, Tables I/II per step, one row per run."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
import pandas as pd

from experiments.rundir.reading import flatten

from .naming import Names, method_key, method_name, natural, value_key
from .sweep import Run, Sweep

# Table III columns: (column stem, summary.json key, scale)
TOTALS: tuple[tuple[str, str, float], ...] = (
    ("energy_kJ", "total_energy_J", 1e-3), ("time_s", "total_time_s", 1.0),
    ("steps", "steps", 1.0), ("physical_energy_kJ", "physical_energy_J", 1e-3),
    ("physical_time_s", "physical_time_s", 1.0))
# the primary endpoints with a verdict against the baseline: the paper's totals, then what
# the robots spend (E1 + E2, t1 + t2)
VERDICT_METRICS: tuple[str, ...] = ("total_energy_J", "total_time_s", "physical_energy_J",
                                    "physical_time_s")
# the verdicts and relative differences of the first version of the table (the totals and
# steps); the physical ones came later and follow every older column
_FIRST_VERDICTS = VERDICT_METRICS[:2]
_FIRST_REL = ("energy_kJ", "time_s", "steps")
_LATER_REL = ("physical_energy_kJ", "physical_time_s")


def _mean_std(values: list[float]) -> tuple[float, float]:
    if not values:
        return math.nan, math.nan
    a = np.asarray(values, dtype=float)
    return float(a.mean()), float(a.std(ddof=1)) if len(a) > 1 else math.nan


def group_sort_key(group: tuple[str, ...]) -> tuple[Any, ...]:
    return (natural(group[0]), *(value_key(v) for v in group[1:]))


def combos(sweep: Sweep, baseline: str) -> list[tuple[tuple[str, ...], str]]:
    """(group, algorithm) pairs that have at least one run, in table order."""
    seen = {(sweep.group_of(r), r.algorithm) for r in sweep.runs
            if r.arena is not None and r.algorithm is not None}
    return sorted(seen, key=lambda c: (group_sort_key(c[0]), method_key(c[1], baseline)))


def by_combo(sweep: Sweep) -> dict[tuple[tuple[str, ...], str | None], list[Run]]:
    out: dict[tuple[tuple[str, ...], str | None], list[Run]] = {}
    for r in sweep.runs:
        out.setdefault((sweep.group_of(r), r.algorithm), []).append(r)
    return out


def table3(sweep: Sweep, baseline: str, stats: pd.DataFrame | None = None, *,
           names: Names = method_name) -> pd.DataFrame:
    """Per group and algorithm: counts, success rate, mean and sample std of the totals over
    the runs that reached the goal, the relative difference to the baseline, planning CPU
    seconds per step, and the verdicts of the U test against the baseline on the primary
    endpoints (``VERDICT_METRICS``: the paper's totals, then physical energy and time)."""
    keys = sweep.group_keys
    runs_of = by_combo(sweep)
    verdicts: dict[tuple[Any, ...], str] = {}
    if stats is not None and len(stats):
        from .stats import verdict

        better = stats.attrs.get("higher_is_better", {})
        for row in stats.to_dict("records"):
            if row["metric"] in VERDICT_METRICS:
                g = tuple(str(row[k]) for k in keys)
                verdicts[(row["metric"], row["algorithm"], g)] = verdict(
                    row, better.get(row["metric"], False))
    rows = []
    for group, alg in combos(sweep, baseline):
        mine = runs_of.get((group, alg), [])
        done = [r for r in mine if r.finished]
        ok = [r.summary for r in done if r.reached and r.summary is not None]
        row: dict[str, Any] = dict(zip(keys, group, strict=True))
        row.update({
            "algorithm": alg, "method": names(alg),
            "runs": len(done), "reached": len(ok),
            "success_rate": len(ok) / len(done) if done else math.nan,
            "incomplete": sum(r.status == "incomplete" for r in mine),
            "missing": sum(r.status == "missing" for r in mine),
        })
        for col, key, scale in TOTALS:
            row[f"{col}_mean"], row[f"{col}_std"] = _mean_std([s[key] * scale for s in ok])
        cpu = [s["planning_cpu_s"] / s["steps"] for s in (r.summary for r in done)
               if s is not None and s.get("planning_cpu_s") is not None and s["steps"]]
        row["planning_cpu_s_per_step_mean"], row["planning_cpu_s_per_step_std"] = \
            _mean_std(cpu)
        for m in VERDICT_METRICS:
            row[f"verdict_{m}"] = ("baseline" if alg == baseline
                                   else verdicts.get((m, alg, group), ""))
        # noise (boxpush.noise): runs with a contact, and how far belief was from truth
        fin = [r.summary for r in done if r.summary is not None]
        row["collision_rate"] = (sum(1 for s in fin if (s.get("collisions") or 0) > 0)
                                 / len(fin) if fin else math.nan)
        gaps = [100.0 * (s["perceived_energy_J"] - s["total_energy_J"]) / s["total_energy_J"]
                for s in ok if s.get("perceived_energy_J") is not None and s["total_energy_J"]]
        row["perceived_energy_gap_pct_mean"] = (sum(gaps) / len(gaps)) if gaps else math.nan
        rows.append(row)
    stems = [f"{c}_{s}" for c, _, _ in TOTALS for s in ("mean", "std")]
    cols = [*keys, "algorithm", "method", "runs", "reached", "success_rate", "incomplete",
            "missing", *stems]
    extra = ["planning_cpu_s_per_step_mean", "planning_cpu_s_per_step_std",
             *(f"verdict_{m}" for m in _FIRST_VERDICTS), "collision_rate",
             "perceived_energy_gap_pct_mean"]
    later_verdicts = [f"verdict_{m}" for m in VERDICT_METRICS if m not in _FIRST_VERDICTS]
    df = pd.DataFrame(rows, columns=cols + extra + later_verdicts)
    base_of = {tuple(r[k] for k in keys): r for r in rows if r["algorithm"] == baseline}
    for col in (*_FIRST_REL, *_LATER_REL):
        rel = []
        for r in rows:
            b_row = base_of.get(tuple(r[k] for k in keys))
            b = b_row[f"{col}_mean"] if b_row else math.nan
            v = r[f"{col}_mean"]
            rel.append(math.nan if r["algorithm"] == baseline or not b or math.isnan(b)
                       else 100.0 * (v - b) / b)
        df[f"rel_{col}_vs_{baseline}_pct"] = rel
    # the columns of the first version of this table first, the newer ones after them
    rel_cols = {c: f"rel_{c}_vs_{baseline}_pct" for c in (*_FIRST_REL, *_LATER_REL)}
    return df[cols + [rel_cols[c] for c in _FIRST_REL] + extra
              + [rel_cols[c] for c in _LATER_REL] + later_verdicts]


def steps_table(sweep: Sweep, baseline: str, *, names: Names = method_name) -> pd.DataFrame:
    """Per group, algorithm and step: mean and std of chosen f2 (J), f1 (s) and the physical
    energy e1+e2 and time t1+t2, over the finished runs that have that step (count n)."""
    keys = sweep.group_keys
    cols = [*keys, "algorithm", "method", "step", "n"]
    values = ["energy_J", "time_s", "physical_energy_J", "physical_time_s"]
    cols += [f"{v}_{s}" for v in values for s in ("mean", "std")]
    d = sweep.steps
    if d is None or not len(d):
        return pd.DataFrame(columns=cols)
    owners = np.unique(d["_run"].to_numpy())
    info = pd.DataFrame([[*sweep.group_of(sweep.runs[i]), sweep.runs[i].algorithm]
                         for i in owners], index=owners, columns=[*keys, "algorithm"])
    frame = pd.DataFrame({"step": d["step"].astype(int).to_numpy(),
                          "energy_J": d["f2"].to_numpy(), "time_s": d["f1"].to_numpy(),
                          "physical_energy_J": (d["e1"] + d["e2"]).to_numpy(),
                          "physical_time_s": (d["t1"] + d["t2"]).to_numpy()})
    for c in (*keys, "algorithm"):
        frame[c] = info[c].reindex(d["_run"].to_numpy()).to_numpy()
    g = frame.groupby([*keys, "algorithm", "step"], sort=False)
    out = g[values].agg(["mean", "std"])
    out.columns = [f"{v}_{s}" for v, s in out.columns]
    out["n"] = g.size()
    out = out.reset_index()
    out["method"] = out["algorithm"].map(names)
    order = sorted(range(len(out)), key=lambda i: (
        group_sort_key(tuple(out[k].iat[i] for k in keys)),
        method_key(out["algorithm"].iat[i], baseline), int(out["step"].iat[i])))
    return out.iloc[order][cols].reset_index(drop=True)


def runs_table(sweep: Sweep, *, names: Names = method_name) -> pd.DataFrame:
    """One row per run: identity, status, the summary flattened (model.*, versions.*), and
    arena_geometry and config JSON-encoded."""
    lead = ["run_dir", "arena", "algorithm", "method", "seed", "status", "problem", "message",
            "steps", "total_energy_J", "total_time_s", "physical_energy_J", "physical_time_s",
            "min_clearance_m", "evaluations", "wall_clock_s", "distance", "budget_evaluations",
            "config_hash"]
    rows = []
    # the sub-dicts (model, versions, arena_geometry) are mostly equal between runs: each
    # distinct one is flattened or encoded once
    memo: dict[str, tuple[Any, dict[str, Any]]] = {}
    for r in sweep.runs:
        row: dict[str, Any] = {"run_dir": r.name, "arena": r.arena, "algorithm": r.algorithm,
                               "method": names(r.algorithm) if r.algorithm else None,
                               "seed": r.seed, "status": r.status, "problem": r.problem}
        for key, value in (r.summary or {}).items():
            if key in ("arena", "algorithm", "seed", "status"):
                continue
            if not isinstance(value, (dict, list)):
                row[key] = value
                continue
            last = memo.get(key)
            if last is not None and last[0] == value:
                row.update(last[1])
                continue
            if key in ("arena_geometry", "config") or key not in ("model", "versions"):
                cells = {key: json.dumps(value, sort_keys=True)}
            elif isinstance(value, dict):
                cells = {k: (json.dumps(v, sort_keys=True) if isinstance(v, list) else v)
                         for k, v in flatten(key, value).items()}
            else:
                cells = {key: json.dumps(value, sort_keys=True)}
            if key != "config":  # a config differs in every run (its seed)
                memo[key] = (value, cells)
            row.update(cells)
        rows.append(row)
    extra = sorted({k for row in rows for k in row} - set(lead))
    df = pd.DataFrame(rows, columns=lead + extra)
    for col in ("seed", "steps", "evaluations", "budget_evaluations"):
        df[col] = pd.array([None if v is None or (isinstance(v, float) and math.isnan(v))
                            else int(v) for v in df[col]], dtype="Int64")
    return df
