"""The files of a run directory: summary.json, steps.csv, fronts.csv; atomic writes; completeness.

Units (all SI, angles in radians) of ``steps.csv``, one row per step, step counted from 1:

- ``x, y`` [m], ``heading`` [rad]: the box centre's pose before the step;
  ``x_next, y_next, heading_next``: after it.
- decision: ``alpha`` [rad] turn, ``pivot_x, pivot_y`` [m] the pivot I in world coordinates,
  ``d1`` [m] pivot to R1's contact, ``f_rot`` [N], ``f_trans`` [N], ``d`` [m] translation.
- time ``t1`` (rotation), ``t2`` (translation), ``t3`` (remaining-distance estimate) and
  ``f1`` [s]; energy ``e1`` (rotation), ``e2`` (translation), ``e3`` (remaining distance),
  ``e4`` (obstacle penalty) and ``f2`` [J]; ``clearance`` [m] of the footprint at the
  next pose (what E4 uses; the swept motion is held to model.min_clearance_m);
  ``distance_to_goal`` [m] after the step (planner.distance metric).
- ``front_size``: members of the step's final front; ``hypervolume`` [s*J] of that front
  w.r.t. the null move's objectives.

``fronts.csv`` holds every step's final front, one row per member: ``step, index`` (in the
front sorted by f1 then f2), ``f1`` [s], ``f2`` [J], the decision ``alpha, d1, f_rot,
f_trans, d`` and ``chosen`` (1 for the solution the step executed). Floats are written with
``repr`` (shortest exact round-trip), so the same config and seed give byte-identical files.
Every file is written to ``<name>.tmp`` and renamed when complete; ``summary.json`` last.
``summary.json``'s ``files`` holds the SHA-256 of each result file written beside it, so a
file damaged after the run is told from an intact one (complete_summary, mismatched_files).
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
import re
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from boxpush import Trajectory

if TYPE_CHECKING:
    import pandas as pd

SUMMARY = "summary.json"
STEPS = "steps.csv"
FRONTS = "fronts.csv"
RECORDING = "recording.rrd"
OVERRIDES = ".hydra/overrides.yaml"  # written by Hydra at the start of each job

STEPS_COLUMNS: tuple[str, ...] = (
    "step", "x", "y", "heading", "alpha", "pivot_x", "pivot_y", "d1", "f_rot", "f_trans", "d",
    "x_next", "y_next", "heading_next", "t1", "t2", "t3", "f1", "e1", "e2", "e3", "e4", "f2",
    "clearance", "distance_to_goal", "front_size", "hypervolume",
)
# Appended to steps.csv only when noise is on (boxpush.noise): the existing columns keep
# their meaning and are the truth (decision = commanded; pose, pivot, components = what the
# executed motion did from the true pose).
NOISE_COLUMNS: tuple[str, ...] = (
    "x_perceived", "y_perceived", "heading_perceived", "alpha_executed", "d_executed",
    "f1_perceived", "f2_perceived", "contact", "swept_clearance", "resampled",
)
FRONTS_COLUMNS: tuple[str, ...] = (
    "step", "index", "f1", "f2", "alpha", "d1", "f_rot", "f_trans", "d", "chosen",
)
SUMMARY_KEYS: tuple[str, ...] = (
    "arena", "algorithm", "seed", "status", "message", "steps", "total_energy_J",
    "total_time_s", "physical_energy_J", "physical_time_s", "min_clearance_m", "evaluations",
    "wall_clock_s", "distance", "budget_evaluations", "model", "arena_geometry", "versions",
    "config", "config_hash",
)
# Not part of the config hash: settings that only change how results are reported.
UNHASHED_KEYS: tuple[str, ...] = ("report",)
# What a reader needs of a summary.json (older files lack some SUMMARY_KEYS), and the types.
SUMMARY_REQUIRED: tuple[str, ...] = (
    "arena", "algorithm", "seed", "status", "steps", "total_energy_J", "total_time_s",
    "physical_energy_J", "physical_time_s",
)
CHECKSUMS = "files"  # summary.json's key: {file name: SHA-256 hex} of the files beside it
SUMMARY_METRICS: tuple[str, ...] = (
    "total_energy_J", "total_time_s", "physical_energy_J", "physical_time_s", "steps",
)
VERSION_PACKAGES: tuple[str, ...] = (
    "boxpush", "numpy", "scipy", "numba", "pandas", "pymoo", "moocore", "hydra-core",
    "omegaconf", "rerun-sdk",
)


def tmp_path(path: Path) -> Path:
    """Where ``path`` is written before it is renamed into place."""
    return path.with_name(path.name + ".tmp")


def atomic_write(path: Path, write: Callable[[Path], Any]) -> Path:
    """Call ``write(tmp)`` then rename tmp to ``path``; a failure leaves ``path`` untouched."""
    path = Path(path)
    tmp = tmp_path(path)
    try:
        write(tmp)
        with open(tmp, "rb") as fh:  # the data is on disk before the rename makes it visible
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: Path, text: str) -> Path:
    return atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8", newline=""))


def _num(v: Any) -> str:
    """Exact, platform-independent text of a number."""
    if isinstance(v, (bool, int)):
        return str(int(v))
    return repr(float(v))


def _csv_text(columns: Iterable[str], rows: Iterable[Iterable[Any]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for row in rows:
        w.writerow([_num(v) for v in row])
    return buf.getvalue()


def steps_csv(traj: Trajectory) -> str:
    """The text of steps.csv for a trajectory (NOISE_COLUMNS appended for a noisy run)."""
    rows = []
    noisy = any(s.noisy is not None for s in traj.steps)
    for s in traj.steps:
        c = s.components
        alpha, d1, f_rot, f_trans, d = (float(v) for v in s.decision)
        rows.append([
            s.index + 1, *map(float, s.pose), alpha, float(s.pivot[0]), float(s.pivot[1]),
            d1, f_rot, f_trans, d, *map(float, s.next_pose),
            *(c[k] for k in ("t1", "t2", "t3", "f1", "e1", "e2", "e3", "e4", "f2",
                             "clearance", "distance_to_goal")),
            len(s.front_F), s.hypervolume,
        ])
        if noisy and s.noisy is not None:
            n = s.noisy
            rows[-1] += [*map(float, n.perceived_pose), float(n.executed[0]),
                         float(n.executed[4]), *map(float, n.f_perceived), int(n.contact),
                         n.swept_clearance, int(n.resampled)]
    return _csv_text(STEPS_COLUMNS + (NOISE_COLUMNS if noisy else ()), rows)


def fronts_csv(traj: Trajectory) -> str:
    """The text of fronts.csv for a trajectory."""
    rows = []
    for s in traj.steps:
        for i, (f, x) in enumerate(zip(s.front_F, s.front_X, strict=True)):
            rows.append([s.index + 1, i, float(f[0]), float(f[1]), *map(float, x),
                         int(i == s.chosen)])
    return _csv_text(FRONTS_COLUMNS, rows)


def config_hash(config: Mapping[str, Any]) -> str:
    """sha256 of the canonical JSON of a resolved job config (without hydra and report)."""
    # report.* only changes the sweep's report: changing it must not re-run complete runs
    config = {k: v for k, v in config.items() if k not in UNHASHED_KEYS}
    text = json.dumps(config, sort_keys=True, separators=(",", ":"), ensure_ascii=True,
                      allow_nan=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def package_versions() -> dict[str, str]:
    """Versions of python and the packages a result depends on ("unknown" when missing), and
    what else decides the bits: the machine architecture and numpy's SIMD dispatch level."""
    import platform
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for name in VERSION_PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "unknown"
    out["machine"] = platform.machine()
    out["numpy_simd"] = numpy_simd()
    return out


