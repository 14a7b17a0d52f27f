"""MOPSO's pymoo-facing state, built when read: ``opt``, ``repository``, ``pop``, ``off`` and
the result's arrays.

MOPSO keeps its swarm and repository as arrays (boxpush.mopso.algorithm); pymoo's interface
wants Populations of Individuals. This mixin holds each repository member as (source, row):
a source is an evaluated batch (pymoo_private.EvaluatedBatch, which builds its Individuals
once, on demand) or Rows of existing Individuals; ``opt`` / ``repository`` are built from
them when read and cached until the repository changes.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from pymoo.core.algorithm import Algorithm
from pymoo.core.population import Population
from pymoo.core.result import Result

from . import pymoo_private as private


class LazyPymooState:
    """The Populations pymoo reads from an algorithm, built from MOPSO's arrays when read.

    Expects the algorithm's ``_rep_src``, ``_rep_row`` (int (k,)), ``_sources`` (dict),
    ``_rep_pop``, ``rep_X``, ``rep_F``, ``rep_CV`` and ``_fast`` (MOPSO.__init__ sets them).
    """

    # pymoo's Algorithm keeps the evaluated batches as ``pop`` (the first) and ``off`` (the
    # latest); the array loop stores the batches and builds their Populations when read
    def _lazy_population(self, name: str) -> Population | None:
        batch = self.__dict__.get("_lazy", {}).pop(name, None)
        if batch is not None:
            self.__dict__["_" + name] = batch.population()
        return self.__dict__.get("_" + name)

    def _set_population(self, name: str, value: Any) -> None:
        lazy = self.__dict__.setdefault("_lazy", {})
        if isinstance(value, private.EvaluatedBatch):
            lazy[name] = value
            self.__dict__["_" + name] = None
        else:
            lazy.pop(name, None)
            self.__dict__["_" + name] = value

    # ``repository`` (and ``opt``, which is the repository) as a pymoo Population: its
    # members' Individuals are built when it is read, each once, from its batch's arrays
    @property
    def repository(self) -> Population | None:
        if self._rep_pop is None and self._rep_src is not None:
            inds = np.empty(len(self._rep_src), dtype=object)
            for b in np.unique(self._rep_src).tolist():
                at = np.flatnonzero(self._rep_src == b)
                inds[at] = self._sources[b].individuals(self._rep_row[at])
            self._rep_pop = inds.view(Population)
        return self._rep_pop

    @repository.setter
    def repository(self, value: Population | None) -> None:
        if value is None:
            self._rep_src = self._rep_row = None
        else:
            b = self._register(Rows(value))
            self._rep_src = np.full(len(value), b, dtype=np.int64)
            self._rep_row = np.arange(len(value), dtype=np.int64)
        self._rep_pop = value

    def _subset_repository(self, rows: np.ndarray) -> None:
        """Keep the repository's members rows (int (j,)), in that order (its Individuals'
        bookkeeping; the rep_* arrays are the caller's)."""
        self._rep_src = self._rep_src[rows]
        self._rep_row = self._rep_row[rows]
        self._rep_pop = None

    def _member_sources(self, idx: np.ndarray) -> list[tuple[Any, int]]:
        """(source, row) of each repository member idx (r,): where its Individual is built."""
        return [(self._sources[b], r) for b, r in zip(self._rep_src[idx].tolist(),
                                                      self._rep_row[idx].tolist(), strict=True)]

    def _replace_members(self, idx: np.ndarray, source: Any) -> None:
        """Members idx (r,) are rows 0..r-1 of the given source from now on."""
        b = self._register(source)
        self._rep_src, self._rep_row = self._rep_src.copy(), self._rep_row.copy()
        self._rep_src[idx] = b
        self._rep_row[idx] = np.arange(len(idx))
        self._rep_pop = None

    def _register(self, source: Any) -> int:
        """The key of a new source of Individuals in ``_sources``; sources no member comes
        from any more are dropped."""
        b = self.__dict__.get("_next_source", 0)
        self._next_source = b + 1
        if len(self._sources) >= self.__dict__.get("_prune_at", 64):
            used = set() if self._rep_src is None else set(np.unique(self._rep_src).tolist())
            self._sources = {k: v for k, v in self._sources.items() if k in used}
            self._prune_at = max(64, 2 * len(self._sources))  # pruned again when it doubles
        self._sources[b] = source
        return b

    @property
    def opt(self) -> Population | None:
        value = self.__dict__.get("_opt")
        return self.repository if value is REPOSITORY else value

    @opt.setter
    def opt(self, value: Any) -> None:
        self.__dict__["_opt"] = value

    def result(self) -> Result:
        """pymoo's ``Algorithm.result``, with opt's X, F, CV, G and H read from the
        repository's arrays instead of each Individual (the same arrays; pymoo's own when
        opt is not the repository, or holds no feasible member)."""
        if (not self._fast or self.__dict__.get("_opt") is not REPOSITORY
                or self.rep_F is None or not len(self.rep_F) or self.problem.n_obj == 1
                or not np.any(self.rep_CV <= private.CV_EPS)):
            return super().result()
        res = _Result()
        res.start_time = self.start_time
        res.end_time = time.time()
        res.exec_time = res.end_time - res.start_time
        res.pop_of(self)  # read when read: the first swarm's Individuals
        res.archive = self.archive
        res.data = self.data
        res.opt = self.opt
        res.X, res.F = self.rep_X.copy(), self.rep_F.copy()
        res.CV = self.rep_CV[:, None].copy()
        res.G, res.H = self._stack_repository("G"), self._stack_repository("H")
        res.problem = self.problem
        res.history = self.history
        return res

    def _stack_repository(self, key: str) -> np.ndarray:
        """np.array([ind.<key> for ind in repository]) for key G or H, from its sources."""
        parts = []
        for b in np.unique(self._rep_src).tolist():
            at = np.flatnonzero(self._rep_src == b)
            parts.append((at, self._sources[b].stack(key, self._rep_row[at])))
        shape, dtype = parts[0][1].shape[1:], parts[0][1].dtype
        out = np.empty((len(self._rep_src), *shape), dtype=dtype)
        for at, values in parts:
            out[at] = values
        return out

    def feasible_front(self) -> np.ndarray:
        """F (j, m) of the feasible members of ``opt`` (CV <= 0, pymoo's ``feas``), in
        ``opt``'s order, without building Individuals: what the planner's front history
        reads every generation. A fresh array."""
        if self.rep_F is None:
            return np.zeros((0, self.problem.n_obj if self.problem is not None else 2))
        return self.rep_F[self.rep_CV <= 0.0]

    pop = property(lambda self: self._lazy_population("pop"),
                   lambda self, value: self._set_population("pop", value))
    off = property(lambda self: self._lazy_population("off"),
                   lambda self, value: self._set_population("off", value))


