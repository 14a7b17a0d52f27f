"""Writing a run directory: steps.csv, fronts.csv, the recording, then summary.json, atomically
(the files and their columns: experiments.rundir.layout)."""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from boxpush import Trajectory
from boxpush.atomic import stage, tmp_path

if TYPE_CHECKING:
    pass

from .checksums import config_hash, sha256_file
from .layout import (
    CHECKSUMS,
    FRONTS,
    FRONTS_COLUMNS,
    NOISE_COLUMNS,
    RECORDING,
    STEPS,
    STEPS_COLUMNS,
    SUMMARY,
)

VERSION_PACKAGES: tuple[str, ...] = (
    "boxpush", "numpy", "scipy", "numba", "pandas", "pymoo", "moocore", "hydra-core",
    "omegaconf", "rerun-sdk",
)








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
    except Exception:  # an old or unusual numpy build: say so, do not fail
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
        **traj.totals(),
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
            staged.append((stage(final, write), final))
        # the checksums of the bytes on disk, so summary.json vouches for what is there
        sums = {final.name: sha256_file(tmp) for tmp, final in staged}
        text = summary_json({**summary, CHECKSUMS: sums})
        summary_path = run_dir / SUMMARY
        staged.append((stage(summary_path,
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






# ---------------------------------------------------------------------------- readers















