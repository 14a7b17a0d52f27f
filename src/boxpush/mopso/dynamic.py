"""The dynamic MOPSO: the paper's MOPSO that re-evaluates its repository under noise.

``MOPSO(..., reevaluate=r)`` with r > 0 builds this class (``_target_: boxpush.mopso.MOPSO``
with ``reevaluate: 20`` in conf/algorithm/mopso_dynamic.yaml; see MOPSO.__new__). Each
generation re-evaluates up to r repository members (those with the fewest samples first,
ties at random), keeps per member the running mean of all its samples of F, G and H (the
violation is recomputed from the mean G and H), and re-applies non-dominance and the grid
to the means. The re-evaluations are evaluated in the same batch as the swarm, through the
evaluator, so they count in ``n_eval`` and a ("n_eval", N) termination is never exceeded: a
generation re-evaluates fewer when the budget is short, and once less than a swarm is left
the rest goes to re-evaluations only. ``opt`` holds the means (the member's
``data["samples"]`` tells how many).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pymoo.core.individual import Individual

from ..errors import ArgumentError
from . import compiled, compiled_swarm
from . import pymoo_private as private
from .algorithm import MOPSO
from .budget import max_evals_from_termination, swarm_generations
from .kernels import grid_cells, nondominated_mask, reevaluation_choice, running_mean


class DynamicMOPSO(MOPSO, reevaluating=True):
    """MOPSO with re-evaluations and running means (module doc); the arguments are MOPSO's,
    with ``reevaluate`` >= 1."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if self.reevaluate < 1:
            raise ArgumentError("reevaluate", self.reevaluate,
                                f"must be an integer in [1, archive_size={self.archive_size}]"
                                " (0 is the plain MOPSO)")
        # running means of G (k, p) and H (k, q) and the samples (k,) behind each member
        self.rep_G: np.ndarray | None = None
        self.rep_H: np.ndarray | None = None
        self.rep_samples: np.ndarray | None = None
        self._budget: int | None = None  # the termination's evaluation budget, if any
        self._batch: tuple[int, np.ndarray] | None = None  # (swarm rows, re-evaluated rows)

    def _generations(self) -> int | None:
        # the swarm moves only in the generations whose budget leaves room for it
        derived = super()._generations()
        self._budget = max_evals_from_termination(self.termination)
        if self._budget is not None:
            moves = swarm_generations(self._budget, self.pop_size, self.reevaluate)
            derived = moves if derived is None else min(derived, moves)
        return derived

    def _tell_first(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray, G: np.ndarray,
                    H: np.ndarray, source: Any) -> None:
        self._start(X, F, CV)
        self.rep_G, self.rep_H = G[:0], H[:0]
        self.rep_samples = np.zeros(0, dtype=np.int64)
        self._admit(source, X, F, CV, G, H)

    def _next_positions(self) -> np.ndarray:
        """One batch: the moved swarm (if a whole swarm fits the budget) + re-evaluations."""
        n = self.pop_size
        left = None if self._budget is None else self._budget - self.evaluator.n_eval
        move = left is None or left >= n
        room = self.reevaluate if left is None else left - (n if move else 0)
        idx = reevaluation_choice(self.rep_samples, min(self.reevaluate, room),
                                  self.random_state)
        if not move and len(idx) == 0:  # cannot happen with left > 0; move rather than stall
            move = True
        X = self._move() if move else np.empty((0, self.problem.n_var))
        self._batch = (len(X), idx)
        return np.concatenate([X, self.rep_X[idx]])

    def _tell(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray, G: np.ndarray,
              H: np.ndarray, source: Any) -> None:
        s, idx = self._batch
        if len(idx):
            self._average(idx, F[s:], G[s:], H[s:])
        if s:  # the swarm's rows come first: row i of [:s] is row i of the batch
            self.X = X[:s]
            self._admit(source, X[:s], F[:s], CV[:s], G[:s], H[:s])
            self._update_pbest(X[:s], F[:s], CV[:s])

    def _admit(self, source: Any, X: np.ndarray, F: np.ndarray, CV: np.ndarray,
               G: np.ndarray, H: np.ndarray) -> None:
        """The repository update, with G (n, p), H (n, q): a newcomer's mean is its one
        sample."""
        keep = self._update_repository(source, X, F, CV)
        self.rep_G = np.concatenate([self.rep_G, G])[keep]
        self.rep_H = np.concatenate([self.rep_H, H])[keep]
        self.rep_samples = np.concatenate(
            [self.rep_samples, np.ones(len(F), dtype=np.int64)])[keep]

    def _average(self, idx: np.ndarray, F: np.ndarray, G: np.ndarray, H: np.ndarray) -> None:
        """Fold new samples of members idx (r,) into their means; re-filter; rebuild the grid."""
        count = self.rep_samples[idx]
        self.rep_F[idx] = running_mean(self.rep_F[idx], count, F)
        self.rep_G[idx] = running_mean(self.rep_G[idx], count, G)
        self.rep_H[idx] = running_mean(self.rep_H[idx], count, H)
        self.rep_samples[idx] = count + 1
        self.rep_CV[idx] = self._violation(self.rep_G[idx], self.rep_H[idx])
        # fresh Individuals (an evaluated one never changes), built when opt is read
        self._replace_members(idx, Means(self.rep_X[idx], self.rep_F[idx], self.rep_G[idx],
                                         self.rep_H[idx], self.rep_CV[idx],
                                         self.rep_samples[idx], self._member_sources(idx)))
        if self.density == "grid" and compiled.cells_fit(self.rep_F.shape[1], self.n_div):
            keep, cell = compiled.nondominated_grid(self.rep_F, self.rep_CV, self.n_div)
        else:
            keep, cell = np.flatnonzero(nondominated_mask(self.rep_F, self.rep_CV)), None
        self._subset_repository(keep)
        for name in ("rep_X", "rep_F", "rep_CV", "rep_G", "rep_H", "rep_samples"):
            setattr(self, name, getattr(self, name)[keep])
        if self.density == "crowding":
            self.rep_crowding = compiled_swarm.crowding(self.rep_F)
        elif cell is not None:
            self.rep_cell = cell
        else:
            _, self.rep_cell, _, _ = grid_cells(self.rep_F, self.n_div)

    def _violation(self, G: np.ndarray, H: np.ndarray) -> np.ndarray:
        """Total violation (k,) of mean constraint values G (k, p), H (k, q), as pymoo's."""
        if not self._constrained:
            return np.zeros(len(G))
        return private.pymoo_violation(G, H)


