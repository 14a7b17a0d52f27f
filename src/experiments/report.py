"""Sweep reports: Table III, Tables I/II, runs.csv, trajectory and front figures, report.md."""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

# Display names; anything else is shown upper-cased. NSGA-II comes first, as in the paper.
METHOD_NAMES: dict[str, str] = {"nsga2": "NSGA-II", "mopso": "MOPSO"}
METHOD_ORDER: tuple[str, ...] = ("nsga2", "mopso")
BASELINE = "nsga2"  # relative differences are taken against this algorithm
FINISHED = ("reached", "max_steps", "stuck")  # planner statuses (boxpush.STATUSES)

# Table III of Ghosh et al. 2012, as published: sums of the chosen objective values.
PAPER_TABLE3: tuple[tuple[str, str, float, float, int], ...] = (
    ("1", "NSGA-II", 38.115, 696.57, 11),
    ("1", "MOPSO", 33.302, 649.51, 10),
    ("2", "NSGA-II", 56.235, 857.94, 13),
    ("2", "MOPSO", 52.886, 810.36, 13),
)

SUMMARY_REQUIRED: tuple[str, ...] = (
    "arena", "algorithm", "seed", "status", "steps", "total_energy_J", "total_time_s",
    "physical_energy_J", "physical_time_s",
)
STEPS_REQUIRED: tuple[str, ...] = (
    "step", "x", "y", "heading", "x_next", "y_next", "heading_next",
    "t1", "t2", "f1", "e1", "e2", "f2",
)
FRONTS_REQUIRED: tuple[str, ...] = ("step", "f1", "f2", "chosen")
RUN_MARKERS: tuple[str, ...] = ("steps.csv", "fronts.csv", "recording.rrd")
DIR_NAME = re.compile(r"^(?P<arena>.+?)_(?P<algorithm>.+)_seed(?P<seed>\d+)$")
# pandas >= 3.1 always parses floats exactly and deprecates the switch; older ones need it.
_PD = tuple(int(p) for p in re.findall(r"\d+", pd.__version__)[:2])
_FLOAT_KW: dict[str, Any] = {} if _PD >= (3, 1) else {"float_precision": "round_trip"}
COLOURS: tuple[str, ...] = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple",
                            "tab:brown", "tab:pink", "tab:olive", "tab:cyan", "tab:gray")


class ReportError(ValueError):
    """The sweep directory does not exist or holds no run directories."""


@dataclass
class ReportResult:
    """Files written (in writing order) and the warnings about damaged or odd runs."""

    files: list[Path] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


@dataclass
class Run:
    """One (arena, algorithm, seed) of the sweep, found on disk or expected but missing.

    ``status`` is the planner's status (reached, max_steps, stuck) for a complete run, else
    ``incomplete`` (no valid summary.json), ``missing`` (no directory) or ``duplicate``
    (a second directory for the same arena, algorithm and seed; left out of the tables).
    """

    name: str  # directory name ("" for missing runs)
    arena: str | None
    algorithm: str | None
    seed: int | None
    status: str
    problem: str = ""  # why a run is incomplete, missing or duplicate
    summary: dict[str, Any] | None = None
    steps: pd.DataFrame | None = None
    fronts: pd.DataFrame | None = None

    @property
    def finished(self) -> bool:
        return self.summary is not None and self.status in FINISHED

    @property
    def reached(self) -> bool:
        return self.finished and self.status == "reached"


# ---------------------------------------------------------------------------- naming, order

def method_name(algorithm: str) -> str:
    """Display name of an algorithm: mopso -> MOPSO, nsga2 -> NSGA-II, else upper-cased."""
    return METHOD_NAMES.get(algorithm, algorithm.upper())


def _natural(s: str) -> tuple[tuple[int, Any], ...]:
    # map2 before map10; ints and strings never compared with each other
    return tuple((0, int(p)) if p.isdigit() else (1, p) for p in re.split(r"(\d+)", s) if p)


def _method_key(algorithm: str) -> tuple[int, tuple[tuple[int, Any], ...]]:
    rank = METHOD_ORDER.index(algorithm) if algorithm in METHOD_ORDER else len(METHOD_ORDER)
    return rank, _natural(algorithm)


def _run_key(r: Run) -> tuple[Any, ...]:
    return (_natural(r.arena or ""), _method_key(r.algorithm or ""),
            -1 if r.seed is None else r.seed, r.name)


# ---------------------------------------------------------------------------- loading

