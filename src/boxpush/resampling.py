"""Resampling the final front before the decision: a noise-handling scheme for any pymoo algorithm.

Under noisy evaluations an optimiser keeps the members that were lucky: their objective
values are biased low. Re-evaluating each member of the final front and averaging the
samples (with the first value) gives the decision an estimate whose noise shrinks as
1 / sqrt(samples). The evaluations come out of the same per-step budget: the optimiser
runs on ``budget - reserve``, and the reserve is spread evenly over the front.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pymoo.core.problem import Problem


@dataclass(frozen=True)
class Resampled:
    """The averaged objectives and how many evaluations the resampling used."""

    F: np.ndarray  # (k, n_obj) mean over the first value and the new samples
    G: np.ndarray  # (k, n_ieq) mean constraint values
    samples: int  # new evaluations per member
    evaluations: int  # new evaluations in all (<= reserve)


def resample_front(problem: Problem, X: np.ndarray, F: np.ndarray, reserve: int,
                   G: np.ndarray | None = None, samples: np.ndarray | None = None) -> Resampled:
    """Re-evaluate each of the k members X (k, n) ``reserve // k`` times and average.

    ``F`` (k, n_obj) and ``G`` are the values the optimiser already has for them; they
    count as ``samples`` (k,) samples each (default one; more when they are already means,
    e.g. the dynamic MOPSO's ``data["samples"]``). With ``reserve < k`` nothing is
    resampled. All members' samples are evaluated in one batch, so the problem sees one
    population.
    """
    X = np.atleast_2d(np.asarray(X, dtype=float))
    F = np.atleast_2d(np.asarray(F, dtype=float))
    k = len(X)
    G0 = np.zeros((k, 0)) if G is None else np.asarray(G, dtype=float).reshape(k, -1)
    r = int(reserve) // k if k else 0
    if r < 1:
        return Resampled(F=F.copy(), G=G0.copy(), samples=0, evaluations=0)
    c = np.ones((k, 1)) if samples is None else np.asarray(samples, dtype=float).reshape(k, 1)
    batch = np.repeat(X, r, axis=0)
    out = problem.evaluate(batch, return_as_dictionary=True)
    Fs = np.asarray(out["F"], dtype=float).reshape(k, r, -1)
    mean_F = (F * c + Fs.sum(axis=1)) / (c + r)
    if G0.shape[1] and out.get("G") is not None:
        Gs = np.asarray(out["G"], dtype=float).reshape(k, r, -1)
        mean_G = (G0 * c + Gs.sum(axis=1)) / (c + r)
    else:
        mean_G = G0.copy()
    return Resampled(F=mean_F, G=mean_G, samples=r, evaluations=r * k)
