"""The steps.csv and fronts.csv files of a sweep's runs, read in one batch and checked against
their summaries."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pandas as pd

from experiments.rundir.layout import (
    FRONTS,
    STEPS,
    STEPS_COLUMNS,
)
from experiments.rundir.reading import (
    RunFileError,
    check_table,
    csv_float_kw,
    load_table,
)

from .sweep import (
    FRONTS_REQUIRED,
    STEPS_REQUIRED,
    Run,
    Sweep,
)


def read_steps(runs: list[Run], root: Path, warn: list[str]) -> pd.DataFrame | None:
    """Parse the finished runs' steps.csv in one batch; sets ``run.step_rows``."""
    header = ",".join(STEPS_COLUMNS)
    texts: list[str] = []
    owners: list[int] = []
    singles: list[int] = []
    for i, r in enumerate(runs):
        if not r.finished:
            continue
        path = root / r.name / STEPS
        if STEPS not in r.files:
            warn.append(f"{path}: missing in a complete run (left out of the step table and "
                        "trajectories)")
            continue
        try:
            with open(path, encoding="utf-8") as fh:
                text = fh.read()
        except (OSError, UnicodeDecodeError):
            singles.append(i)  # the single reader says why
            continue
        head, _, body = text.partition("\n")
        if head == header and '"' not in body and (not body or body.endswith("\n")):
            texts.append(body)
            owners.append(i)
        else:
            singles.append(i)
    frames: list[pd.DataFrame] = []
    counts: list[int] = []
    order: list[int] = []
    if texts:
        n_rows = [t.count("\n") for t in texts]
        try:
            big = pd.read_csv(io.StringIO(header + "\n" + "".join(texts)), **csv_float_kw())
            if len(big) != sum(n_rows):
                raise ValueError("row count")
            check_table(big, STEPS_REQUIRED)
        except (ValueError, pd.errors.ParserError, RunFileError):
            singles = sorted(singles + owners)  # a damaged file in the batch: one by one
        else:
            frames.append(big)
            counts += n_rows
            order += owners
    for i in singles:
        path = root / runs[i].name / STEPS
        try:
            df = load_table(path, STEPS_REQUIRED)
        except RunFileError as exc:
            warn.append(f"{path}: {exc} (left out of the step table and trajectories)")
            continue
        frames.append(df[list(STEPS_COLUMNS)] if set(STEPS_COLUMNS) <= set(df.columns)
                      else df)
        counts.append(len(df))
        order.append(i)
    if not frames:
        return None
    steps = pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]
    cnt = np.asarray(counts, dtype=int)
    steps["_run"] = np.repeat(np.asarray(order, dtype=int), cnt)
    ends = np.cumsum(cnt)
    for i, a, b in zip(order, (ends - cnt).tolist(), ends.tolist(), strict=True):
        runs[i].step_rows = (a, b)
    _check_totals(runs, steps, order, root, warn)
    return steps


def _check_totals(runs: list[Run], steps: pd.DataFrame, order: list[int], root: Path,
                  warn: list[str]) -> None:
    """Cross-check summary.json against steps.csv; disagreement is a warning, not an error."""
    run = steps["_run"]
    g = steps.groupby("_run", sort=True)
    idx = np.asarray(sorted(order), dtype=int)
    sums = pd.DataFrame({
        "steps": g.size().astype(float), "total_energy_J": g["f2"].sum(),
        "total_time_s": g["f1"].sum(),
        "physical_energy_J": (steps["e1"] + steps["e2"]).groupby(run).sum(),
        "physical_time_s": (steps["t1"] + steps["t2"]).groupby(run).sum()}).reindex(idx)
    sums = sums.fillna(0.0)  # a run with an empty steps.csv
    keys = list(sums.columns)
    want = np.array([[float(runs[i].summary[k]) for k in keys] for i in idx]).reshape(-1,
                                                                                      len(keys))
    got = sums.to_numpy(dtype=float)
    close = np.isclose(want, got, rtol=1e-9, atol=1e-9)
    in_order = steps["step"].to_numpy() == g.cumcount().to_numpy() + 1
    ordered = pd.Series(in_order).groupby(run.to_numpy()).all().reindex(idx, fill_value=True)
    for j in np.flatnonzero(~close.all(axis=1) | ~ordered.to_numpy()):
        i = int(idx[j])
        r = runs[i]
        bad = [f"{k}={(int(a) if k == 'steps' else a)!r} vs {(int(b) if k == 'steps' else b)!r}"
               for k, a, b, ok in zip(keys, want[j], got[j], close[j], strict=True) if not ok]
        if bad:
            warn.append(f"{root / r.name}: summary.json disagrees with steps.csv "
                        f"({'; '.join(bad)})")
        if not ordered.iloc[j]:
            n = int(got[j][0])
            warn.append(f"{root / r.name}: steps.csv step numbers are not 1..{n} in order")


def read_fronts(sweep: Sweep, runs: list[Run]) -> None:
    """Read fronts.csv of the given runs (the ones a figure draws); damage is a warning."""
    for r in runs:
        if r.fronts is not None or not r.finished:
            continue
        path = sweep.root / r.name / FRONTS
        if FRONTS not in r.files:
            continue  # counted once in read_sweep
        try:
            r.fronts = load_table(path, FRONTS_REQUIRED)
        except RunFileError as exc:
            sweep.warnings.append(f"{path}: {exc} (left out of the front figures)")
