"""A trial's one number: the mean over instances of energy and time relative to a reference run."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from .instances import Instance, Runner, run_overrides
from .protocol import TuningError

REFERENCE_COLUMNS = ("instance", "status", "steps", "total_energy_J", "total_time_s")


def instance_score(run: dict[str, Any], ref: dict[str, Any], failure_score: float) -> float:
    """(E / E_ref + T / T_ref) / 2 of a run that reached the goal; ``failure_score`` (or its
    own score, if higher) for one that did not."""
    own = 0.5 * (run["total_energy_J"] / ref["total_energy_J"]
                 + run["total_time_s"] / ref["total_time_s"])
    if run["status"] == "reached" and math.isfinite(own):
        return own
    return max(failure_score, own) if math.isfinite(own) else failure_score


def references(protocol: dict[str, Any], instances: list[Instance], runner: Runner,
               path: Path, *, strict: bool = True) -> dict[str, dict[str, Any]]:
    """Each instance's reference run (protocol.reference_algorithm's default config at the
    protocol's budget), read from ``path`` (references.csv) or planned and added to it.
    ``strict``: a reference that does not reach the goal is a TuningError."""
    known: dict[str, dict[str, Any]] = {}
    if path.is_file():
        with open(path, newline="") as fh:
            for row in csv.DictReader(fh):
                known[row["instance"]] = {
                    "status": row["status"], "steps": int(row["steps"]),
                    "total_energy_J": float(row["total_energy_J"]),
                    "total_time_s": float(row["total_time_s"])}
    todo = [i for i in instances if i.label not in known]
    if todo:
        algorithm = protocol["reference_algorithm"]
        runs = runner([run_overrides(protocol, algorithm, i) for i in todo])
        for inst, run in zip(todo, runs, strict=True):
            known[inst.label] = {k: run[k] for k in REFERENCE_COLUMNS[1:]}
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "w", newline="") as fh:
            out = csv.writer(fh, lineterminator="\n")
            out.writerow(REFERENCE_COLUMNS)
            for label in sorted(known):
                r = known[label]
                out.writerow([label, r["status"], r["steps"], repr(r["total_energy_J"]),
                              repr(r["total_time_s"])])
    for inst in instances if strict else ():
        ref = known[inst.label]
        if ref["status"] != "reached":
            raise TuningError("train.generator_seeds" if inst.arena == "generated" else
                              "test.arenas", inst.label, f"the reference run "
                              f"({protocol['reference_algorithm']}) ends {ref['status']}: "
                              "choose another instance")
    return {i.label: known[i.label] for i in instances}