class _Damaged(Exception):
    """A run file cannot be used; the message says why (without the path)."""


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _read_summary(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise _Damaged(f"cannot be read ({_first_line(exc)})") from None
    except json.JSONDecodeError as exc:
        raise _Damaged(f"not valid JSON ({_first_line(exc)})") from None
    if not isinstance(data, dict):
        raise _Damaged(f"must be a JSON object, got {type(data).__name__}")
    absent = [k for k in SUMMARY_REQUIRED if k not in data]
    if absent:
        raise _Damaged(f"missing key(s) {', '.join(absent)}")
    for key in ("arena", "algorithm", "status"):
        if not isinstance(data[key], str) or not data[key]:
            raise _Damaged(f"{key}={data[key]!r}: must be a non-empty string")
    for key in ("seed", "steps"):
        if not isinstance(data[key], int) or isinstance(data[key], bool) or data[key] < 0:
            raise _Damaged(f"{key}={data[key]!r}: must be a non-negative integer")
    for key in ("total_energy_J", "total_time_s", "physical_energy_J", "physical_time_s"):
        if not _is_number(data[key]) or not math.isfinite(data[key]):
            raise _Damaged(f"{key}={data[key]!r}: must be a finite number")
    return data


def _read_csv(path: Path, required: Iterable[str]) -> pd.DataFrame:
    try:
        # round_trip: the values are exactly the ones written with repr
        df = pd.read_csv(path, **_FLOAT_KW)
    except (OSError, UnicodeDecodeError, pd.errors.ParserError, pd.errors.EmptyDataError,
            ValueError) as exc:
        raise _Damaged(f"not a readable CSV ({_first_line(exc)})") from None
    absent = [c for c in required if c not in df.columns]
    if absent:
        raise _Damaged(f"missing column(s) {', '.join(absent)}")
    for c in required:
        if len(df) == 0:
            df[c] = df[c].astype(float)
        elif not pd.api.types.is_numeric_dtype(df[c]):
            raise _Damaged(f"column {c} is not numeric")
        elif df[c].isna().any():
            raise _Damaged(f"column {c} has empty values")
    return df


def _overrides(run_dir: Path) -> dict[str, str]:
    """arena, algorithm, seed from Hydra's .hydra/overrides.yaml (``- arena=map1``)."""
    path = run_dir / ".hydra" / "overrides.yaml"
    if not path.is_file():
        return {}
    try:
        items = yaml.safe_load(path.read_text(encoding="utf-8")) or []
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return {}
    out = {}
    for item in items if isinstance(items, list) else []:
        if isinstance(item, str) and "=" in item:
            key, value = item.split("=", 1)
            key = key.lstrip("+~")
            if key in ("arena", "algorithm", "seed"):
                out[key] = value.strip()
    return out


def _identity_from_dir(run_dir: Path) -> tuple[str | None, str | None, int | None]:
    found = _overrides(run_dir)
    m = DIR_NAME.match(run_dir.name)
    if m:  # the name only fills what the overrides do not say
        for key in ("arena", "algorithm", "seed"):
            found.setdefault(key, m.group(key))
    seed = found.get("seed")
    return (found.get("arena"), found.get("algorithm"),
            int(seed) if seed is not None and seed.isdigit() else None)


def _looks_like_run(d: Path) -> bool:
    return ((d / "summary.json").exists() or (d / ".hydra").is_dir()
            or any((d / m).exists() for m in RUN_MARKERS) or any(d.glob("*.tmp")))


def _check_totals(run: Run, where: Path, warn: list[str]) -> None:
    """Cross-check summary.json against steps.csv; disagreement is a warning, not an error."""
    s, df = run.summary, run.steps
    assert s is not None and df is not None
    checks = [("steps", float(s["steps"]), float(len(df))),
              ("total_energy_J", s["total_energy_J"], float(df["f2"].sum())),
              ("total_time_s", s["total_time_s"], float(df["f1"].sum())),
              ("physical_energy_J", s["physical_energy_J"], float((df["e1"] + df["e2"]).sum())),
              ("physical_time_s", s["physical_time_s"], float((df["t1"] + df["t2"]).sum()))]
    bad = [f"{k}={a!r} vs {b!r}" for k, a, b in checks
           if not math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9)]
    if bad:
        warn.append(f"{where}: summary.json disagrees with steps.csv ({'; '.join(bad)})")
    if len(df) and list(df["step"]) != list(range(1, len(df) + 1)):
        warn.append(f"{where}: steps.csv step numbers are not 1..{len(df)} in order")


