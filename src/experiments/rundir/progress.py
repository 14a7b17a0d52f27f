"""A sweep's expected runs (``sweep.json``) and its ``[k/N]`` progress, counted in the sweep folder.

The launching process writes ``sweep.json`` before any job starts: the command that
finishes the sweep, a token for this launch, and every job's run-directory name. Each
finished job (run or skipped because complete) claims the next number k by creating
``.progress/<token>/<k>`` with O_CREAT | O_EXCL, so k is unique across processes and
machines that share the folder (any launcher), and prints one ``[k/N]`` line.

The ETA (estimate_left_s) is the work left over the parallelism measured so far. Work
left: every job not yet finished at the mean duration of the runs of its kind that ran
(the same overrides but the seed; NSGA-II's runs take several times MOPSO's), else of all
runs that ran. Parallelism: run-seconds spent (finished runs, and the runs in flight,
which leave a marker in ``.progress/<token>-running`` while they plan) over the seconds
since the first run started, so two joblib workers, or a Slurm array of 20, count as that
many whatever their phase. (Dividing by the runs in flight at the moment of the line made
the ETA swing by a factor of 2 on alternate lines, as two workers finished close together
or apart.) A marker older than 5 x the longest finished run is a dead job's and is not
counted. Early in a sweep it can still be off: the first kinds to finish are the short ones.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import time
import uuid
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from boxpush.atomic import atomic_write_text

from .layout import SUMMARY
from .reading import read_summary

log = logging.getLogger(__name__)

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


@dataclass(frozen=True)
class _Claim:
    name: str | None  # None in claims written before names were recorded
    ran_s: float | None  # duration of a run that ran; None for a skipped one
    started_unix: float | None  # when a run that ran started


def _claim_text(name: str, ran_s: float | None, started_unix: float | None) -> str:
    return json.dumps({"name": name, "outcome": "skipped" if ran_s is None else "ran",
                       "ran_s": ran_s, "started_unix": started_unix})


def _parse_claim(text: str) -> _Claim | None:
    if text.startswith("{"):
        data = json.loads(text)
        ran = data.get("ran_s")
        return _Claim(str(data["name"]), None if ran is None else float(ran),
                      None if ran is None else float(data["started_unix"]))
    if text.startswith("ran "):  # an older version's "ran <seconds>"
        return _Claim(None, float(text.split()[1]), None)
    return _Claim(None, None, None) if text.startswith("skipped") else None


def _claims(sweep_dir: Path, token: str) -> list[_Claim]:
    """The finished jobs of this launch, as claimed; a claim still being written is left out."""
    folder = Path(sweep_dir) / PROGRESS_DIR / token
    out = []
    for p in folder.iterdir():
        try:
            claim = _parse_claim(p.read_text(encoding="utf-8"))
        except (OSError, ValueError, KeyError, TypeError, IndexError, UnicodeDecodeError):
            continue
        if claim is not None:
            out.append(claim)
    return out


def _live_starts(sweep_dir: Path, token: str, longest_s: float) -> list[float]:
    """Start times of the runs marked started and not ended; a marker older than 5 x the
    longest run so far is a job that died without removing it, and is not counted."""
    now, out = time.time(), []
    for p in _running_dir(sweep_dir, token).glob("*"):
        try:
            started = float(p.read_text())
        except (OSError, ValueError):
            continue
        if now - started <= 5 * longest_s:
            out.append(started)
    return out


def _kind(job: Mapping[str, Any]) -> tuple[str, ...]:
    """What a job's run length depends on: its overrides but the seed."""
    return tuple(sorted(str(o) for o in job.get("overrides") or ()
                        if str(o).lstrip("+~").partition("=")[0] != "seed"))


def estimate_left_s(plan: SweepPlan, claims: Sequence[_Claim], live_starts: Sequence[float],
                    now: float) -> float | None:
    """Seconds until the sweep ends: the runs not yet finished, each at the mean duration of
    the runs of its kind (same overrides but the seed) that ran, else of all that ran,
    divided by the parallelism measured so far (run-seconds spent / seconds since the
    first run started: 2 for two busy workers, whatever their phase). None before a run
    has run."""
    ran = [c for c in claims if c.ran_s is not None]
    if not ran:
        return None
    mean = sum(c.ran_s for c in ran) / len(ran)  # type: ignore[misc]
    kinds = {j.get("name"): _kind(j) for j in plan.jobs}
    by_kind: dict[tuple[str, ...], list[float]] = {}
    for c in ran:
        if c.name in kinds:
            by_kind.setdefault(kinds[c.name], []).append(c.ran_s)  # type: ignore[arg-type]
    claimed = {c.name for c in claims}
    named = all(c.name is not None for c in claims)
    if named:
        left = [j for j in plan.jobs if j.get("name") not in claimed]
        work = sum(sum(by_kind[k]) / len(by_kind[k]) if (k := _kind(j)) in by_kind else mean
                   for j in left)
        n_left = len(left)
    else:  # claims of an older version: every run left at the mean
        n_left = max(0, len(plan.jobs) - len(claims))
        work = mean * n_left
    if n_left == 0:
        return 0.0
    starts = [c.started_unix for c in ran if c.started_unix is not None] + list(live_starts)
    busy = sum(c.ran_s for c in ran) + sum(now - t for t in live_starts)  # type: ignore[misc]
    first = min(starts) if starts and named else now
    parallel = busy / (now - first) if now > first else 1.0
    parallel = max(1.0, min(float(n_left), parallel))  # no more at once than are left
    return work / parallel


