"""A sweep's expected runs (``sweep.json``) and its ``[k/N]`` progress, counted in the sweep folder.

The launching process writes ``sweep.json`` before any job starts: the command that
finishes the sweep, a token for this launch, and every job's run-directory name. Each
finished job (run or skipped because complete) claims the next number k by creating
``.progress/<token>/<k>`` with O_CREAT | O_EXCL, so k is unique across processes and
machines that share the folder (any launcher), and prints one ``[k/N]`` line.

The ETA is the mean duration of the runs that ran so far times the runs left, divided by
the runs in flight: a job that starts planning leaves a marker in ``.progress/<token>-running``
(removed when it ends, run or failed), so two joblib workers, or a Slurm array of 20,
count as that many at once. (Elapsed time / runs done, the first estimate, was too high
by about the parallelism until the sweep had run a while.) Early in a sweep of mixed run
lengths it can be off either way: the first runs to finish are the short ones, and a live
run longer than 5 x the longest finished one is taken for a dead job.
"""

from __future__ import annotations

import json
import os
import time
import uuid
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .runfiles import SUMMARY, atomic_write_text, read_summary

SWEEP_FILE = "sweep.json"
PROGRESS_DIR = ".progress"


@dataclass(frozen=True)
class SweepPlan:
    """What ``sweep.json`` holds."""

    command: str
    token: str
    started_unix: float
    jobs: tuple[dict[str, Any], ...]  # {"name": run dir name, "overrides": [...]}

    @property
    def names(self) -> list[str]:
        return [j["name"] for j in self.jobs]


def write_sweep_plan(sweep_dir: Path, command: str,
                     jobs: Sequence[Mapping[str, Any]]) -> SweepPlan:
    """Write ``sweep.json`` for a new launch into ``sweep_dir`` (made if needed)."""
    plan = SweepPlan(command=command, token=uuid.uuid4().hex, started_unix=time.time(),
                     jobs=tuple(dict(j) for j in jobs))
    Path(sweep_dir).mkdir(parents=True, exist_ok=True)
    text = json.dumps({"command": plan.command, "token": plan.token,
                       "started_unix": plan.started_unix, "jobs": list(plan.jobs)}, indent=1)
    atomic_write_text(Path(sweep_dir) / SWEEP_FILE, text + "\n")
    return plan


def read_sweep_plan(sweep_dir: Path) -> SweepPlan | None:
    """The sweep's plan, or None if there is no readable ``sweep.json``."""
    try:
        data = json.loads((Path(sweep_dir) / SWEEP_FILE).read_text(encoding="utf-8"))
        return SweepPlan(command=str(data["command"]), token=str(data["token"]),
                         started_unix=float(data["started_unix"]),
                         jobs=tuple(dict(j) for j in data["jobs"]))
    except (OSError, ValueError, KeyError, TypeError):
        return None


def complete_runs(sweep_dir: Path, names: Sequence[str]) -> list[str]:
    """The names whose run directory holds a summary.json (written last, atomically)."""
    return [n for n in names if (Path(sweep_dir) / n / SUMMARY).is_file()
            and read_summary(Path(sweep_dir) / n) is not None]


def claim_number(sweep_dir: Path, token: str, outcome: str) -> int:
    """The next finished-run number k of this launch, unique across processes."""
    folder = Path(sweep_dir) / PROGRESS_DIR / token
    folder.mkdir(parents=True, exist_ok=True)
    k = len(os.listdir(folder)) + 1
    while True:
        try:
            fd = os.open(folder / str(k), os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            k += 1
            continue
        with os.fdopen(fd, "w") as fh:
            fh.write(outcome)
        return k


def _running_dir(sweep_dir: Path, token: str) -> Path:
    return Path(sweep_dir) / PROGRESS_DIR / f"{token}-running"


def mark_started(sweep_dir: Path, name: str) -> Path | None:
    """Mark the run ``name`` as in flight (its start time); None outside a planned sweep."""
    plan = read_sweep_plan(sweep_dir)
    if plan is None:
        return None
    path = _running_dir(sweep_dir, plan.token) / name
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, repr(time.time()))
    return path


def _ran_durations(sweep_dir: Path, token: str) -> list[float]:
    """Durations (s) of the runs of this launch that ran (not skipped), as claimed; a claim
    still being written, or one without a duration, is left out."""
    folder = Path(sweep_dir) / PROGRESS_DIR / token
    out = []
    for p in folder.iterdir():
        try:
            outcome, duration = p.read_text().split()
            if outcome == "ran":
                out.append(float(duration))
        except (OSError, ValueError):
            continue
    return out


def _in_flight(sweep_dir: Path, token: str, longest_s: float) -> int:
    """Runs marked started and not ended; a marker older than 5 x the longest run so far
    is a job that died without removing it, and is not counted."""
    now, n = time.time(), 0
    for p in _running_dir(sweep_dir, token).glob("*"):
        try:
            n += now - float(p.read_text()) <= 5 * longest_s
        except (OSError, ValueError):
            pass
    return n


def _duration(seconds: float) -> str:
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}h{m:02d}m" if h else (f"{m}m{s:02d}s" if m else f"{s}s")


def progress_line(k: int, n: int, name: str, summary: Mapping[str, Any], *, skipped: bool,
                  mean_run_s: float | None, in_flight: int) -> str:
    """``[k/N] name: status, steps, wall time, ETA``: the ETA is the mean duration of the
    runs that ran so far (None: none yet) times the runs left over the runs in flight."""
    if skipped:
        what = f"skipped (complete: {summary.get('status')}, {summary.get('steps')} steps)"
    else:
        what = (f"{summary.get('status')}, {summary.get('steps')} steps, "
                f"{float(summary.get('wall_clock_s', 0.0)):.1f} s")
    left = n - k
    if left <= 0:
        eta = "done"
    elif mean_run_s is not None:
        eta = f"ETA {_duration(mean_run_s * left / max(1, min(in_flight, left)))}"
    else:
        eta = "ETA ?"
    return f"[{k}/{n}] {name}: {what}; {eta}"


def report_finished(sweep_dir: Path, name: str, summary: Mapping[str, Any], *,
                    skipped: bool) -> str | None:
    """Claim k and return the progress line, or None outside a planned sweep."""
    plan = read_sweep_plan(sweep_dir)
    if plan is None:
        return None
    outcome = "skipped"
    if not skipped:
        marker = _running_dir(sweep_dir, plan.token) / name
        try:
            started = float(marker.read_text())
        except (OSError, ValueError):  # started before this version, or by hand
            started = time.time() - float(summary.get("wall_clock_s", 0.0))
        outcome = f"ran {max(0.0, time.time() - started):.3f}"
        marker.unlink(missing_ok=True)
    k = claim_number(sweep_dir, plan.token, outcome)
    durations = _ran_durations(sweep_dir, plan.token)
    mean = sum(durations) / len(durations) if durations else None
    # this run has ended: the others in flight, and the next job a worker takes up
    in_flight = _in_flight(sweep_dir, plan.token, max(durations, default=0.0)) + 1
    return progress_line(k, len(plan.jobs), name, summary, skipped=skipped,
                         mean_run_s=mean, in_flight=in_flight)