def _load_run(d: Path, warn: list[str]) -> Run:
    summary_path = d / "summary.json"
    problem = ""
    if summary_path.exists():
        try:
            summary = _read_summary(summary_path)
        except _Damaged as exc:
            problem = f"summary.json damaged: {exc}"
            warn.append(f"{summary_path}: {exc}")
        else:
            run = Run(name=d.name, arena=summary["arena"], algorithm=summary["algorithm"],
                      seed=summary["seed"], status=summary["status"], summary=summary)
            for attr, fname, required, used_by in (
                    ("steps", "steps.csv", STEPS_REQUIRED, "the step table and trajectories"),
                    ("fronts", "fronts.csv", FRONTS_REQUIRED, "the front figures")):
                path = d / fname
                if not path.is_file():
                    warn.append(f"{path}: missing in a complete run (left out of {used_by})")
                    continue
                try:
                    setattr(run, attr, _read_csv(path, required))
                except _Damaged as exc:
                    warn.append(f"{path}: {exc} (left out of {used_by})")
            if run.steps is not None:
                _check_totals(run, d, warn)
            leftovers = sorted(p.name for p in d.glob("*.tmp"))
            if leftovers:
                warn.append(f"{d}: leftover temporary file(s) {', '.join(leftovers)} "
                            "beside a complete summary.json")
            return run
    else:
        present = sorted(p.name + ("/" if p.is_dir() else "") for p in d.iterdir())
        problem = ("no summary.json (the run did not finish; present: "
                   f"{', '.join(present) or 'nothing'})")
    arena, algorithm, seed = _identity_from_dir(d)
    if arena is None or algorithm is None or seed is None:
        warn.append(f"{d}: incomplete run whose arena/algorithm/seed cannot be told from "
                    ".hydra/overrides.yaml or the directory name")
    return Run(name=d.name, arena=arena, algorithm=algorithm, seed=seed,
               status="incomplete", problem=problem)


def load_sweep(sweep_dir: str | os.PathLike[str]) -> tuple[list[Run], list[str]]:
    """All runs of a sweep (found, incomplete, duplicate and missing), sorted, and warnings.

    Raises ReportError if the directory does not exist or holds no run directories.
    """
    root = Path(sweep_dir)
    if not root.is_dir():
        raise ReportError(f"sweep directory {str(root)!r}: does not exist or is not a directory")
    dirs = sorted((d for d in root.iterdir()
                   if d.is_dir() and not d.name.startswith(".") and _looks_like_run(d)),
                  key=lambda d: d.name)
    if not dirs:
        raise ReportError(f"sweep directory {str(root)!r}: contains no run directories "
                          "(subdirectories with summary.json, .hydra/, steps.csv, fronts.csv "
                          "or recording.rrd)")
    warn: list[str] = []
    runs = [_load_run(d, warn) for d in dirs]
    # fronts.csv absent from every complete run (a committed reference keeps fronts out of
    # git): one warning, not one per run
    no_fronts = [w for w in warn if w.endswith("fronts.csv: missing in a complete run "
                                               "(left out of the front figures)")]
    complete = sum(r.summary is not None for r in runs)
    if complete > 1 and len(no_fronts) == complete:
        warn = [w for w in warn if w not in no_fronts]
        warn.append(f"fronts.csv is missing in all {complete} complete runs (as in a committed "
                    "reference, where fronts stay out of git): no front figures")
    seen: dict[tuple[Any, Any, Any], Run] = {}
    for r in sorted(runs, key=lambda r: (not r.finished, r.name)):  # complete runs win
        key = (r.arena, r.algorithm, r.seed)
        if None in key:
            continue
        if key in seen:
            first = seen[key]
            msg = (f"same arena, algorithm and seed as {first.name} "
                   f"(left out of the tables)")
            warn.append(f"{root / r.name}: {msg}")
            r.status, r.problem = "duplicate", msg
        else:
            seen[key] = r
    # Missing: the cartesian product of the seen values minus what is on disk.
    arenas = {r.arena for r in runs if r.arena is not None}
    algorithms = {r.algorithm for r in runs if r.algorithm is not None}
    seeds = {r.seed for r in runs if r.seed is not None}
    for a in arenas:
        for g in algorithms:
            for s in seeds:
                if (a, g, s) not in seen:
                    runs.append(Run(name="", arena=a, algorithm=g, seed=s, status="missing",
                                    problem=f"no run directory (expected {a}_{g}_seed{s})"))
    runs.sort(key=_run_key)
    return runs, warn


# ---------------------------------------------------------------------------- tables

def _mean_std(values: list[float]) -> tuple[float, float]:
    if not values:
        return math.nan, math.nan
    a = np.asarray(values, dtype=float)
    return float(a.mean()), float(a.std(ddof=1)) if len(a) > 1 else math.nan


def _combos(runs: list[Run]) -> list[tuple[str, str]]:
    arenas = sorted({r.arena for r in runs if r.arena is not None}, key=_natural)
    algorithms = sorted({r.algorithm for r in runs if r.algorithm is not None}, key=_method_key)
    return [(a, g) for a in arenas for g in algorithms]