REPOSITORY = object()  # MOPSO.opt's value when it is the repository (built when read)


class _Result(Result):
    """pymoo's Result whose ``pop`` (the algorithm's, pymoo's first swarm) is read when read."""

    @property
    def pop(self) -> Population | None:
        algorithm = self.__dict__.pop("_pop_of", None)
        if algorithm is not None:
            self.__dict__["_pop"] = algorithm.pop
        return self.__dict__.get("_pop")

    @pop.setter
    def pop(self, value: Population | None) -> None:
        self.__dict__.pop("_pop_of", None)
        self.__dict__["_pop"] = value

    def pop_of(self, algorithm: Algorithm) -> None:
        self.__dict__.pop("_pop", None)
        self.__dict__["_pop_of"] = algorithm


class Rows:
    """Individuals by row (a Population, or a list of them): a source like the batches."""

    def __init__(self, individuals: Any) -> None:
        if isinstance(individuals, np.ndarray):  # a Population
            self._inds = np.asarray(individuals, dtype=object).view(np.ndarray)
        else:
            self._inds = np.empty(len(individuals), dtype=object)
            for i, ind in enumerate(individuals):
                self._inds[i] = ind

    def individuals(self, rows: np.ndarray) -> np.ndarray:
        return self._inds[rows]

    def stack(self, key: str, rows: np.ndarray) -> np.ndarray:
        return np.array([getattr(ind, key) for ind in self._inds[rows]])


