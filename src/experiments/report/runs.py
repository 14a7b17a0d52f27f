"""Reading a sweep folder: its runs (complete, incomplete, duplicate, missing) and group keys.

The file names, the summary checks and the CSV reader are the writer's
(experiments.rundir.runfiles).
steps.csv files are parsed in one batch (one pandas parse for the whole sweep), so reading is
linear in the number of runs; fronts.csv files are read only for the runs a figure draws.
"""

from __future__ import annotations

import io
import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from boxpush.trajectory import STATUSES as FINISHED  # the planner's statuses, collided too
from experiments.rundir.checksums import mismatched_files
from experiments.rundir.layout import (
    FRONTS,
    FRONTS_COLUMNS,
    RECORDING,
    STEPS,
    STEPS_COLUMNS,
    SUMMARY,
    SUMMARY_METRICS,
)
from experiments.rundir.reading import (
    RunFileError,
    check_table,
    csv_float_kw,
    first_line,
    flatten,  # one flattening for run files and the report
    load_summary,
    load_table,
    read_overrides,
)

from .naming import method_key, natural, value_key

STEPS_REQUIRED: tuple[str, ...] = (
    "step", "x", "y", "heading", "x_next", "y_next", "heading_next",
    "t1", "t2", "f1", "e1", "e2", "f2",
)
FRONTS_REQUIRED: tuple[str, ...] = ("step", "f1", "f2", "chosen")
assert set(STEPS_REQUIRED) <= set(STEPS_COLUMNS)
assert set(FRONTS_REQUIRED) <= set(FRONTS_COLUMNS)
RUN_MARKERS: tuple[str, ...] = (STEPS, FRONTS, RECORDING)
SWEEP_JOBS = "sweep.json"  # the expected runs, written by the CLI at the start of a multirun
DIR_NAME = re.compile(r"^(?P<arena>.+?)_(?P<algorithm>.+?)_seed(?P<seed>\d+)(?:_.*)?$")
# config sections that never form groups: the compared algorithm, the seed, the report's own
# settings; arena.* keys only where they differ within one arena name
NOT_GROUPED: tuple[str, ...] = ("seed", "algorithm", "report")
NOT_SET = "(not set)"


class ReportError(ValueError):
    """The sweep directory does not exist or holds no run directories."""


@dataclass
class Run:
    """One run of the sweep, found on disk or expected but missing.

    ``status`` is the planner's status (reached, max_steps, stuck) for a complete run, else
    ``incomplete`` (no valid summary.json), ``missing`` (no directory) or ``duplicate``
    (a second directory for the same config; left out of the tables). ``group`` holds the
    values of the sweep's group keys other than ``arena`` (config values as text).
    """

    name: str  # directory name ("" for missing runs)
    arena: str | None
    algorithm: str | None
    seed: int | None
    status: str
    problem: str = ""  # why a run is incomplete, missing or duplicate
    summary: dict[str, Any] | None = None
    steps: pd.DataFrame | None = None  # set on demand by Sweep.steps_of
    fronts: pd.DataFrame | None = None
    group: dict[str, str] = field(default_factory=dict)
    overrides: dict[str, str] = field(default_factory=dict)
    files: frozenset[str] = frozenset()  # names in the run directory
    step_rows: tuple[int, int] | None = None  # rows of Sweep.steps, if steps.csv was read

    @property
    def finished(self) -> bool:
        return self.summary is not None and self.status in FINISHED

    @property
    def reached(self) -> bool:
        return self.finished and self.status == "reached"


@dataclass
class Sweep:
    """A sweep folder as read: runs (sorted), group keys, warnings, the expected jobs."""

    root: Path
    runs: list[Run]
    warnings: list[str]
    group_keys: list[str]  # "arena" first, then every other config key that varies
    jobs: list[dict[str, Any]] | None = None  # sweep.json's jobs, if it exists
    command: str | None = None  # sweep.json's command that finishes the sweep
    steps: pd.DataFrame | None = None  # every readable steps.csv row, column _run = index

    def extra_keys(self) -> list[str]:
        return [k for k in self.group_keys if k != "arena"]

    def group_of(self, r: Run) -> tuple[str, ...]:
        return (r.arena or "", *(r.group.get(k, "?") for k in self.extra_keys()))

    def steps_of(self, r: Run) -> pd.DataFrame | None:
        """The run's rows of steps.csv (None if it was not read)."""
        if r.steps is None and r.step_rows is not None and self.steps is not None:
            a, b = r.step_rows
            r.steps = self.steps.iloc[a:b]
        return r.steps