def table3(runs: list[Run]) -> pd.DataFrame:
    """Per arena and algorithm: means and sample stds (ddof=1) over runs that reached the goal.

    Totals as in the paper (sums of chosen f2 in kJ, f1 in s, number of steps) and the
    physical totals; counts of finished, reached, incomplete and missing runs; and for each
    method the relative difference of the means to NSGA-II on the same arena, in %.
    """
    rows = []
    for arena, alg in _combos(runs):
        group = [r for r in runs if r.arena == arena and r.algorithm == alg]
        done = [r for r in group if r.finished]
        ok = [r.summary for r in done if r.reached]
        row: dict[str, Any] = {
            "arena": arena, "algorithm": alg, "method": method_name(alg),
            "runs": len(done), "reached": len(ok),
            "success_rate": len(ok) / len(done) if done else math.nan,
            "incomplete": sum(r.status == "incomplete" for r in group),
            "missing": sum(r.status == "missing" for r in group),
        }
        for col, key, scale in (("energy_kJ", "total_energy_J", 1e-3),
                                ("time_s", "total_time_s", 1.0),
                                ("steps", "steps", 1.0),
                                ("physical_energy_kJ", "physical_energy_J", 1e-3),
                                ("physical_time_s", "physical_time_s", 1.0)):
            mean, std = _mean_std([s[key] * scale for s in ok if s is not None])
            row[f"{col}_mean"], row[f"{col}_std"] = mean, std
        rows.append(row)
    df = pd.DataFrame(rows, columns=[
        "arena", "algorithm", "method", "runs", "reached", "success_rate", "incomplete",
        "missing", "energy_kJ_mean", "energy_kJ_std", "time_s_mean", "time_s_std",
        "steps_mean", "steps_std", "physical_energy_kJ_mean", "physical_energy_kJ_std",
        "physical_time_s_mean", "physical_time_s_std"])
    for col in ("energy_kJ", "time_s", "steps"):
        rel = []
        for _, row in df.iterrows():
            base = df[(df["arena"] == row["arena"]) & (df["algorithm"] == BASELINE)]
            b = float(base[f"{col}_mean"].iloc[0]) if len(base) else math.nan
            v = float(row[f"{col}_mean"])
            rel.append(math.nan if row["algorithm"] == BASELINE or not b or math.isnan(b)
                       else 100.0 * (v - b) / b)
        df[f"rel_{col}_vs_nsga2_pct"] = rel
    return df


def steps_table(runs: list[Run]) -> pd.DataFrame:
    """Per arena, algorithm and step: mean and std of chosen f2 (J), f1 (s) and the physical
    energy e1+e2 and time t1+t2, over the finished runs that have that step (count n)."""
    frames = []
    for r in runs:
        if r.finished and r.steps is not None and len(r.steps):
            d = r.steps
            frames.append(pd.DataFrame({
                "arena": r.arena, "algorithm": r.algorithm, "step": d["step"].astype(int),
                "energy_J": d["f2"], "time_s": d["f1"],
                "physical_energy_J": d["e1"] + d["e2"], "physical_time_s": d["t1"] + d["t2"],
            }))
    cols = ["arena", "algorithm", "method", "step", "n"]
    values = ["energy_J", "time_s", "physical_energy_J", "physical_time_s"]
    cols += [f"{v}_{s}" for v in values for s in ("mean", "std")]
    if not frames:
        return pd.DataFrame(columns=cols)
    allsteps = pd.concat(frames, ignore_index=True)
    g = allsteps.groupby(["arena", "algorithm", "step"], sort=False)
    out = g[values].agg(["mean", "std"])
    out.columns = [f"{v}_{s}" for v, s in out.columns]
    out["n"] = g.size()
    out = out.reset_index()
    out["method"] = out["algorithm"].map(method_name)
    order = sorted(range(len(out)), key=lambda i: (_natural(out["arena"][i]),
                                                   _method_key(out["algorithm"][i]),
                                                   int(out["step"][i])))
    return out.iloc[order][cols].reset_index(drop=True)


def _flat(prefix: str, value: Any) -> dict[str, Any]:
    if isinstance(value, dict):
        out: dict[str, Any] = {}
        for k in value:
            out.update(_flat(f"{prefix}.{k}" if prefix else str(k), value[k]))
        return out
    return {prefix: value}


def runs_table(runs: list[Run]) -> pd.DataFrame:
    """One row per run: identity, status, the summary flattened (model.*, versions.*), and
    arena_geometry and config JSON-encoded."""
    lead = ["run_dir", "arena", "algorithm", "method", "seed", "status", "problem", "message",
            "steps", "total_energy_J", "total_time_s", "physical_energy_J", "physical_time_s",
            "min_clearance_m", "evaluations", "wall_clock_s", "distance", "budget_evaluations",
            "config_hash"]
    rows = []
    for r in runs:
        row: dict[str, Any] = {"run_dir": r.name, "arena": r.arena, "algorithm": r.algorithm,
                               "method": method_name(r.algorithm) if r.algorithm else None,
                               "seed": r.seed, "status": r.status, "problem": r.problem}
        for key, value in (r.summary or {}).items():
            if key in ("arena", "algorithm", "seed", "status"):
                continue
            if key in ("arena_geometry", "config") or (isinstance(value, (dict, list))
                                                       and key not in ("model", "versions")):
                row[key] = json.dumps(value, sort_keys=True)
            elif isinstance(value, dict):
                row.update({k: (json.dumps(v, sort_keys=True) if isinstance(v, list) else v)
                            for k, v in _flat(key, value).items()})
            else:
                row[key] = value
        rows.append(row)
    extra = sorted({k for row in rows for k in row} - set(lead))
    df = pd.DataFrame(rows, columns=lead + extra)
    for col in ("seed", "steps", "evaluations", "budget_evaluations"):
        df[col] = pd.array([None if v is None or (isinstance(v, float) and math.isnan(v))
                            else int(v) for v in df[col]], dtype="Int64")
    return df