def duration_text(seconds: float) -> str:
    """``1h02m``, ``3m05s`` or ``42s``."""
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}h{m:02d}m" if h else (f"{m}m{s:02d}s" if m else f"{s}s")


def progress_line(k: int, n: int, name: str, summary: Mapping[str, Any], *, skipped: bool,
                  left_s: float | None, what: str | None = None) -> str:
    """``[k/N] name: status, steps, wall time; ETA`` (``left_s``: estimate_left_s; None:
    nothing has run yet). ``what`` replaces the status, steps and time (a job that is not
    a run says its own)."""
    if what is None and skipped:
        what = f"skipped (complete: {summary.get('status')}, {summary.get('steps')} steps)"
    elif what is None:
        what = (f"{summary.get('status')}, {summary.get('steps')} steps, "
                f"{float(summary.get('wall_clock_s', 0.0)):.1f} s")
    if k >= n:
        eta = "done"
    elif left_s is not None:
        eta = f"ETA {duration_text(left_s)}"
    else:
        eta = "ETA ?"
    return f"[{k}/{n}] {name}: {what}; {eta}"


def report_finished(sweep_dir: Path, name: str, summary: Mapping[str, Any], *,
                    skipped: bool, what: str | None = None) -> str | None:
    """Claim k and return the progress line, or None outside a planned sweep."""
    plan = read_sweep_plan(sweep_dir)
    if plan is None:
        return None
    ran_s = started = None
    if not skipped:
        marker = _running_dir(sweep_dir, plan.token) / name
        try:
            started = float(marker.read_text())
        except (OSError, ValueError):  # started before this version, or by hand
            started = time.time() - float(summary.get("wall_clock_s", 0.0))
        ran_s = max(0.0, time.time() - started)
        marker.unlink(missing_ok=True)
    k = claim_number(sweep_dir, plan.token, _claim_text(name, ran_s, started))
    claims = _claims(sweep_dir, plan.token)
    longest = max((c.ran_s for c in claims if c.ran_s is not None), default=0.0)
    left_s = estimate_left_s(plan, claims, _live_starts(sweep_dir, plan.token, longest),
                             time.time())
    return progress_line(k, len(plan.jobs), name, summary, skipped=skipped, left_s=left_s,
                         what=what)


# ------------------------------------------------------------------ inside a Hydra job

def hydra_sweep_dir() -> Path | None:
    """The sweep folder of the Hydra multirun job this code runs in, else None."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    if not HydraConfig.initialized():
        return None
    hc = HydraConfig.get()
    return Path(str(hc.sweep.dir)) if hc.mode == RunMode.MULTIRUN else None


@contextlib.contextmanager
def job_in_flight(out: Path) -> Iterator[None]:
    """The job writing ``out`` is marked in flight for the sweep's ETA while the block runs;
    ended, run or failed, it no longer is. A courtesy: never fails the job."""
    sweep = hydra_sweep_dir()
    marker = None
    try:
        marker = mark_started(sweep, out.name) if sweep is not None else None
    except OSError as exc:
        log.warning("progress not counted in %s: %s", sweep, exc)
    try:
        yield
    finally:  # job_finished removed it already if the job ran
        if marker is not None:
            marker.unlink(missing_ok=True)


def job_finished(out: Path, summary: Mapping[str, Any], *, skipped: bool,
                 what: str | None = None) -> None:
    """Print the sweep's ``[k/N]`` line when the job writing ``out`` is part of a planned
    sweep (report_finished); never fails the job."""
    sweep = hydra_sweep_dir()
    if sweep is None:
        return
    try:
        line = report_finished(sweep, out.name, summary, skipped=skipped, what=what)
    except OSError as exc:
        log.warning("progress not counted in %s: %s", sweep, exc)
        return
    if line is not None:
        print(line, flush=True)
