"""What a run directory holds: its files' names, their columns and the summary's keys.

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
# what the report's statistics compare: the summary metrics, success (0/1), and the primary
# endpoints (the paper's totals, then the physical ones) over every run (a run that did not
# reach the goal counted worst)
ALL_RUNS_METRICS: dict[str, str] = {"total_energy_J_all_runs": "total_energy_J",
                                    "total_time_s_all_runs": "total_time_s",
                                    "physical_energy_J_all_runs": "physical_energy_J",
                                    "physical_time_s_all_runs": "physical_time_s"}
STATS_METRICS: tuple[str, ...] = (*SUMMARY_METRICS, "success", *ALL_RUNS_METRICS)
