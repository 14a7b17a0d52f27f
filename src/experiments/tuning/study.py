"""The tuning loop: Optuna's seeded TPE, one trial after another, its trials CSV replayed."""

from __future__ import annotations

import csv
import json
import logging
import time
from pathlib import Path
from typing import Any

from .instances import Runner, run_overrides, training_instances
from .protocol import Param, TuningError, load_space
from .score import instance_score, references

log = logging.getLogger(__name__)
TRIALS = "trials.csv"  # number, value, failed, params: deterministic, replayed on a restart
TIMINGS = "timings.csv"  # number, wall and CPU seconds: not deterministic
PROTOCOL = "protocol.json"  # what the trials were made with: a restart must match it


def _distributions(space: list[Param]) -> dict[str, Any]:
    from optuna.distributions import (
        CategoricalDistribution,
        FloatDistribution,
        IntDistribution,
    )

    out: dict[str, Any] = {}
    for p in space:
        if p.type == "float":
            out[p.key] = FloatDistribution(float(p.low), float(p.high), log=p.log)
        elif p.type == "int":
            out[p.key] = IntDistribution(int(p.low), int(p.high), log=p.log)
        else:
            out[p.key] = CategoricalDistribution(list(p.choices))
    return out


def param_overrides(params: dict[str, Any]) -> list[str]:
    """``algorithm.<key>=<value>`` of a trial's parameters (floats as repr: exact)."""
    return [f"algorithm.{k}={v!r}" if isinstance(v, float) else f"algorithm.{k}={v}"
            for k, v in params.items()]


def _parse(value: str, p: Param) -> Any:
    if p.type == "float":
        return float(value)
    if p.type == "int":
        return int(value)
    for c in p.choices:
        if str(c) == value:
            return c
    raise ValueError(value)


def _read_trials(path: Path, space: list[Param]) -> list[dict[str, Any]]:
    if not path.is_file():
        return []
    with open(path, newline="") as fh:
        return [{"number": int(r["number"]), "value": float(r["value"]),
                 "failed": int(r["failed"]),
                 "params": {p.key: _parse(r[p.key], p) for p in space}}
                for r in csv.DictReader(fh)]


def _write_trials(path: Path, rows: list[dict[str, Any]], space: list[Param]) -> None:
    tmp = path.with_suffix(".tmp")
    with open(tmp, "w", newline="") as fh:
        out = csv.writer(fh, lineterminator="\n")
        out.writerow(["number", "value", "failed", *[p.key for p in space]])
        for r in rows:
            out.writerow([r["number"], repr(r["value"]), r["failed"],
                          *[repr(v) if isinstance(v, float) else v
                            for v in (r["params"][p.key] for p in space)]])
    tmp.replace(path)


def study_fingerprint(protocol: dict[str, Any], algorithm: str,
                      space: list[Param]) -> dict[str, Any]:
    """Everything a trial's value depends on (not out, jobs, action, trials)."""
    keys = ("sampler_seed", "startup_trials", "budget_evaluations", "planner",
            "reference_algorithm", "failure_score", "train")
    return {"algorithm": algorithm, **{k: protocol[k] for k in keys},
            "space": [p.__dict__ | {"choices": list(p.choices)} for p in space]}


def tune(protocol: dict[str, Any], algorithm: str, out: Path) -> list[dict[str, Any]]:
    """Run (or finish) ``protocol['trials']`` trials of ``algorithm``; returns the trials.

    The trials already in ``out/<algorithm>/trials.csv`` are replayed: the sampler is asked
    again (it proposes the same parameters, which is checked) and told the stored value, so
    that a restarted study continues exactly as an uninterrupted one.
    """
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    space = load_space(algorithm)
    folder = out / algorithm
    folder.mkdir(parents=True, exist_ok=True)
    fingerprint = study_fingerprint(protocol, algorithm, space)
    stamp = folder / PROTOCOL
    if stamp.is_file() and json.loads(stamp.read_text()) != fingerprint:
        raise TuningError("out", str(folder), "holds trials of another protocol or space "
                          f"({stamp}); choose another out= or delete the folder")
    stamp.write_text(json.dumps(fingerprint, indent=1, sort_keys=True) + "\n")
    done = _read_trials(folder / TRIALS, space)
    sampler = optuna.samplers.TPESampler(seed=protocol["sampler_seed"],
                                         n_startup_trials=protocol["startup_trials"])
    study = optuna.create_study(direction="minimize", sampler=sampler)
    dists = _distributions(space)
    instances = training_instances(protocol)
    rows: list[dict[str, Any]] = []
    with Runner(protocol["jobs"]) as runner:
        refs = references(protocol, instances, runner, out / "references.csv")
        for number in range(protocol["trials"]):
            trial = study.ask(dists)
            if number < len(done):
                row = done[number]
                if row["params"] != trial.params:
                    raise TuningError("out", str(folder), f"trial {number}'s stored parameters "
                                      "differ from the sampler's: the trials were made with "
                                      "another sampler or Optuna; delete the folder")
                study.tell(trial, row["value"])
                rows.append(row)
                continue
            t0 = time.perf_counter()
            jobs = [run_overrides(protocol, algorithm, i, param_overrides(trial.params))
                    for i in instances]
            runs = runner(jobs)
            scores = [instance_score(r, refs[i.label], protocol["failure_score"])
                      for i, r in zip(instances, runs, strict=True)]
            value = sum(scores) / len(scores)
            failed = sum(r["status"] != "reached" for r in runs)
            study.tell(trial, value)
            row = {"number": number, "value": value, "failed": failed,
                   "params": dict(trial.params)}
            rows.append(row)
            _write_trials(folder / TRIALS, rows, space)
            wall = time.perf_counter() - t0
            cpu = sum(r["cpu_s"] for r in runs)
            _append_timing(folder / TIMINGS, number, wall, cpu)
            best = min(r["value"] for r in rows)
            log.info("%s trial %d/%d: %.4f (%d failed), best %.4f, %.1f s wall", algorithm,
                     number + 1, protocol["trials"], value, failed, best, wall)
    return rows


def _append_timing(path: Path, number: int, wall: float, cpu: float) -> None:
    new = not path.is_file()
    with open(path, "a", newline="") as fh:
        out = csv.writer(fh, lineterminator="\n")
        if new:
            out.writerow(["number", "wall_s", "planning_cpu_s"])
        out.writerow([number, f"{wall:.2f}", f"{cpu:.2f}"])


def best_trial(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The trial with the least value (the first of equal ones)."""
    return min(rows, key=lambda r: (r["value"], r["number"]))
