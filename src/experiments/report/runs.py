"""Reading a sweep folder: its runs (complete, incomplete, duplicate, missing) and group keys.

The file names, the summary checks and the CSV reader are the writer's
(experiments.rundir.runfiles).
steps.csv files are parsed in one batch (one pandas parse for the whole sweep), so reading is
linear in the number of runs; fronts.csv files are read only for the runs a figure draws.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from experiments.rundir.checksums import config_hash, mismatched_files
from experiments.rundir.layout import (
    FRONTS,
    STEPS,
    SUMMARY,
    SUMMARY_METRICS,
)
from experiments.rundir.reading import (
    RunFileError,
    first_line,
    load_summary,
    read_overrides,
)

from .groups import _config_value, group_keys
from .naming import method_key, natural, value_key
from .runtables import read_steps
from .schema_defaults import fill_missing_defaults
from .sweep import (
    DIR_NAME,
    RUN_MARKERS,
    SWEEP_JOBS,
    ReportError,
    Run,
    Sweep,
)

# ---------------------------------------------------------------------------- small readers



def _overrides(run_dir: Path) -> dict[str, str]:
    """Every ``key=value`` of Hydra's .hydra/overrides.yaml (``- arena=map1``)."""
    return _parse_overrides(read_overrides(run_dir) or [])


def _parse_overrides(items: Any) -> dict[str, str]:
    out = {}
    for item in items if isinstance(items, list) else []:
        if isinstance(item, str) and "=" in item:
            key, value = item.split("=", 1)
            out[key.lstrip("+~")] = value.strip()
    return out


def _identity(name: str, found: dict[str, str]) -> tuple[str | None, str | None, int | None]:
    found = dict(found)
    m = DIR_NAME.match(name)
    if m:  # the name only fills what the overrides do not say
        for key in ("arena", "algorithm", "seed"):
            found.setdefault(key, m.group(key))
    seed = found.get("seed")
    return (found.get("arena"), found.get("algorithm"),
            int(seed) if seed is not None and seed.isdigit() else None)


def _listing(d: Path) -> frozenset[str] | None:
    """The names in a directory that looks like a run directory, else None."""
    try:
        names = frozenset(os.listdir(d))
    except OSError:
        return None
    if (SUMMARY in names or ".hydra" in names or any(m in names for m in RUN_MARKERS)
            or any(n.endswith(".tmp") for n in names)):
        return names
    return None


def read_jobs(root: Path, warn: list[str]) -> tuple[list[dict[str, Any]] | None, str | None]:
    """sweep.json's jobs (name, overrides) and command, or (None, None) if there is none."""
    path = root / SWEEP_JOBS
    if not path.is_file():
        return None, None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        jobs = data["jobs"]
        if not isinstance(jobs, list) or not all(
                isinstance(j, dict) and isinstance(j.get("name"), str) for j in jobs):
            raise ValueError("jobs must be a list of objects with a name")
        command = data.get("command")
    except (OSError, ValueError, KeyError, TypeError) as exc:
        warn.append(f"{path}: unusable ({first_line(exc)}); missing runs are guessed from "
                    "the runs found")
        return None, None
    return jobs, command if isinstance(command, str) else None














# ---------------------------------------------------------------------------- the sweep

