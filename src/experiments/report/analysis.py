"""Every statistic of a report, computed once: the comparisons, families, problems and ranks."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from experiments.rundir.layout import ALL_RUNS_METRICS, STATS_METRICS, SUMMARY_METRICS

from . import across, families, profiles
from .effects import POWER, detectable_a12
from .exact import smallest_p
from .naming import method_key
from .stats import ALPHA, CONFIRMATORY, DEGENERATE, SUCCESS, Ranks, compare, rank_comparison
from .sweep import Sweep

# every run's metrics (success: 0/1); the all-runs totals are added when a run failed
RUN_METRICS: tuple[str, ...] = (*SUMMARY_METRICS, SUCCESS)
# the paper's totals over every run, a run that did not reach the goal counted as +inf
ALL_RUNS: dict[str, str] = ALL_RUNS_METRICS
ACROSS_METRICS: tuple[str, ...] = ("total_energy_J", "total_time_s", "physical_energy_J",
                                   "physical_time_s")
FAMILY_COLUMNS = ("family", "comparisons", "n_min", "n_baseline_min", "alpha_first_step",
                  "smallest_p", "detectable_a12", "better", "worse", "equivalent",
                  "inconclusive")


@dataclass
class Statistics:
    """The report's statistics (``stats`` None: not computed, ``note`` says why)."""

    stats: pd.DataFrame | None = None
    ranks: list[Ranks] = field(default_factory=list)
    across: pd.DataFrame | None = None
    families: pd.DataFrame | None = None
    profiles: pd.DataFrame | None = None
    confirmatory: families.Confirmatory | None = None
    margin: float = 0.01
    all_runs: list[str] = field(default_factory=list)
    note: str = ""


def with_all_runs(frame: pd.DataFrame) -> tuple[pd.DataFrame, list[str]]:
    """The frame with the all-runs totals, when any finished run did not reach the goal."""
    if not len(frame) or (frame[SUCCESS] == 1).all():
        return frame, []
    out = frame.copy()
    for name, metric in ALL_RUNS.items():
        out[name] = np.where(out[SUCCESS] == 1, out[metric], np.inf)
    return out, list(ALL_RUNS)


def family_table(stats: pd.DataFrame) -> pd.DataFrame:
    """Per family: size, the first Holm step's level, and the smallest A12 it can detect."""
    rows = []
    present = [f for f in dict.fromkeys(stats["family"]) if f]
    # the declared family first, then the exploratory ones in metric order, none last
    order = sorted(present, key=lambda f: (f != CONFIRMATORY, f == DEGENERATE))
    for fam in order:
        g = stats[stats["family"] == fam]
        m = len(g)
        n, nb = int(g["n"].min()), int(g["n_baseline"].min())
        fisher = (g["metric"] == SUCCESS).all()
        level = ALPHA / m
        counted = fam != DEGENERATE
        rows.append([fam, m, n, nb, level if counted else math.nan,
                     smallest_p(n, nb) if not fisher else math.nan,
                     detectable_a12(n, nb, level) if counted and not fisher else math.nan,
                     *(int((g["verdict"] == v).sum()) for v in
                       ("better", "worse", "equivalent", "inconclusive"))])
    return pd.DataFrame(rows, columns=list(FAMILY_COLUMNS))


def compute(sweep: Sweep, frame: pd.DataFrame, baseline: str, note: str) -> Statistics:
    """Every statistic against the baseline (none, with ``note``, if it cannot be)."""
    if note:
        return Statistics(note=note)
    if baseline not in set(frame["algorithm"]):
        return Statistics(note=f"No statistics: no finished run of the baseline `{baseline}`.")
    frame = frame.sort_values(["algorithm"], key=lambda s: s.map(
        lambda a: method_key(a, baseline)), kind="stable")
    keys = sweep.group_keys
    spec, margin = families.declared(sweep, STATS_METRICS)
    frame, all_runs = with_all_runs(frame)
    where_keys = [k for k, _ in spec.where if k not in keys] if spec is not None else []
    if families.EVALUATIONS in where_keys and families.LEVEL not in keys:
        where_keys.append(families.LEVEL)  # an equal-CPU group's budget is its level's
    family_of = families.family_function(spec, keys, families.common_values(sweep, where_keys))
    stats = compare(frame, metrics=[*RUN_METRICS, *all_runs], group_keys=keys,
                    baseline=baseline, higher_is_better={SUCCESS: True}, all_runs=all_runs,
                    family_of=family_of, margin=margin)
    problems = across.across_problems(frame, metrics=[*ACROSS_METRICS, *all_runs],
                                      group_keys=keys, baseline=baseline, rope=margin,
                                      all_runs=all_runs)
    # Friedman and Nemenyi with problems (groups) as blocks: the median over the seeds
    medians = across.problem_medians(frame, SUMMARY_METRICS, keys)
    ranks = []
    for m in SUMMARY_METRICS:
        table = medians[medians["metric"] == m].rename(columns={"value": m})
        r = rank_comparison(table, metric=m, block_keys=keys)
        if r is not None:
            ranks.append(r)
    return Statistics(stats=stats, ranks=ranks, across=problems, families=family_table(stats),
                      profiles=profiles.profiles(frame, keys, baseline), confirmatory=spec,
                      margin=margin, all_runs=all_runs)


__all__ = ["ACROSS_METRICS", "ALL_RUNS", "POWER", "RUN_METRICS", "Statistics", "compute"]