# ---------------------------------------------------------------------------- markdown

def _fmt(mean: float, std: float, nd: int) -> str:
    if mean is None or math.isnan(mean):
        return ""
    if std is None or math.isnan(std):
        return f"{mean:.{nd}f} ± –"
    return f"{mean:.{nd}f} ± {std:.{nd}f}"


def _pct(v: float) -> str:
    return "" if math.isnan(v) else f"{v:+.2f} %"


def _md(df: pd.DataFrame) -> str:
    return df.to_markdown(index=False, disable_numparse=True)


def table3_markdown(t3: pd.DataFrame) -> str:
    """Table III layout (plus n, success rate, physical totals) and the relative differences."""
    view = pd.DataFrame({
        "World map": t3["arena"], "Method": t3["method"],
        "Total Energy (kJ)": [_fmt(m, s, 3) for m, s in zip(t3["energy_kJ_mean"],
                                                               t3["energy_kJ_std"], strict=True)],
        "Total Time (s)": [_fmt(m, s, 2) for m, s in zip(t3["time_s_mean"], t3["time_s_std"],
                                                            strict=True)],
        "Total No of steps": [_fmt(m, s, 2) for m, s in zip(t3["steps_mean"], t3["steps_std"],
                                                               strict=True)],
        "n (reached / runs)": [f"{a} / {b}" for a, b in zip(t3["reached"], t3["runs"],
                                                            strict=True)],
        "Success rate": ["" if math.isnan(v) else f"{100 * v:.0f} %" for v in t3["success_rate"]],
        "Physical energy (kJ)": [_fmt(m, s, 3) for m, s in zip(
            t3["physical_energy_kJ_mean"], t3["physical_energy_kJ_std"], strict=True)],
        "Physical time (s)": [_fmt(m, s, 2) for m, s in zip(
            t3["physical_time_s_mean"], t3["physical_time_s_std"], strict=True)],
        "Incomplete": t3["incomplete"].astype(str), "Missing": t3["missing"].astype(str),
    })
    rel = t3[t3["algorithm"] != BASELINE]
    rel_view = pd.DataFrame({
        "World map": rel["arena"], "Method": rel["method"],
        "Energy vs NSGA-II": [_pct(v) for v in rel["rel_energy_kJ_vs_nsga2_pct"]],
        "Time vs NSGA-II": [_pct(v) for v in rel["rel_time_s_vs_nsga2_pct"]],
        "Steps vs NSGA-II": [_pct(v) for v in rel["rel_steps_vs_nsga2_pct"]],
    })
    parts = [
        "# Table III: NSGA-II vs MOPSO (this sweep)", "",
        "Mean ± sample standard deviation (ddof = 1; – with a single run) over the runs that "
        "reached the goal; n counts them, runs counts the finished runs (reached, max_steps "
        "or stuck). Incomplete and missing runs are counted in their own columns and are not "
        "part of the success rate. Total energy and time are the paper's totals: sums over "
        "the steps of the chosen solutions' f2 and f1 (they include the predicted remaining "
        "cost t3/E3 and the penalty E4). Physical energy and time are the sums of E1 + E2 "
        "and t1 + t2: what the robots spend. Blank: no run reached the goal.", "",
        _md(view), "",
        "## Relative difference to NSGA-II", "",
        "(method - NSGA-II) / NSGA-II of the means above, per arena, in %; negative means "
        "less than NSGA-II. Blank where either mean is missing.", "",
        _md(rel_view) if len(rel_view) else "(no method other than NSGA-II)", "",
    ]
    return "\n".join(parts)