class Means:
    """Re-evaluated repository members as a source of Individuals (boxpush.mopso.lazy): their
    running means X (r, d), F (r, m), G (r, p), H (r, q), CV (r,) and sample counts (r,).

    Member i's Individual is built when first read, as a fresh pymoo Individual with those
    values, its ``evaluated`` (plus "CV") and ``data`` those of the Individual it replaces
    (``olds[i]``: that one's (source, row)), and ``data["samples"]`` its count.
    """

    def __init__(self, X: np.ndarray, F: np.ndarray, G: np.ndarray, H: np.ndarray,
                 CV: np.ndarray, samples: np.ndarray, olds: list[tuple[Any, int]]) -> None:
        self.X, self.F, self.G, self.H, self.CV, self.samples = X, F, G, H, CV, samples
        self._olds = olds
        self._inds = np.empty(len(X), dtype=object)

    def individuals(self, rows: np.ndarray) -> np.ndarray:
        inds = self._inds
        for i in np.asarray(rows).tolist():
            if inds[i] is None:
                source, row = self._olds[i]
                old = source.individuals(np.array([row]))[0]
                ind = Individual(X=self.X[i].copy(), F=self.F[i].copy(), G=self.G[i].copy(),
                                 H=self.H[i].copy())
                ind.CV = np.array([self.CV[i]])
                ind.evaluated = set(old.evaluated) | {"CV"}
                ind.data = {**old.data, "samples": int(self.samples[i])}
                inds[i] = ind
        return inds[rows]

    def stack(self, key: str, rows: np.ndarray) -> np.ndarray:
        return np.array([getattr(ind, key) for ind in self.individuals(rows)])
