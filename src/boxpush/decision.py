"""The decision rules (the paper's min-max over the front, a fixed one) and the 2-D hypervolume."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .trajectory import StepRecord


# planner.decision: "front" (the paper's rule, min-max over the front found) or "fixed"
DECISIONS = ("front", "fixed")


def choose(F: np.ndarray) -> int:
    """Index of the solution with the least sum of min-max normalised objectives.

    F is (k, m). An objective that is constant over the front contributes 0. Ties go to the
    smaller f1, then f2, ..., then the lower index, so the choice is deterministic.
    """
    F = np.asarray(F, dtype=float)
    if F.ndim != 2 or len(F) == 0:
        raise ValueError("choose: the front is empty")
    lo, hi = F.min(axis=0), F.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    return _least(F, ((F - lo) / span).sum(axis=1))


def fixed_scale(null_F: np.ndarray, scale: np.ndarray | tuple[float, ...] | None = None
                ) -> np.ndarray:
    """The fixed rule's divisors (m,): ``scale`` if given, else the objectives ``null_F`` (m,)
    of the state's null move (no turn, no push: ``StepProblem.null_move``). A divisor that is
    not a positive finite number counts as 1 (as a zero range does in ``choose``)."""
    s = np.asarray(null_F if scale is None else scale, dtype=float).reshape(-1)
    return np.where(np.isfinite(s) & (s > 0), s, 1.0)


def choose_fixed(F: np.ndarray, scale: np.ndarray) -> int:
    """Index of the solution with the least sum of objectives divided by a fixed ``scale``.

    F is (k, m), ``scale`` (m,) positive (``fixed_scale``): the weights do not depend on the
    front, so a point's rank among the others does not change when points are added or
    removed. Ties as in ``choose``.
    """
    F = np.asarray(F, dtype=float)
    if F.ndim != 2 or len(F) == 0:
        raise ValueError("choose_fixed: the front is empty")
    scale = np.asarray(scale, dtype=float).reshape(-1)
    if scale.shape != (F.shape[1],) or not np.all(np.isfinite(scale) & (scale > 0)):
        raise ValueError(f"choose_fixed: scale {scale.tolist()} must be {F.shape[1]} positive "
                         "finite numbers")
    return _least(F, (F / scale).sum(axis=1))


def _least(F: np.ndarray, total: np.ndarray) -> int:
    """Index of the least ``total``; ties to the smaller f1, then f2, ..., then the index."""
    keys = [np.arange(len(F))] + [F[:, j] for j in range(F.shape[1] - 1, -1, -1)] + [total]
    return int(np.lexsort(keys)[0])


def hypervolume_2d(F: np.ndarray, ref: np.ndarray) -> float:
    """Area dominated by the points F (k, 2) and bounded by ref (2,), both minimised."""
    F = np.asarray(F, dtype=float)
    F = F[np.all(F < ref, axis=1)]
    if len(F) == 0:
        return 0.0
    F = F[np.lexsort((F[:, 1], F[:, 0]))]
    best = np.minimum.accumulate(F[:, 1])  # non-dominated staircase, sorted by f1
    keep = np.concatenate([[True], best[1:] < best[:-1]])
    f1, f2 = F[keep, 0], best[keep]
    widths = np.diff(np.append(f1, ref[0]))
    return float(np.sum(widths * (ref[1] - f2)))


def hypervolume_progress(step: StepRecord) -> tuple[np.ndarray, np.ndarray]:
    """(n_eval, HV(front so far) / HV(final front)) per iteration of a step, with the step's
    reference point; empty when the step has no history or its final front no volume."""
    ref = np.asarray(step.reference_point, dtype=float)
    if not step.history or not step.hypervolume > 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    n_eval = np.array([n for n, _ in step.history], dtype=np.int64)
    hv = np.array([hypervolume_2d(np.asarray(F, dtype=float).reshape(-1, 2), ref)
                   for _, F in step.history])
    return n_eval, hv / step.hypervolume
