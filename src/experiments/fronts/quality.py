"""Front quality of a ``fronts`` sweep: reference fronts, normalised HV, IGD+, EAF, anytime.

For each arena, distance and state, the **reference front** is the non-dominated union of
the final fronts of every algorithm and seed at the largest budget of the sweep. Objectives
are normalised per state by the reference front's ideal and nadir points,
``f' = (f - ideal) / (nadir - ideal)`` (a zero range counts as 1), and every front is scored
with one reference point ``REF_POINT = (1.1, 1.1)`` for all algorithms:
``hv_norm = HV(front') / HV(reference')`` (pymoo's HV; 1 = as good as the reference, 0 for
no feasible point) and ``igd_plus`` (pymoo's IGD+ to the reference', empty when the front is
empty). The empirical attainment function (moocore) compares two algorithms at the state
where their median ``hv_norm`` differ most; anytime curves are the median ``hv_norm`` over
seeds and states against evaluations and against CPU seconds.

The files and figures: experiments.fronts.report.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .files import CPU_FILE, FRONTS_FILE, read_job

REF_POINT = np.array([1.1, 1.1])
GROUP = ["arena", "planner.distance"]  # a reference front is per group and state
RUN_KEYS = [*GROUP, "budget.evaluations", "algorithm", "seed"]
METRICS = {"hv_norm": True, "igd_plus": False}  # metric -> higher is better


class FrontQualityError(ValueError):
    """The sweep folder holds no complete fronts job."""


def load(sweep_dir: Path) -> tuple[pd.DataFrame, pd.DataFrame, list[dict[str, Any]]]:
    """(points, cpu, jobs) of every complete job directory under ``sweep_dir``."""
    points, cpu, jobs = [], [], []
    for d in sorted(p for p in Path(sweep_dir).iterdir() if p.is_dir()):
        job = read_job(d)
        if job is None:
            continue
        keys = {k: job[k] for k in RUN_KEYS}
        f = pd.read_csv(d / FRONTS_FILE)
        c = pd.read_csv(d / CPU_FILE)
        for k, v in keys.items():
            f[k] = v
            c[k] = v
        points.append(f)
        cpu.append(c)
        jobs.append(job)
    if not jobs:
        raise FrontQualityError(f"{sweep_dir}: no complete fronts job (no fronts_job.json)")
    return pd.concat(points, ignore_index=True), pd.concat(cpu, ignore_index=True), jobs


def nondominated(F: np.ndarray) -> np.ndarray:
    """The distinct non-dominated rows of F (n, 2), sorted by f1 (minimisation)."""
    if len(F) == 0:
        return F.reshape(0, 2)
    F = np.unique(F, axis=0)  # sorted by f1, then f2
    best = np.minimum.accumulate(F[:, 1])
    keep = np.ones(len(F), dtype=bool)
    keep[1:] = F[1:, 1] < best[:-1]
    return F[keep]


def hv(Fn: np.ndarray) -> float:
    """pymoo's hypervolume of normalised points w.r.t. REF_POINT (0 for none)."""
    from pymoo.indicators.hv import HV

    if len(Fn) == 0:
        return 0.0
    return float(HV(ref_point=REF_POINT).do(Fn))


def igd_plus(Fn: np.ndarray, ref_n: np.ndarray) -> float:
    """pymoo's IGD+ of normalised points to the normalised reference front (nan for none)."""
    from pymoo.indicators.igd_plus import IGDPlus

    if len(Fn) == 0:
        return math.nan
    return float(IGDPlus(ref_n).do(Fn))


def reference_fronts(points: pd.DataFrame) -> dict[tuple[Any, ...], dict[str, Any]]:
    """(arena, distance, state) -> reference front, ideal, nadir, scale and its HV."""
    out = {}
    for key, g in points.groupby(GROUP, sort=True):
        top = g["budget.evaluations"].max()
        final = g[(g["budget.evaluations"] == top) & (g["checkpoint"] == top)]
        for state, s in final.groupby("state", sort=True):
            ref = nondominated(s[["f1_s", "f2_J"]].to_numpy(float))
            ideal, nadir = ref.min(axis=0), ref.max(axis=0)
            scale = np.where(nadir > ideal, nadir - ideal, 1.0)
            ref_n = (ref - ideal) / scale
            out[(*key, int(state))] = {"front": ref, "ideal": ideal, "nadir": nadir,
                                       "scale": scale, "front_n": ref_n, "hv": hv(ref_n),
                                       "budget": int(top)}
    return out


def score(points: pd.DataFrame, refs: dict[tuple[Any, ...], dict[str, Any]],
          jobs: Sequence[dict[str, Any]]) -> pd.DataFrame:
    """hv_norm and igd_plus of every job, state and checkpoint (empty fronts included)."""
    rows = []
    grouped = {k: g for k, g in points.groupby([*RUN_KEYS, "state", "checkpoint"], sort=False)}
    for job in jobs:
        run = tuple(job[k] for k in RUN_KEYS)
        for st in job["states"]:
            ref = refs.get((job["arena"], job["planner.distance"], st["index"]))
            for cp in job["checkpoints"]:
                g = grouped.get((*run, st["index"], cp))
                F = (np.zeros((0, 2)) if g is None else g[["f1_s", "f2_J"]].to_numpy(float))
                if ref is None:  # no algorithm found a feasible point at the top budget
                    h, i = math.nan, math.nan
                else:
                    Fn = (F - ref["ideal"]) / ref["scale"]
                    h = hv(Fn) / ref["hv"] if ref["hv"] > 0 else math.nan
                    i = igd_plus(Fn, ref["front_n"])
                rows.append({**dict(zip(RUN_KEYS, run, strict=True)), "state": st["index"],
                             "checkpoint": cp, "n_points": len(F), "hv_norm": h,
                             "igd_plus": i})
    return pd.DataFrame(rows)