def steps_markdown(st: pd.DataFrame, combos: list[tuple[str, str]]) -> str:
    """Tables I and II: per arena and method, the per-step averages with their counts."""
    parts = ["# Tables I and II: energy and time per step", "",
             "Mean ± sample standard deviation, per step, over the finished runs that have "
             "that step (n; runs that reached the goal and runs that did not). Energy is the "
             "chosen f2 (J), time the chosen f1 (s), as in the paper; physical energy is "
             "E1 + E2, physical time t1 + t2.", ""]
    for arena, alg in combos:
        sub = st[(st["arena"] == arena) & (st["algorithm"] == alg)]
        parts += [f"## {method_name(alg)}, {arena}", ""]
        if not len(sub):
            parts += ["(no step data: no finished run with a readable steps.csv)", ""]
            continue
        view = pd.DataFrame({
            "Step": sub["step"].astype(str), "n": sub["n"].astype(str),
            "Average Energy (J)": [_fmt(m, s, 2) for m, s in zip(
                sub["energy_J_mean"], sub["energy_J_std"], strict=True)],
            "Average Time (s)": [_fmt(m, s, 2) for m, s in zip(
                sub["time_s_mean"], sub["time_s_std"], strict=True)],
            "Physical energy (J)": [_fmt(m, s, 2) for m, s in zip(
                sub["physical_energy_J_mean"], sub["physical_energy_J_std"], strict=True)],
            "Physical time (s)": [_fmt(m, s, 2) for m, s in zip(
                sub["physical_time_s_mean"], sub["physical_time_s_std"], strict=True)],
        })
        parts += [_md(view), ""]
    return "\n".join(parts)


def paper_table3_markdown() -> str:
    view = pd.DataFrame([(m, meth, f"{e:.3f}", f"{t:.2f}", str(n))
                         for m, meth, e, t, n in PAPER_TABLE3],
                        columns=["World map", "Method", "Total Energy (kJ)", "Total Time (s)",
                                 "Total No of steps"])
    return _md(view)


# ---------------------------------------------------------------------------- figures

def _save(fig: Any, path: Path) -> None:
    tmp = path.with_name(path.name + ".tmp")
    fig.savefig(tmp, format="png", dpi=110, metadata={"Software": None})
    os.replace(tmp, path)


def _colours(algorithms: list[str]) -> dict[str, str]:
    return {g: COLOURS[i % len(COLOURS)] for i, g in enumerate(algorithms)}


def plot_trajectories(runs: list[Run], arena: str, path: Path, warn: list[str]) -> bool:
    """Box-centre paths of all finished runs on one arena over its walls and obstacles."""
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, Polygon, Rectangle

    from boxpush import ModelParams
    from boxpush.kinematics import box_corners

    done = [r for r in runs if r.arena == arena and r.finished]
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
        warn.append(f"{ref.name}/summary.json: arena_geometry unusable ({_first_line(exc)}); "
                    f"no trajectory figure for {arena}")
        return False
    model = ref.summary.get("model") or {}
    epsilon = model.get("epsilon_m")
    algorithms = sorted({r.algorithm for r in runs if r.arena == arena}, key=_method_key)
    colours = _colours(algorithms)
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
        mine = [r for r in done if r.algorithm == g and r.steps is not None]
        for r in mine:
            d = r.steps
            if not len(d):
                continue
            segs = np.stack([d[["x", "y"]].to_numpy(), d[["x_next", "y_next"]].to_numpy()], 1)
            ax.add_collection(LineCollection(segs, colors=colours[g], lw=1.2, alpha=0.8))
            key = json.dumps(r.summary.get("model"), sort_keys=True)
            if key not in params_cache:
                try:
                    params_cache[key] = ModelParams.from_mapping(r.summary.get("model") or {})
                except (ValueError, TypeError) as exc:
                    warn.append(f"{r.name}/summary.json: model unusable for box outlines "
                                f"({_first_line(exc)})")
                    params_cache[key] = None
            if params_cache[key] is not None:
                poses = np.vstack([d[["x", "y", "heading"]].to_numpy(),
                                   d[["x_next", "y_next", "heading_next"]].to_numpy()[-1:]])
                ax.add_collection(PolyCollection(box_corners(poses, params_cache[key]),
                                                 facecolors="none", edgecolors=colours[g],
                                                 lw=0.5, alpha=0.3))
            end = d[["x_next", "y_next"]].to_numpy()[-1]
            ax.plot(*end, marker="o" if r.reached else "x", color=colours[g], ms=5,
                    ls="none")
        n_all = sum(r.algorithm == g for r in done)
        handles.append(Line2D([], [], color=colours[g],
                              label=f"{method_name(g)} ({len(mine)} of {n_all} runs drawn)"))
    ax.plot(*start[:2], marker="s", color="green", ms=8, ls="none")
    ax.plot(*goal, marker="*", color="red", ms=12, ls="none")
    if _is_number(epsilon):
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
    _save(fig, path)
    return True


