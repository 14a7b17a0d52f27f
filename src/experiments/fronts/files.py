"""The files of a fronts job directory, their names, and reading a complete job back."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from experiments.rundir.runnames import fronts_job_name

FRONTS_FILE = "state_fronts.csv"  # the feasible front at every checkpoint: byte-identical
CPU_FILE = "state_cpu.csv"  # CPU seconds at every checkpoint: measured, so apart
JOB_FILE = "fronts_job.json"  # written last: the config, its hash and the states


def job_name(config: Mapping[str, Any]) -> str:
    """A job directory's name from its plain config (experiments.rundir.runnames)."""
    return fronts_job_name(config["arena"]["name"], config["algorithm"]["name"],
                           config["budget"]["evaluations"], config["planner"]["distance"],
                           config["seed"])


def dir_name(cfg: Any, seed: str) -> str:
    """A job directory's name from its composed config and its seed (for prevalidation)."""
    return fronts_job_name(cfg.arena.name, cfg.algorithm.name, cfg.budget.evaluations,
                           cfg.planner.distance, seed)


def read_job(job_dir: Path) -> dict[str, Any] | None:
    """fronts_job.json of a complete job directory (both CSV files present), else None."""
    path = Path(job_dir) / JOB_FILE
    if not (path.is_file() and (path.parent / FRONTS_FILE).is_file()
            and (path.parent / CPU_FILE).is_file()):
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def complete_jobs(sweep_dir: Path, names: Sequence[str] | None = None) -> list[str]:
    """The job directories in ``sweep_dir`` (of ``names``, if given) that hold a complete job."""
    found = sorted(p.parent.name for p in Path(sweep_dir).glob(f"*/{JOB_FILE}")
                   if read_job(p.parent) is not None)
    return found if names is None else [n for n in names if n in set(found)]