def numpy_simd() -> str:
    """numpy's SIMD levels in use here, baseline first (e.g. "X86_V2 X86_V3"): the CPU's
    vector instructions less those disabled by NPY_DISABLE_CPU_FEATURES."""
    import numpy as np

    try:
        simd = np.show_config(mode="dicts").get("SIMD Extensions", {})
    except Exception:  # noqa: BLE001 - an old or unusual numpy build: say so, do not fail
        return "unknown"
    return " ".join([*simd.get("baseline", []), *simd.get("found", [])]) or "none"


def _finite_or_none(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def summary_dict(traj: Trajectory, *, arena: str, algorithm: str, seed: int, distance: str,
                 budget_evaluations: int, wall_clock_s: float, model: Mapping[str, float],
                 arena_geometry: Mapping[str, Any], config: Mapping[str, Any],
                 planning_cpu_s: float | None = None) -> dict[str, Any]:
    """The summary.json object (keys SUMMARY_KEYS, then planning_cpu_s and final_pose).

    ``planning_cpu_s`` is the CPU time [s] of the planning (``time.process_time`` around
    ``plan()``); like ``wall_clock_s`` it is measured, so it differs between equal runs.
    """
    return {
        "arena": arena,
        "algorithm": algorithm,
        "seed": int(seed),
        "status": traj.status,
        "message": traj.message,
        "steps": len(traj.steps),
        "total_energy_J": traj.total("f2"),
        "total_time_s": traj.total("f1"),
        "physical_energy_J": traj.total("e1") + traj.total("e2"),
        "physical_time_s": traj.total("t1") + traj.total("t2"),
        "min_clearance_m": _finite_or_none(traj.min_clearance),  # null for a 0-step run
        "evaluations": traj.evaluations,
        "wall_clock_s": float(wall_clock_s),
        "distance": distance,
        "budget_evaluations": int(budget_evaluations),
        "model": dict(model),
        "arena_geometry": dict(arena_geometry),
        "versions": package_versions(),
        "config": dict(config),
        "config_hash": config_hash(config),
        "planning_cpu_s": None if planning_cpu_s is None else float(planning_cpu_s),
        "final_pose": [float(v) for v in traj.final_pose],
        "collisions": traj.collisions,
        # what the optimiser believed of its chosen solutions (equal to the totals without
        # noise); the gap to total_energy_J / total_time_s is the price of noise
        "perceived_energy_J": _perceived(traj, 1),
        "perceived_time_s": _perceived(traj, 0),
    }


def _perceived(traj: Trajectory, j: int) -> float:
    return float(sum(float(s.noisy.f_perceived[j]) if s.noisy is not None
                     else s.components["f2" if j else "f1"] for s in traj.steps))


def summary_json(summary: Mapping[str, Any]) -> str:
    return json.dumps(summary, indent=2, allow_nan=False) + "\n"


def sha256_file(path: Path) -> str:
    """The SHA-256 of a file's bytes, as hex."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def mismatched_files(run_dir: Path, summary: Mapping[str, Any],
                     names: Iterable[str] | None = None) -> list[str]:
    """The files that summary.json's ``files`` lists and that exist in ``run_dir`` with other
    bytes (a file damaged or replaced after the run), sorted; ``names`` limits the check.

    A summary without ``files`` (written before checksums were recorded) has none to
    compare. A listed file that is absent is not a mismatch: the callers ask for the files
    they need. An unreadable file counts as a mismatch.
    """
    listed = summary.get(CHECKSUMS)
    if not isinstance(listed, dict):
        return []
    wanted = set(listed) if names is None else set(names) & set(listed)
    bad = []
    for name in sorted(wanted):
        path = Path(run_dir) / name
        if not path.is_file():
            continue
        try:
            if sha256_file(path) != listed[name]:
                bad.append(name)
        except OSError:
            bad.append(name)
    return bad


def _stage(path: Path, write: Callable[[Path], Any]) -> Path:
    """Write ``path``'s content to its tmp name, on disk; returns the tmp path."""
    tmp = tmp_path(path)
    write(tmp)
    with open(tmp, "rb") as fh:
        os.fsync(fh.fileno())
    return tmp


def write_run(run_dir: Path, traj: Trajectory, summary: Mapping[str, Any],
              recording: Callable[[Path], Any] | None = None) -> list[Path]:
    """Write steps.csv, fronts.csv, recording.rrd (if ``recording``) and summary.json.

    Everything is first written to ``<name>.tmp``; only when all of it is on disk is an old
    summary.json removed, the files renamed into place and summary.json renamed last. So a
    run killed at any point never leaves a summary.json beside files of another run, and an
    older complete run stays untouched until the new one is fully written.
    ``recording(tmp_path)`` writes the recording to the path it is given.
    """
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    writers: list[tuple[Path, Callable[[Path], Any]]] = [
        (run_dir / STEPS, lambda p: p.write_text(steps_csv(traj), encoding="utf-8", newline="")),
        (run_dir / FRONTS, lambda p: p.write_text(fronts_csv(traj), encoding="utf-8",
                                                  newline="")),
    ]
    if recording is not None:
        writers.append((run_dir / RECORDING, recording))
    summary_json(summary)  # fails (NaN, non-JSON value) before anything is staged
    staged: list[tuple[Path, Path]] = []
    try:
        for final, write in writers:
            staged.append((_stage(final, write), final))
        # the checksums of the bytes on disk, so summary.json vouches for what is there
        sums = {final.name: sha256_file(tmp) for tmp, final in staged}
        text = summary_json({**summary, CHECKSUMS: sums})
        summary_path = run_dir / SUMMARY
        staged.append((_stage(summary_path,
                              lambda p: p.write_text(text, encoding="utf-8")), summary_path))
    except BaseException:
        tmp_path(run_dir / SUMMARY).unlink(missing_ok=True)
        for final, _ in writers:
            tmp_path(final).unlink(missing_ok=True)
        raise
    (run_dir / SUMMARY).unlink(missing_ok=True)  # from here on the directory is incomplete
    if recording is None:
        (run_dir / RECORDING).unlink(missing_ok=True)  # a stale one belongs to another run
    for tmp, final in staged:  # summary.json is last in `staged`
        os.replace(tmp, final)
    return [final for _, final in staged]


def read_summary(run_dir: Path) -> dict[str, Any] | None:
    """The parsed summary.json, or None if it is missing, unreadable or not a JSON object."""
    try:
        data = json.loads((Path(run_dir) / SUMMARY).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def read_overrides(run_dir: Path) -> list[Any] | None:
    """The job's task overrides, Hydra's ``.hydra/overrides.yaml`` (``- arena=map1``), as
    written; None if the file is missing, unreadable or not a YAML list."""
    import yaml

    try:
        items = yaml.safe_load((Path(run_dir) / OVERRIDES).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return None
    return items if isinstance(items, list) else None


def complete_summary(run_dir: Path, expected_hash: str, *,
                     recording: bool = False) -> dict[str, Any] | None:
    """The summary of a complete run of the config with ``expected_hash``, else None.

    Complete: summary.json parses, has every key of SUMMARY_KEYS and the same config_hash,
    and steps.csv, fronts.csv (and recording.rrd if ``recording``) exist with the checksums
    summary.json records for them (mismatched_files; older summaries record none).
    """
    run_dir = Path(run_dir)
    summary = read_summary(run_dir)
    if summary is None or any(k not in summary for k in SUMMARY_KEYS):
        return None
    if summary.get("config_hash") != expected_hash:
        return None
    needed = needed_files(recording)
    if not all((run_dir / name).is_file() for name in needed):
        return None
    if mismatched_files(run_dir, summary, needed):
        return None
    return summary


def damaged_files(run_dir: Path, *, recording: bool = False) -> list[str]:
    """The needed result files (as complete_summary needs them) whose bytes differ from the
    checksums in ``run_dir``'s summary.json; [] when there is no summary or none differ."""
    summary = read_summary(Path(run_dir))
    if summary is None:
        return []
    return mismatched_files(run_dir, summary, needed_files(recording))


def needed_files(recording: bool) -> list[str]:
    """The result files a complete run has: steps.csv, fronts.csv, recording.rrd if asked."""
    return [STEPS, FRONTS] + ([RECORDING] if recording else [])


def unwritable(path: Path) -> tuple[str, str] | None:
    """Why ``path`` (made with its parents if missing) cannot take a new file: ("created" or
    "written", the reason), or None when a probe file can be made there and removed."""
    import tempfile

    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return "created", str(exc.strerror or exc)
    try:
        with tempfile.NamedTemporaryFile(dir=path, prefix=".write-test-"):
            pass
    except OSError as exc:
        return "written", str(exc.strerror or exc)
    return None


def flatten(prefix: str, value: Any) -> dict[str, Any]:
    """Nested dicts as one dict of dotted keys under ``prefix`` ("" for none); a leaf as
    {prefix: value}."""
    if isinstance(value, dict):
        out: dict[str, Any] = {}
        for k in value:
            out.update(flatten(f"{prefix}.{k}" if prefix else str(k), value[k]))
        return out
    return {prefix: value}


def other_config_run(run_dir: Path, config: Mapping[str, Any]) -> list[str] | None:
    """The keys that differ, if ``run_dir`` holds a complete run of another config; else None.

    Complete as complete_summary says (every summary key, steps.csv and fronts.csv there);
    None too for an empty, incomplete or same-config folder. Keys in UNHASHED_KEYS do not
    count (they do not make a run different).
    """
    summary = read_summary(Path(run_dir))
    if summary is None or summary.get("config_hash") == config_hash(config):
        return None
    if complete_summary(Path(run_dir), str(summary.get("config_hash"))) is None:
        return None
    old = flatten("", {k: v for k, v in (summary.get("config") or {}).items()
                       if k not in UNHASHED_KEYS})
    new = flatten("", {k: v for k, v in config.items() if k not in UNHASHED_KEYS})
    return sorted(k for k in old.keys() | new.keys() if old.get(k, "∅") != new.get(k, "∅"))


# ---------------------------------------------------------------------------- readers

def csv_float_kw() -> dict[str, Any]:
    """pandas.read_csv keywords that parse floats exactly (the values written with repr)."""
    import pandas as pd

    # pandas >= 3.1 always parses floats exactly and deprecates the switch; older ones need it
    version = tuple(int(p) for p in re.findall(r"\d+", pd.__version__)[:2])
    return {} if version >= (3, 1) else {"float_precision": "round_trip"}


class RunFileError(ValueError):
    """A run file cannot be used; the message says why (without the path)."""


def first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def check_summary(data: Any) -> dict[str, Any]:
    """``data`` if it is a usable summary object (SUMMARY_REQUIRED, types), else RunFileError."""
    if not isinstance(data, dict):
        raise RunFileError(f"must be a JSON object, got {type(data).__name__}")
    absent = [k for k in SUMMARY_REQUIRED if k not in data]
    if absent:
        raise RunFileError(f"missing key(s) {', '.join(absent)}")
    for key in ("arena", "algorithm", "status"):
        if not isinstance(data[key], str) or not data[key]:
            raise RunFileError(f"{key}={data[key]!r}: must be a non-empty string")
    for key in ("seed", "steps"):
        if not isinstance(data[key], int) or isinstance(data[key], bool) or data[key] < 0:
            raise RunFileError(f"{key}={data[key]!r}: must be a non-negative integer")
    for key in ("total_energy_J", "total_time_s", "physical_energy_J", "physical_time_s"):
        if not _is_number(data[key]) or not math.isfinite(data[key]):
            raise RunFileError(f"{key}={data[key]!r}: must be a finite number")
    cpu = data.get("planning_cpu_s")
    if cpu is not None and (not _is_number(cpu) or not math.isfinite(cpu) or cpu < 0):
        raise RunFileError(f"planning_cpu_s={cpu!r}: must be a non-negative number or null")
    return data


def load_summary(path: Path) -> dict[str, Any]:
    """A checked summary.json (see check_summary); RunFileError says what is wrong."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise RunFileError(f"cannot be read ({first_line(exc)})") from None
    except json.JSONDecodeError as exc:
        raise RunFileError(f"not valid JSON ({first_line(exc)})") from None
    return check_summary(data)


def check_table(df: pd.DataFrame, required: Iterable[str]) -> pd.DataFrame:
    """``df`` if it has the ``required`` columns, numeric and without gaps, else RunFileError."""
    import pandas as pd

    absent = [c for c in required if c not in df.columns]
    if absent:
        raise RunFileError(f"missing column(s) {', '.join(absent)}")
    for c in required:
        if len(df) == 0:
            df[c] = df[c].astype(float)
        elif not pd.api.types.is_numeric_dtype(df[c]):
            raise RunFileError(f"column {c} is not numeric")
        elif df[c].isna().any():
            raise RunFileError(f"column {c} has empty values")
    return df


def load_table(path: Path, required: Iterable[str]) -> pd.DataFrame:
    """A steps.csv or fronts.csv as written (floats exact), checked by check_table."""
    import pandas as pd

    try:
        df = pd.read_csv(path, **csv_float_kw())
    except (OSError, UnicodeDecodeError, pd.errors.ParserError, pd.errors.EmptyDataError,
            ValueError) as exc:
        raise RunFileError(f"not a readable CSV ({first_line(exc)})") from None
    return check_table(df, required)
