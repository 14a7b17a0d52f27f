"""Decision regret at a fixed state: a front's chosen point against the reference front's pick.

One yardstick per state, the same for every algorithm: ``g(f) = sum_i (f_i - ideal_i) /
scale_i``, the sum of objectives normalised by the reference front's ideal and nadir points
(``scale = nadir - ideal``, a zero range counting as 1; experiments.fronts.quality).

- **front rule** (the paper's, ``boxpush.decision.choose``: min-max over the front's own
  extent): ``c`` = its pick on the algorithm's front A, ``r`` = its pick on the reference front
  R. On R the rule's own normalisation *is* the yardstick, so ``g(r) = min_R g``.

  - ``regret = g(c) - g(r)``
  - ``decision_loss = g(c) - min_A g``: what normalising by A's own extent costs (>= 0);
  - ``front_loss = min_A g - min_R g``: what A's best point lacks against R's (>= 0 at the
    budget R is made of, since R weakly dominates every point of A there);
  - ``regret = decision_loss + front_loss``.

- **fixed rule** (``planner.decision=fixed``, ``boxpush.decision.choose_fixed`` with the
  state's fixed divisors): ``c'`` on A, ``r'`` on R, measured with the same g:

  - ``regret_fixed = g(c') - g(r')``
  - ``decision_loss_fixed = g(c') - min_A g``, the same ``front_loss``, and
  - ``ref_offset_fixed = min_R g - g(r') <= 0``: where the fixed rule's pick on R lies from
    the yardstick's best point of R;
  - ``regret_fixed = decision_loss_fixed + front_loss + ref_offset_fixed``.

A front without a feasible point has none of these (NaN); so has the fixed rule of a job whose
fronts_job.json records no null move (made before it did).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from boxpush.decision import choose, choose_fixed, fixed_scale

# column -> higher is better (none is)
REGRET_COLUMNS = {"regret": False, "decision_loss": False, "front_loss": False,
                  "regret_fixed": False, "decision_loss_fixed": False,
                  "ref_offset_fixed": False}
# compared by the statistics (the parts of regret_fixed other than front_loss are not)
REGRET_METRICS = {"regret": False, "decision_loss": False, "front_loss": False,
                  "regret_fixed": False}


def regret_parts(F: np.ndarray, ref_front: np.ndarray, ideal: np.ndarray, scale: np.ndarray,
                 fixed: np.ndarray | None) -> dict[str, float]:
    """The REGRET_COLUMNS of one front at one state.

    F (k, 2): the algorithm's feasible front; ref_front (r, 2): the state's reference front;
    ideal (2,), scale (2,): the yardstick's normalisation (the reference front's ideal and
    nadir - ideal, a zero range as 1); fixed (2,): the fixed rule's divisors at the state
    (boxpush.decision.fixed_scale), or None (then the fixed columns are NaN).
    """
    out = dict.fromkeys(REGRET_COLUMNS, math.nan)
    F = np.asarray(F, dtype=float).reshape(-1, 2)
    R = np.asarray(ref_front, dtype=float).reshape(-1, 2)
    if len(F) == 0 or len(R) == 0:
        return out
    g_a = ((F - ideal) / scale).sum(axis=1)
    g_r = ((R - ideal) / scale).sum(axis=1)
    best_a, best_r = float(g_a.min()), float(g_r.min())
    c, r = choose(F), choose(R)
    out["regret"] = float(g_a[c] - g_r[r])
    out["decision_loss"] = float(g_a[c]) - best_a
    out["front_loss"] = best_a - best_r
    if fixed is not None:
        c, r = choose_fixed(F, fixed), choose_fixed(R, fixed)
        out["regret_fixed"] = float(g_a[c] - g_r[r])
        out["decision_loss_fixed"] = float(g_a[c]) - best_a
        out["ref_offset_fixed"] = best_r - float(g_r[r])
    return out


def fixed_divisors(job: dict[str, Any], state: dict[str, Any]) -> np.ndarray | None:
    """The fixed rule's divisors at a state of a job: the job config's
    ``planner.decision_scale``, else the state's null move (None if the job lacks both)."""
    scale = ((job.get("config") or {}).get("planner") or {}).get("decision_scale")
    null = state.get("null_move")
    if scale is None and null is None:
        return None
    return fixed_scale(np.asarray(scale if null is None else null, dtype=float), scale)


def score_regret(points: pd.DataFrame, refs: dict[tuple[Any, ...], dict[str, Any]],
                 jobs: Sequence[dict[str, Any]], run_keys: Sequence[str]) -> pd.DataFrame:
    """``run_keys``, state and REGRET_COLUMNS of every job and state, at the job's final
    checkpoint (its whole budget)."""
    final = points[points["checkpoint"] == points["budget.evaluations"]]
    grouped = {k: g for k, g in final.groupby([*run_keys, "state"], sort=False)}
    rows = []
    for job in jobs:
        run = tuple(job[k] for k in run_keys)
        for st in job["states"]:
            ref = refs.get((job["arena"], job["planner.distance"], st["index"]))
            g = grouped.get((*run, st["index"]))
            F = np.zeros((0, 2)) if g is None else g[["f1_s", "f2_J"]].to_numpy(float)
            parts = (dict.fromkeys(REGRET_COLUMNS, math.nan) if ref is None else
                     regret_parts(F, ref["front"], ref["ideal"], ref["scale"],
                                  fixed_divisors(job, st)))
            rows.append({**dict(zip(run_keys, run, strict=True)), "state": st["index"],
                         **parts})
    return pd.DataFrame(rows, columns=[*run_keys, "state", *REGRET_COLUMNS])