def plot_fronts(runs: list[Run], arena: str, path: Path) -> bool:
    """Fronts of the first step (f1 s on x, f2 J on y) of every finished run on one arena."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    done = [r for r in runs if r.arena == arena and r.finished and r.fronts is not None]
    if not done:
        return False
    algorithms = sorted({r.algorithm for r in runs if r.arena == arena}, key=_method_key)
    colours = _colours(algorithms)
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
            ax.plot(f["f1"], f["f2"], marker=".", ms=4, lw=0.6, color=colours[g], alpha=0.7)
            c = f[f["chosen"] == 1]
            ax.plot(c["f1"], c["f2"], marker="*", ms=11, ls="none", color=colours[g],
                    mec="black", mew=0.7)
        handles.append(Line2D([], [], marker=".", color=colours[g],
                              label=f"{method_name(g)} ({n} runs)"))
    handles.append(Line2D([], [], marker="*", ms=11, ls="none", color="white", mec="black",
                          label="chosen solution"))
    ax.set_xlabel("f1: time of the step incl. predicted remainder t3 (s)")
    ax.set_ylabel("f2: energy of the step incl. E3 and penalty E4 (J)")
    ax.set_title(f"{arena}: fronts of the first step (all seeds)", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(handles=handles, fontsize=8, loc="upper right")
    _save(fig, path)
    return True


# ---------------------------------------------------------------------------- report.md

def _values(summaries: list[dict[str, Any]], key: str) -> dict[str, list[str]]:
    """Flattened sub-dict ``key`` of the summaries -> sorted distinct JSON-encoded values."""
    seen: dict[str, set[str]] = {}
    flats = [_flat("", s.get(key)) if isinstance(s.get(key), dict) else {} for s in summaries]
    for flat in flats:
        for k, v in flat.items():
            # strings as they are, anything else as JSON (numbers keep their repr)
            seen.setdefault(k, set()).add(v if isinstance(v, str)
                                          else json.dumps(v, sort_keys=True))
    for flat in flats:  # a key only some runs have (an algorithm's own option) varies
        for k in seen.keys() - flat.keys():
            seen[k].add("(not set)")
    return {k: sorted(seen[k], key=_natural) for k in sorted(seen)}


def _settings_table(values: dict[str, list[str]], what: str) -> str:
    if not values:
        return f"(no {what} in the summaries)"
    rows = [(k, ", ".join(v) if len(v) <= 12 else ", ".join(v[:12]) + f", … ({len(v)} values)",
             "" if len(v) == 1 else "**differs between runs**") for k, v in values.items()]
    table = pd.DataFrame(rows, columns=["Key", "Value(s)", "Note"])
    if not table["Note"].any():  # an all-blank column is noise
        table = table.drop(columns="Note")
    return _md(table)


def _ints(values: Iterable[int]) -> str:
    return ", ".join(str(v) for v in sorted(values)) or "none"


def report_markdown(root: Path, runs: list[Run], t3_md: str, steps_md: str,
                    figures: dict[str, list[str]], warnings: list[str]) -> str:
    summaries = [r.summary for r in runs if r.finished and r.summary is not None]
    finished = [r for r in runs if r.finished]
    combos = _combos(runs)
    arenas = sorted({a for a, _ in combos}, key=_natural)
    algorithms = sorted({g for _, g in combos}, key=_method_key)
    seeds = {r.seed for r in runs if r.seed is not None}
    count = {s: sum(r.status == s for r in runs) for s in ("incomplete", "missing", "duplicate")}
    top = []
    for k in ("budget_evaluations", "distance"):
        vals = sorted({str(s.get(k)) for s in summaries}, key=_natural)
        top.append(f"{k}: {', '.join(vals) or 'none'}")
    config = _values(summaries, "config")
    try:  # relative to the working directory when inside it, so committed reports stay portable
        shown = root.resolve().relative_to(Path.cwd().resolve())
    except ValueError:
        shown = root
    p = [
        f"# Sweep report: {root.name}", "",
        f"Sweep directory: `{shown}`", "",
        f"Run directories: {len([r for r in runs if r.name])}; finished runs: {len(finished)} "
        f"(reached the goal: {sum(r.reached for r in runs)}); incomplete: "
        f"{count['incomplete']}; missing: {count['missing']}; duplicate: {count['duplicate']}.",
        "",
        "Files: [table3.md](table3.md) / [table3.csv](table3.csv), [steps.md](steps.md) / "
        "[steps.csv](steps.csv), [runs.csv](runs.csv) (one row per run, including missing and "
        "incomplete ones), and the figures below.", "",
        "## Configuration", "",
        f"- Arenas: {', '.join(arenas) or 'none'}",
        f"- Algorithms: {', '.join(f'{method_name(g)} (`{g}`)' for g in algorithms) or 'none'}",
        f"- Seeds: {_ints(seeds)}",
        *(f"- {t}" for t in top), "",
        "### Model constants (summary.json `model`)", "",
        _settings_table(_values(summaries, "model"), "model constants"), "",
        "### Resolved job configuration (summary.json `config`)", "",
        "Settings common to all finished runs, then the ones that vary (arena, algorithm, "
        "seed are expected to).", "",
        _settings_table({k: v for k, v in config.items() if len(v) == 1}, "common settings"), "",
        _settings_table({k: v for k, v in config.items() if len(v) > 1}, "varying settings"), "",
        "### Versions (summary.json `versions`)", "",
        _settings_table(_values(summaries, "versions"), "versions"), "",
        "## Runs that are missing, incomplete or did not reach the goal", "",
    ]
    bad = [r for r in runs if not r.reached]
    if bad:
        p.append(_md(pd.DataFrame(
            [(r.name or "—", r.arena or "?", method_name(r.algorithm) if r.algorithm else "?",
              "?" if r.seed is None else str(r.seed), r.status,
              r.problem or (r.summary or {}).get("message", "")) for r in bad],
            columns=["Run directory", "World map", "Method", "Seed", "Status", "Detail"])))
    else:
        p.append(f"None: all {len(runs)} runs reached the goal.")
    p += ["", "## Warnings", ""]
    p += [f"- {w}" for w in warnings] or ["None."]
    p += ["", t3_md.replace("# Table III", "## Table III", 1).replace("\n## Relative",
                                                                        "\n### Relative"), "",
          "## Table III as published (Ghosh et al. 2012, for comparison)", "",
          "These are the paper's numbers, not this sweep's. World map 1 and 2 of the paper "
          "are lost figures; this project's arenas are its own designs, so only the order "
          "of magnitude and the ranking of the methods can be compared.", "",
          paper_table3_markdown(), "",
          "The paper's totals are sums over the steps of the objective values f2 and f1 of "
          "the chosen solutions (Table I's energies add up to its 33.302 kJ). Each f1 and f2 "
          "includes the predicted remaining cost (t3 = k sqrt(S), E3 = k1 S) and f2 the "
          "penalty E4, so they are not the energy spent or the time taken; the columns "
          "'Total Energy' and 'Total Time' above are computed the same way for comparison, "
          "while 'Physical energy' (sum of E1 + E2) and 'Physical time' (sum of t1 + t2) are "
          "what the robots really spend.", "",
          steps_md.replace("\n## ", "\n### ").replace("# Tables I", "## Tables I", 1), "",
          "## Figures", ""]
    for arena in arenas:
        p += [f"### {arena}", ""]
        for kind, what in (("trajectories", "Trajectories"), ("fronts", "First-step fronts")):
            fname = f"fig_{kind}_{_safe_name(arena)}.png"
            if fname in figures.get(arena, []):
                p += [f"![{what}, {arena}]({fname})", ""]
            else:
                p += [f"{what}: no figure (no finished run with readable data on {arena}).", ""]
    return "\n".join(p).rstrip("\n") + "\n"


# ---------------------------------------------------------------------------- entry point

def _write_text(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8", newline="\n")
    os.replace(tmp, path)


def _write_csv(path: Path, df: pd.DataFrame) -> None:
    _write_text(path, df.to_csv(index=False, lineterminator="\n"))


def _safe_name(arena: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]", "_", arena)


def write_report(sweep_dir: str | os.PathLike[str], *, partial: bool = False) -> ReportResult:
    """Write table3, steps, runs, the figures and report.md into the sweep directory.

    ``partial``: the sweep was interrupted; report.md says so at the top.

    Damaged run files are named in the returned warnings (and logged), never fatal.
    Raises ReportError if the directory does not exist or holds no run directories.
    """
    root = Path(sweep_dir)
    runs, warn = load_sweep(root)
    result = ReportResult(warnings=warn)
    combos = _combos(runs)
    t3 = table3(runs)
    st = steps_table(runs)
    t3_md = table3_markdown(t3)
    steps_md = steps_markdown(st, combos)
    for name, content in (("table3.csv", t3), ("table3.md", t3_md), ("steps.csv", st),
                          ("steps.md", steps_md), ("runs.csv", runs_table(runs))):
        path = root / name
        if isinstance(content, pd.DataFrame):
            _write_csv(path, content)
        else:
            _write_text(path, content.rstrip("\n") + "\n")
        result.files.append(path)
    figures: dict[str, list[str]] = {}
    for arena in sorted({a for a, _ in combos}, key=_natural):
        safe = _safe_name(arena)
        for kind in ("trajectories", "fronts"):
            path = root / f"fig_{kind}_{safe}.png"
            ok = (plot_trajectories(runs, arena, path, warn) if kind == "trajectories"
                  else plot_fronts(runs, arena, path))
            if ok:
                figures.setdefault(arena, []).append(path.name)
                result.files.append(path)
    report = root / "report.md"
    text = report_markdown(root, runs, t3_md, steps_md, figures, warn)
    if partial:
        title, _, rest = text.partition("\n")
        text = (f"{title}\n\n**PARTIAL: the sweep was interrupted; this report covers the "
                f"{len(runs)} runs complete at that moment.** Finish the sweep by running the "
                "same command again with the same hydra.sweep.dir (sweep.json has it).\n"
                + rest)
    _write_text(report, text)
    result.files.append(report)
    return result