def _load_run(d: Path, names: frozenset[str], warn: list[str]) -> Run:
    summary_path = d / SUMMARY
    problem = ""
    if SUMMARY in names:
        try:
            summary = load_summary(summary_path)
        except RunFileError as exc:
            problem = f"summary.json damaged: {exc}"
            warn.append(f"{summary_path}: {exc}")
        else:
            bad = mismatched_files(d, summary, [STEPS, FRONTS])
            if bad:  # damaged after the run: incomplete, so that resume runs it again
                problem = (f"{', '.join(bad)} differ(s) from the checksum in summary.json "
                           "(changed after the run)")
                warn.append(f"{d}: {problem}; counted as incomplete")
                return Run(name=d.name, arena=summary["arena"], algorithm=summary["algorithm"],
                           seed=summary["seed"], status="incomplete", problem=problem,
                           overrides=_overrides(d), files=names)
            leftovers = sorted(n for n in names if n.endswith(".tmp"))
            if leftovers:
                warn.append(f"{d}: leftover temporary file(s) {', '.join(leftovers)} "
                            "beside a complete summary.json")
            return Run(name=d.name, arena=summary["arena"], algorithm=summary["algorithm"],
                       seed=summary["seed"], status=summary["status"], summary=summary,
                       files=names)
    else:
        present = sorted(n + ("/" if (d / n).is_dir() else "") for n in names)
        problem = ("no summary.json (the run did not finish; present: "
                   f"{', '.join(present) or 'nothing'})")
    overrides = _overrides(d)
    arena, algorithm, seed = _identity(d.name, overrides)
    if arena is None or algorithm is None or seed is None:
        warn.append(f"{d}: incomplete run whose arena/algorithm/seed cannot be told from "
                    ".hydra/overrides.yaml or the directory name")
    return Run(name=d.name, arena=arena, algorithm=algorithm, seed=seed,
               status="incomplete", problem=problem, overrides=overrides, files=names)


def _identity_key(r: Run, extra: list[str]) -> tuple[Any, ...]:
    return (r.arena, r.algorithm, r.seed, *(r.group.get(k, "?") for k in extra))


def read_sweep(sweep_dir: str | os.PathLike[str], *, steps: bool = True) -> Sweep:
    """All runs of a sweep (found, incomplete, duplicate and missing), sorted, and warnings.

    Raises ReportError if the directory does not exist or holds no run directories.
    """
    root = Path(sweep_dir)
    if not root.is_dir():
        raise ReportError(f"sweep directory {str(root)!r}: does not exist or is not a directory")
    with os.scandir(root) as it:
        subdirs = sorted(e.name for e in it if e.is_dir() and not e.name.startswith("."))
    dirs = [(root / n, names) for n in subdirs if (names := _listing(root / n)) is not None]
    if not dirs:
        raise ReportError(f"sweep directory {str(root)!r}: contains no run directories "
                          "(subdirectories with summary.json, .hydra/, steps.csv, fronts.csv "
                          "or recording.rrd)")
    warn: list[str] = []
    runs = [_load_run(d, names, warn) for d, names in dirs]
    jobs, command = read_jobs(root, warn)
    # a key that runs made before it existed lack: the schema's default (one group, not two)
    filled = {id(r) for r in fill_missing_defaults(runs)}
    # duplicates: a second complete directory of the same config (complete runs win)
    seen_hash: dict[Any, Run] = {}
    for r in sorted(runs, key=lambda r: (not r.finished, r.name)):
        if r.summary is None:
            continue
        # same config (its hash; of the filled config for an older run) and the same identity
        digest = (config_hash(r.summary["config"]) if id(r) in filled
                  else r.summary.get("config_hash"))
        h = (digest, r.arena, r.algorithm, r.seed)
        if h in seen_hash:
            msg = f"same config as {seen_hash[h].name} (left out of the tables)"
            warn.append(f"{root / r.name}: {msg}")
            r.status, r.problem = "duplicate", msg
        else:
            seen_hash[h] = r
    keys = group_keys(runs)
    extra = keys[1:]
    for r in runs:
        if r.summary is not None:
            config = r.summary.get("config")
            r.group = {k: _config_value(config, k) for k in extra}
        else:
            r.group = {k: r.overrides.get(k, "?") for k in extra}
    # fronts.csv absent from every complete run (a committed reference keeps fronts out of
    # git): one warning, not one per run
    done = [r for r in runs if r.finished]
    no_fronts = [r for r in done if FRONTS not in r.files]
    if len(done) > 1 and len(no_fronts) == len(done):
        warn.append(f"fronts.csv is missing in all {len(done)} complete runs (as in a "
                    "committed reference, where fronts stay out of git): no front figures")
    else:
        warn += [f"{root / r.name / FRONTS}: missing in a complete run (left out of the "
                 "front figures)" for r in no_fronts]
    runs += _missing(runs, extra, jobs, root)
    runs.sort(key=lambda r: _run_key(r, extra))
    sweep = Sweep(root=root, runs=runs, warnings=warn, group_keys=keys, jobs=jobs,
                  command=command)
    if steps:
        sweep.steps = read_steps(runs, root, warn)
    return sweep