# ---------------------------------------------------------------------------- small readers

def value_text(v: Any) -> str:
    """A config value as a group value: strings as they are, anything else as JSON."""
    return v if isinstance(v, str) else json.dumps(v, sort_keys=True)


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


# ---------------------------------------------------------------------------- steps.csv

def read_steps(runs: list[Run], root: Path, warn: list[str]) -> pd.DataFrame | None:
    """Parse the finished runs' steps.csv in one batch; sets ``run.step_rows``."""
    header = ",".join(STEPS_COLUMNS)
    texts: list[str] = []
    owners: list[int] = []
    singles: list[int] = []
    for i, r in enumerate(runs):
        if not r.finished:
            continue
        path = root / r.name / STEPS
        if STEPS not in r.files:
            warn.append(f"{path}: missing in a complete run (left out of the step table and "
                        "trajectories)")
            continue
        try:
            with open(path, encoding="utf-8") as fh:
                text = fh.read()
        except (OSError, UnicodeDecodeError):
            singles.append(i)  # the single reader says why
            continue
        head, _, body = text.partition("\n")
        if head == header and '"' not in body and (not body or body.endswith("\n")):
            texts.append(body)
            owners.append(i)
        else:
            singles.append(i)
    frames: list[pd.DataFrame] = []
    counts: list[int] = []
    order: list[int] = []
    if texts:
        n_rows = [t.count("\n") for t in texts]
        try:
            big = pd.read_csv(io.StringIO(header + "\n" + "".join(texts)), **csv_float_kw())
            if len(big) != sum(n_rows):
                raise ValueError("row count")
            check_table(big, STEPS_REQUIRED)
        except (ValueError, pd.errors.ParserError, RunFileError):
            singles = sorted(singles + owners)  # a damaged file in the batch: one by one
        else:
            frames.append(big)
            counts += n_rows
            order += owners
    for i in singles:
        path = root / runs[i].name / STEPS
        try:
            df = load_table(path, STEPS_REQUIRED)
        except RunFileError as exc:
            warn.append(f"{path}: {exc} (left out of the step table and trajectories)")
            continue
        frames.append(df[list(STEPS_COLUMNS)] if set(STEPS_COLUMNS) <= set(df.columns)
                      else df)
        counts.append(len(df))
        order.append(i)
    if not frames:
        return None
    steps = pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]
    cnt = np.asarray(counts, dtype=int)
    steps["_run"] = np.repeat(np.asarray(order, dtype=int), cnt)
    ends = np.cumsum(cnt)
    for i, a, b in zip(order, (ends - cnt).tolist(), ends.tolist(), strict=True):
        runs[i].step_rows = (a, b)
    _check_totals(runs, steps, order, root, warn)
    return steps


def _check_totals(runs: list[Run], steps: pd.DataFrame, order: list[int], root: Path,
                  warn: list[str]) -> None:
    """Cross-check summary.json against steps.csv; disagreement is a warning, not an error."""
    run = steps["_run"]
    g = steps.groupby("_run", sort=True)
    idx = np.asarray(sorted(order), dtype=int)
    sums = pd.DataFrame({
        "steps": g.size().astype(float), "total_energy_J": g["f2"].sum(),
        "total_time_s": g["f1"].sum(),
        "physical_energy_J": (steps["e1"] + steps["e2"]).groupby(run).sum(),
        "physical_time_s": (steps["t1"] + steps["t2"]).groupby(run).sum()}).reindex(idx)
    sums = sums.fillna(0.0)  # a run with an empty steps.csv
    keys = list(sums.columns)
    want = np.array([[float(runs[i].summary[k]) for k in keys] for i in idx]).reshape(-1,
                                                                                      len(keys))
    got = sums.to_numpy(dtype=float)
    close = np.isclose(want, got, rtol=1e-9, atol=1e-9)
    in_order = steps["step"].to_numpy() == g.cumcount().to_numpy() + 1
    ordered = pd.Series(in_order).groupby(run.to_numpy()).all().reindex(idx, fill_value=True)
    for j in np.flatnonzero(~close.all(axis=1) | ~ordered.to_numpy()):
        i = int(idx[j])
        r = runs[i]
        bad = [f"{k}={(int(a) if k == 'steps' else a)!r} vs {(int(b) if k == 'steps' else b)!r}"
               for k, a, b, ok in zip(keys, want[j], got[j], close[j], strict=True) if not ok]
        if bad:
            warn.append(f"{root / r.name}: summary.json disagrees with steps.csv "
                        f"({'; '.join(bad)})")
        if not ordered.iloc[j]:
            n = int(got[j][0])
            warn.append(f"{root / r.name}: steps.csv step numbers are not 1..{n} in order")


