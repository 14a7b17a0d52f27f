"""A sweep as the report reads it: its runs (complete, incomplete, duplicate, missing)."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from boxpush.trajectory import STATUSES as FINISHED  # the planner's statuses, collided too
from experiments.rundir.layout import (
    FRONTS,
    FRONTS_COLUMNS,
    RECORDING,
    STEPS,
    STEPS_COLUMNS,
)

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


def value_text(v: Any) -> str:
    """A config value as a group value: strings as they are, anything else as JSON."""
    return v if isinstance(v, str) else json.dumps(v, sort_keys=True)