def _missing(runs: list[Run], extra: list[str], jobs: list[dict[str, Any]] | None,
             root: Path) -> list[Run]:
    """Expected runs without a directory: sweep.json's jobs, or else the cartesian product
    of the arenas, algorithms, seeds and group values seen."""
    out = []
    if jobs is not None:
        names = {r.name for r in runs}
        for job in jobs:
            if job["name"] in names:
                continue
            ov = _parse_overrides(job.get("overrides") or [])
            arena, algorithm, seed = _identity(job["name"], ov)
            out.append(Run(name="", arena=arena, algorithm=algorithm, seed=seed,
                           status="missing", overrides=ov,
                           group={k: ov.get(k, "?") for k in extra},
                           problem=f"never started: no run directory {job['name']} "
                                   f"(a job of {SWEEP_JOBS})"))
        return out
    found = [r for r in runs if r.status != "duplicate"]
    present = {_identity_key(r, extra) for r in found}
    arenas = {r.arena for r in found if r.arena is not None}
    algorithms = {r.algorithm for r in found if r.algorithm is not None}
    seeds = {r.seed for r in found if r.seed is not None}
    combos = {tuple(r.group.get(k, "?") for k in extra) for r in found if r.summary}
    combos = {c for c in combos if "?" not in c} or {tuple("?" for _ in extra)}
    for a in arenas:
        for g in algorithms:
            for s in seeds:
                for c in combos:
                    if (a, g, s, *c) in present:
                        continue
                    group = dict(zip(extra, c, strict=True))
                    more = "".join(f", {k}={v}" for k, v in group.items())
                    out.append(Run(name="", arena=a, algorithm=g, seed=s, status="missing",
                                   group=group, problem=f"no run directory (expected "
                                   f"{a}_{g}_seed{s}{more})"))
    return out


def _run_key(r: Run, extra: list[str]) -> tuple[Any, ...]:
    return (natural(r.arena or ""), tuple(value_key(r.group.get(k, "?")) for k in extra),
            method_key(r.algorithm or ""), -1 if r.seed is None else r.seed, r.name)


def load_sweep(sweep_dir: str | os.PathLike[str]) -> tuple[list[Run], list[str]]:
    """The runs of a sweep (see read_sweep) and the warnings."""
    s = read_sweep(sweep_dir)
    return s.runs, s.warnings


# ---------------------------------------------------------------------------- one row per run

def runs_frame(sweep: Sweep) -> pd.DataFrame:
    """One row per finished run: algorithm, seed, the group keys, success (0/1), the metrics
    of summary.json and planning CPU seconds per step (blank where not measured)."""
    rows = []
    for r in sweep.runs:
        if not r.finished or r.summary is None:
            continue
        s = r.summary
        cpu = s.get("planning_cpu_s")
        row = [r.algorithm, r.seed, *sweep.group_of(r), int(r.reached),
               *(float(s[m]) for m in SUMMARY_METRICS),
               float(cpu) if cpu is not None else np.nan,
               float(cpu) / s["steps"] if cpu is not None and s["steps"] else np.nan,
               int((s.get("collisions") or 0) > 0)]
        rows.append(row)
    return pd.DataFrame(rows, columns=["algorithm", "seed", *sweep.group_keys, "success",
                                       *SUMMARY_METRICS, "planning_cpu_s",
                                       "planning_cpu_s_per_step", "collided"])