def read_fronts(sweep: Sweep, runs: list[Run]) -> None:
    """Read fronts.csv of the given runs (the ones a figure draws); damage is a warning."""
    for r in runs:
        if r.fronts is not None or not r.finished:
            continue
        path = sweep.root / r.name / FRONTS
        if FRONTS not in r.files:
            continue  # counted once in read_sweep
        try:
            r.fronts = load_table(path, FRONTS_REQUIRED)
        except RunFileError as exc:
            sweep.warnings.append(f"{path}: {exc} (left out of the front figures)")


# ---------------------------------------------------------------------------- group keys

def group_keys(runs: list[Run]) -> list[str]:
    """``arena`` and every config key (flattened, dotted) that varies between finished runs,
    apart from the seed, the algorithm's own keys and report.*; arena.* keys only where they
    vary within one arena name."""
    configs = [r.summary.get("config") for r in runs if r.finished and r.summary]
    configs = [c for c in configs if isinstance(c, dict)]
    keys: set[str] = set()
    if len(configs) < 2:
        return ["arena"]
    sections = sorted({k for c in configs for k in c} - set(NOT_GROUPED))
    for sec in sections:
        # most sections are equal in every run: compare them whole before flattening
        first = configs[0].get(sec, NOT_SET)
        if all(c.get(sec, NOT_SET) == first for c in configs):
            continue
        texts = _distinct_texts(c.get(sec, NOT_SET) for c in configs)
        uniq = [json.loads(t) for t in texts]
        flats = [flatten(sec, u) if isinstance(u, dict) else {sec: u} for u in uniq]
        leaves = {k for f in flats for k in f}
        if sec == "arena":
            by_arena: dict[str, list[Any]] = {}
            for c in configs:
                a = c.get("arena")
                name = a.get("name") if isinstance(a, dict) else a
                by_arena.setdefault(str(name), []).append(a)
            by_name = {n: _distinct_texts(v) for n, v in by_arena.items()}
            if not any(len(ts) > 1 for ts in by_name.values()):
                continue
            leaves = set()
            for ts in by_name.values():
                if len(ts) < 2:
                    continue
                fl = [flatten("arena", json.loads(t)) for t in ts]
                for k in {k for f in fl for k in f}:
                    if len({value_text(f.get(k, NOT_SET)) for f in fl}) > 1:
                        leaves.add(k)
            keys |= leaves - {"arena.name"}
            continue
        for k in leaves:
            if len({value_text(f.get(k, NOT_SET)) for f in flats}) > 1:
                keys.add(k)
    return ["arena", *sorted(keys, key=natural)]


def _distinct_texts(values: Any) -> set[str]:
    """The distinct JSON texts of the values; a value equal to the one before is not encoded
    again (runs come sorted by name, so equal sections mostly follow each other)."""
    out: set[str] = set()
    last: Any = object()
    for v in values:
        if v is last or v == last:
            continue
        last = v
        out.add(json.dumps(v, sort_keys=True))
    return out


def _config_value(config: Any, key: str) -> str:
    node = config
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return NOT_SET
        node = node[part]
    return value_text(node)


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
    # duplicates: a second complete directory of the same config (complete runs win)
    seen_hash: dict[Any, Run] = {}
    for r in sorted(runs, key=lambda r: (not r.finished, r.name)):
        if r.summary is None:
            continue
        # same config (its hash) and the same identity in the summary
        h = (r.summary.get("config_hash"), r.arena, r.algorithm, r.seed)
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
