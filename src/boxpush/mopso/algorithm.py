"""Coello, Pulido & Lechuga (2004) grid-based MOPSO as a vectorised, seeded pymoo algorithm.

One generation, as in the paper: every particle takes a leader from the repository by
roulette over its occupied hypercubes, moves (velocity, then the bounds), may mutate, and is
evaluated; the repository takes in the non-dominated newcomers and is truncated in its most
crowded hypercubes; each personal best is replaced when the new position dominates it.
The arithmetic is the kernels' (boxpush.mopso.kernels); this class holds the swarm's state
and speaks pymoo's ask-and-tell protocol.
"""

from __future__ import annotations

import inspect
import numbers
from typing import Any, ClassVar

import numpy as np
from pymoo.core.algorithm import Algorithm
from pymoo.core.evaluator import Evaluator
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.util.display.multi import MultiObjectiveOutput

from ..errors import ArgumentError, Typed
from . import compiled, compiled_swarm, draws
from . import pymoo_private as private
from .budget import max_iter_from_termination
from .kernels import (
    coello_velocity,
    mutation_probability,
    polynomial_mutation,
    repair_bounds,
    smpso_velocity,
    update_repository,
)
from .lazy import REPOSITORY, LazyPymooState, Rows


class MOPSO(LazyPymooState, Algorithm):
    """Multi-objective PSO of Coello, Pulido & Lechuga (2004) with an adaptive hypercube grid.

    Faithful defaults follow the paper: ``w=0.4``, ``R1, R2 ~ U[0, 1]`` per dimension, leaders
    by roulette over occupied hypercubes (fitness ``grid_fitness_x / count``), Coello's
    mutation with rate ``(1 - it / max_it) ** (5 / mutation_rate)``, a repository of
    non-dominated particles truncated in the most crowded hypercubes, and Deb's constraint
    rules in every comparison. ``algorithm.opt`` (a pymoo Population, read like any pymoo
    algorithm's front) is the repository after every generation; ``res.X`` / ``res.F`` are
    the final one.

    Args:
        pop_size: Number of particles.
        archive_size: Maximum repository size.
        n_div: Grid divisions per objective.
        w: Inertia weight.
        mutation_rate: Coello's mutation rate; decay exponent is ``5 / mutation_rate``.
        boundary: "bound" puts an out-of-bounds variable on the bound and reverses that
            velocity component (Coello 2004); "random" re-draws it uniformly in the bounds
            and zeroes that velocity component.
        boundary_velocity: Factor on the velocity component of a variable put on its bound
            (``boundary="bound"``); -1 reverses it as in the paper, e.g. -0.001 nearly stops it.
        max_iter: Generations assumed for the mutation schedule when the termination gives
            neither ``n_gen`` nor ``n_eval`` (e.g. time-based).
        grid_fitness_x: Numerator x of the hypercube fitness x / count.
        velocity: "coello" (paper) or "smpso" (constriction of Nebro et al. 2009, with r1, r2
            ~ U[0, 1] and c1, c2 ~ U[1.5, 2.5] per particle and a velocity limit of
            ``velocity_limit`` * range).
        velocity_limit: Per-dimension |V| limit as a fraction of (xu - xl); None means no
            limit for "coello" and 0.5 for "smpso".
        mutation: "coello" (paper), "polynomial" (Deb's polynomial mutation, probability
            ``pm_prob`` per variable, default 1 / n_var, applied to a particle with the
            probability ``pm_fraction``) or "none".
        mutation_exponent: Overrides Coello's decay exponent ``5 / mutation_rate``.
        pm_eta: Distribution index of the polynomial mutation.
        pm_prob: Per-variable probability of the polynomial mutation (None -> 1 / n_var).
        pm_fraction: Fraction of particles the polynomial mutation is applied to.
        reevaluate: Noise handling, off (0) by default. ``MOPSO(..., reevaluate=r)`` with
            r > 0 builds the dynamic MOPSO (boxpush.mopso.dynamic.DynamicMOPSO, which
            re-evaluates up to r repository members every generation and keeps their
            means); with 0 the algorithm is exactly the plain MOPSO.
        evaluator: pymoo's Evaluator; by default the ArrayEvaluator, the fast path on
            pymoo's private Individual layout (boxpush.mopso.pymoo_private). Any other
            evaluator uses only pymoo's public interface and gives identical results.
        density: keyword only, opt-in, not the paper's. "grid" (default): Coello's adaptive
            hypercube grid for the leader roulette and the repository's truncation.
            "crowding": the crowding-distance archive of SMPSO (Nebro et al. 2009, after
            Raquel & Naval 2005 and NSGA-II): an overfull repository loses its most crowded
            member (smallest crowding distance, recomputed after each removal, ties at
            random) until it fits, and each particle's leader is the less crowded of two
            members drawn at random (binary tournament); for three and more objectives,
            where a grid of n_div ** m cells holds one member per cell. Not a config key:
            every run config and its hash stay the paper's.

    A bad argument raises ``boxpush.errors.ArgumentError`` naming the parameter (``name``).
    """

    # the subclass MOPSO(reevaluate > 0) builds: DynamicMOPSO registers itself when it is
    # defined (boxpush.mopso imports it), so that this module need not import it
    _reevaluating: ClassVar[type[MOPSO] | None] = None

    def __init_subclass__(cls, reevaluating: bool = False, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if reevaluating:
            MOPSO._reevaluating = cls

    def __new__(cls, *args: Any, **kwargs: Any) -> MOPSO:
        # Run configs and conf/algorithm/mopso_dynamic.yaml name `_target_: boxpush.mopso.MOPSO`
        # with `reevaluate: 20`: so MOPSO(..., reevaluate > 0) returns the dynamic subclass,
        # and Python runs that subclass's __init__ with the same arguments. A reevaluate that
        # is not a positive integer builds the plain class, whose __init__ checks it.
        if cls is MOPSO and _reevaluates(args, kwargs):
            assert MOPSO._reevaluating is not None, "boxpush.mopso registers DynamicMOPSO"
            cls = MOPSO._reevaluating
        return super().__new__(cls)

    def __init__(
        self,
        pop_size: int = 100,
        archive_size: int = 100,
        n_div: int = 30,
        w: float = 0.4,
        mutation_rate: float = 0.5,
        boundary: str = "bound",
        boundary_velocity: float = -1.0,
        max_iter: int = 100,
        grid_fitness_x: float = 10.0,
        velocity: str = "coello",
        velocity_limit: float | None = None,
        mutation: str = "coello",
        mutation_exponent: float | None = None,
        pm_eta: float = 20.0,
        pm_prob: float | None = None,
        pm_fraction: float = 0.15,
        reevaluate: int = 0,
        output=None,
        evaluator: Evaluator | None = None,
        *,
        density: str = "grid",
        **kwargs,
    ) -> None:
        super().__init__(
            output=MultiObjectiveOutput() if output is None else output,
            evaluator=private.default_evaluator() if evaluator is None else evaluator,
            **kwargs,
        )
        for name, value, allowed in (
            ("boundary", boundary, ("bound", "random")),
            ("velocity", velocity, ("coello", "smpso")),
            ("mutation", mutation, ("coello", "polynomial", "none")),
            ("density", density, ("grid", "crowding")),
        ):
            if value not in allowed:
                shown = Typed(value) if isinstance(value, str) else value  # echo as typed
                raise ArgumentError(name, shown, f"must be one of {', '.join(allowed)}")
        for name, value in (
            ("pop_size", pop_size),
            ("archive_size", archive_size),
            ("n_div", n_div),
            ("mutation_rate", mutation_rate),
            ("max_iter", max_iter),
        ):
            if isinstance(value, bool) or not isinstance(value, numbers.Real) or not value > 0:
                raise ArgumentError(name, value, "must be > 0")
        if isinstance(reevaluate, bool) or not isinstance(reevaluate, numbers.Integral) \
                or not 0 <= reevaluate <= archive_size:
            raise ArgumentError("reevaluate", reevaluate,
                                f"must be an integer in [0, archive_size={int(archive_size)}]")
        self.pop_size = int(pop_size)
        self.archive_size = int(archive_size)
        self.n_div = int(n_div)
        self.w = float(w)
        self.mutation_rate = float(mutation_rate)
        self.boundary = boundary
        self.boundary_velocity = float(boundary_velocity)
        self.max_iter = int(max_iter)
        self.grid_fitness_x = float(grid_fitness_x)
        self.velocity = velocity
        self.velocity_limit = velocity_limit
        self.mutation = mutation
        self.mutation_exponent = mutation_exponent
        self.pm_eta = float(pm_eta)
        self.pm_prob = pm_prob
        self.pm_fraction = float(pm_fraction)
        self.reevaluate = int(reevaluate)
        self.density = density
        self.rep_crowding: np.ndarray | None = None  # (k,) density="crowding": distances
        # swarm state, all plain arrays (n = pop_size, d = n_var, m = n_obj)
        self.X: np.ndarray | None = None  # (n, d) positions
        self.V: np.ndarray | None = None  # (n, d) velocities
        self.pbest_X: np.ndarray | None = None  # (n, d)
        self.pbest_F: np.ndarray | None = None  # (n, m)
        self.pbest_CV: np.ndarray | None = None  # (n,)
        # the leader repository (not `self.archive`, which pymoo's base class owns): the
        # arrays below; its pymoo Individuals (``repository``, ``opt``) built when read
        self._rep_src: np.ndarray | None = None  # (k,) int: each member's source (its batch)
        self._rep_row: np.ndarray | None = None  # (k,) int: its row in that source
        self._sources: dict[int, Any] = {}  # key -> a batch (.individuals(rows))
        self._rep_pop: Population | None = None
        self.repository = None
        self.rep_X: np.ndarray | None = None  # (k, d)
        self.rep_F: np.ndarray | None = None  # (k, m)
        self.rep_CV: np.ndarray | None = None  # (k,)
        self.rep_cell: np.ndarray | None = None  # (k,) hypercube ids
        self.n_max_iter: int = self.max_iter
        self._proposed: Population | None = None
        self._proposed_X: np.ndarray | None = None
        # pymoo's pop and off, on the array loop held as batches until someone reads them
        self._lazy: dict[str, private.EvaluatedBatch] = {}
        # ArrayEvaluator: the fast path (private Individual layout, pinned pymoo range);
        # any other evaluator: pymoo's public Population interface only
        self._fast = isinstance(self.evaluator, private.ArrayEvaluator)

    # ------------------------------------------------------------------ the array loop

    def next(self) -> None:
        """One generation: pymoo's ``Algorithm.next`` (infill, evaluate, advance) on arrays.

        With the ArrayEvaluator (the default) the swarm is proposed, evaluated (one
        ``problem.evaluate`` on the stacked positions, counted in ``n_eval``) and told as
        arrays, and pymoo Individuals are built only for the particles that enter the
        repository (``opt``) or when ``pop`` / ``off`` are read. The steps, the random
        draws and the hooks (optimum, termination, display, history, callback, finalize,
        archive) are pymoo's, in pymoo's order; any other evaluator runs pymoo's own loop.
        """
        if not self._fast:
            return super().next()
        first = not self.is_initialized
        if first:
            self._initialize()
            X = self._first_positions()
        else:
            X = self._next_positions()
        batch = self.evaluator.evaluate_batch(self.problem, X, self.n_iter, self._constrained,
                                              algorithm=self)
        self.off = batch
        if first:
            self.n_iter = 1
            self.pop = batch
            self._tell_first(batch.X, batch.F, batch.CV, batch.G, batch.H, batch)
            self.is_initialized = True
            self._post_advance()
        else:
            val = self._tell(batch.X, batch.F, batch.CV, batch.G, batch.H, batch)
            if val is None or val:
                self._post_advance()
        if self.termination.has_terminated():
            self.finalize()
        if self.archive is not None:
            self.archive = self.archive.add(batch.population())
        return None

    # ------------------------------------------------------------------ pymoo hooks

    def _setup(self, problem: Problem, **kwargs) -> None:
        if problem.xl is None or problem.xu is None:
            raise ValueError("MOPSO needs a problem with finite bounds xl, xu")
        self.xl = np.asarray(problem.xl, dtype=float) * np.ones(problem.n_var)
        self.xu = np.asarray(problem.xu, dtype=float) * np.ones(problem.n_var)
        self._constrained = problem.n_ieq_constr + problem.n_eq_constr > 0
        derived = self._generations()
        self.n_max_iter = self.max_iter if derived is None else derived
        self._exponent = (
            5.0 / self.mutation_rate if self.mutation_exponent is None else self.mutation_exponent
        )
        limit = self.velocity_limit
        if limit is None and self.velocity == "smpso":
            limit = 0.5
        self._vmax = None if limit is None else limit * (self.xu - self.xl)
        # the grid's repository update and pbest rule in one compiled go (_tell)
        self._compiled_tell = (self.density == "grid"
                               and compiled.cells_fit(problem.n_obj, self.n_div))

    def _generations(self) -> int | None:
        """Generations the termination allows (None: it names no limit): the mutation
        schedule's max_it."""
        return max_iter_from_termination(self.termination, self.pop_size)

    def _first_positions(self) -> np.ndarray:
        """The first swarm (n, d), uniform in the bounds; zero velocities."""
        rng = self.random_state
        n, d = self.pop_size, self.problem.n_var
        X = self.xl + rng.random((n, d)) * (self.xu - self.xl)
        self.V = np.zeros((n, d))
        return X

    def _initialize_infill(self) -> Population:
        return self._propose(self._first_positions())

    def _initialize_advance(self, infills: Population | None = None, **kwargs) -> None:
        X, F, CV = self._arrays(infills)
        G, H = self._constraint_arrays(infills)
        self._tell_first(X, F, CV, G, H, Rows(infills))

    def _tell_first(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray, G: np.ndarray,
                    H: np.ndarray, source: Any) -> None:
        """The first evaluated swarm X (n, d), F (n, m), CV (n,), G (n, p), H (n, q);
        ``source.individuals(rows)`` gives the pymoo Individuals of rows."""
        self._start(X, F, CV)
        self._update_repository(source, X, F, CV)

    def _start(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray) -> None:
        """The first swarm (n, d), (n, m), (n,) is its own personal best; no repository yet."""
        self.X = X
        self.pbest_X, self.pbest_F, self.pbest_CV = X.copy(), F.copy(), CV.copy()
        self.repository = Population.empty()
        self.rep_X = np.empty((0, X.shape[1]))
        self.rep_F = np.empty((0, F.shape[1]))
        self.rep_CV = np.empty(0)

    def _next_positions(self) -> np.ndarray:
        """The next batch to evaluate (n, d): the moved swarm."""
        return self._move()

    def _infill(self) -> Population:
        return self._propose(self._next_positions())

    def _move(self) -> np.ndarray:
        """The swarm's next positions (n, d); updates the velocities."""
        rng = self.random_state
        n = len(self.X)
        if self.velocity == "coello" and self.boundary == "bound" and self.density == "grid":
            return self._move_compiled(rng)
        lead = self._leaders(n, rng)
        leader = self.rep_X[lead]
        velocity = coello_velocity if self.velocity == "coello" else smpso_velocity
        V = velocity(self.V, self.X, self.pbest_X, leader, self.w, rng)
        if self._vmax is not None:
            V = np.clip(V, -self._vmax, self._vmax)
        X, V = repair_bounds(self.X + V, V, self.xl, self.xu, self.boundary,
                             self.boundary_velocity, rng)
        X = self._mutate(X, rng)
        self.V = V
        return X

    def _leaders(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Each particle's leader (n,) repository rows: the grid's roulette, or the
        crowding-distance tournament."""
        if self.density == "crowding":
            return compiled_swarm.crowding_tournament(self.rep_crowding, n, rng)
        return compiled_swarm.select_leaders(self.rep_cell, n, rng, self.grid_fitness_x)

    def _move_compiled(self, rng: np.random.Generator) -> np.ndarray:
        """_move for Coello's velocity and the "bound" repair in one compiled call that makes
        its own draws (boxpush.mopso.draws), numpy's in the same order: select_leaders',
        coello_velocity's, then the mutation's."""
        coello = self.mutation == "coello"
        p = mutation_probability(self.n_iter, self.n_max_iter, self._exponent) if coello else 0.0
        limit = self._vmax is not None
        X, self.V = compiled_swarm.fly(
            draws.bits(rng), self.rep_cell, self.grid_fitness_x, self.X, self.V, self.pbest_X,
            self.rep_X, self.w, self._vmax if limit else self.xl, limit, self.xl, self.xu,
            self.boundary_velocity, p, coello)
        return X if coello else self._mutate(X, rng)

    def _advance(self, infills: Population | None = None, **kwargs) -> None:
        X, F, CV = self._arrays(infills)
        G, H = self._constraint_arrays(infills)
        return self._tell(X, F, CV, G, H, Rows(infills))

    def _tell(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray, G: np.ndarray,
              H: np.ndarray, source: Any) -> None:
        """An evaluated batch (as in ``_tell_first``) after the first."""
        self.X = X
        if not self._compiled_tell:
            self._update_repository(source, X, F, CV)
            self._update_pbest(X, F, CV)
            return
        # _update_repository, then _update_pbest, compiled in one go (the same draws)
        b = self._register(source)
        (self.rep_X, self.rep_F, self.rep_CV, self._rep_src, self._rep_row, self.rep_cell,
         _) = compiled.tell(self.rep_X, self.rep_F, self.rep_CV, self._rep_src, self._rep_row,
                            b, X, F, CV, self.pbest_X, self.pbest_F, self.pbest_CV,
                            self.archive_size, self.n_div, self.random_state)
        self._rep_pop = None

    def _update_pbest(self, X: np.ndarray, F: np.ndarray, CV: np.ndarray) -> None:
        compiled.update_pbest(X, F, CV, self.pbest_X, self.pbest_F, self.pbest_CV,
                              self.random_state)

    def _set_optimum(self) -> None:
        # the repository is the result; it is already non-dominated under Deb's rules
        self.opt = REPOSITORY

    # ------------------------------------------------------------------ helpers

    def _constraint_arrays(self, pop: Population) -> tuple[np.ndarray, np.ndarray]:
        """G (n, p) and H (n, q) of an evaluated population; (n, 0) when unconstrained."""
        n = len(pop)
        if not self._constrained:
            return np.zeros((n, 0)), np.zeros((n, 0))
        if self._fast:
            G = np.array([ind.G for ind in pop], dtype=float).reshape(n, -1)
            H = np.array([ind.H for ind in pop], dtype=float).reshape(n, -1)
        else:
            G = np.asarray(pop.get("G"), dtype=float).reshape(n, -1)
            H = np.asarray(pop.get("H"), dtype=float).reshape(n, -1)
        return G, H

    def _arrays(self, pop: Population) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """X (n, d), F (n, m) and CV (n,) of an evaluated population."""
        # X is reused when `pop` is the batch this swarm proposed
        own = pop is self._proposed
        if not self._fast:  # pymoo's public interface only
            X = self._proposed_X if own else pop.get("X").astype(float)
            F = pop.get("F").astype(float)
            CV = (pop.get("CV").astype(float).reshape(len(pop), -1)[:, 0] if self._constrained
                  else np.zeros(len(pop)))
            return X, F, CV
        # reading the properties directly is ~3x faster than Population.get
        X = self._proposed_X if own else np.array([ind.X for ind in pop], dtype=float)
        F = np.array([ind.F for ind in pop], dtype=float)
        if not self._constrained:  # skip pymoo's lazy per-individual CV: zero by definition
            CV = np.zeros(len(pop))
        elif own and private.PLAIN_CV_EPS and not any("CV" in ind.evaluated for ind in pop):
            # our own individuals share pymoo's default config and the problem gave no CV:
            # compute pymoo's total violation on the stacked G, H instead of once per
            # individual, and store it (CV setter) so that readers of `opt` need not
            CV = private.pymoo_violation(*self._constraint_arrays(pop))
            for ind, cv in zip(pop, CV[:, None], strict=True):
                ind.CV = cv
        else:
            CV = np.array([ind.CV[0] for ind in pop], dtype=float)
        return X, F, CV

    def _propose(self, X: np.ndarray) -> Population:
        pop = private.new_population(X) if self._fast else Population.new("X", X)
        self._proposed, self._proposed_X = pop, X
        return self._proposed

    def _update_repository(self, source: Any, X: np.ndarray, F: np.ndarray,
                           CV: np.ndarray) -> np.ndarray:
        """Merge the evaluated batch (n, d), (n, m), (n,) into the repository; returns the
        rows of [repository; batch] kept (the kernel update_repository's ``keep``).
        ``source.individuals(rows)`` gives the batch's pymoo Individuals: only the rows
        that enter are asked for."""
        if self.density == "crowding":
            keep, crowding = compiled_swarm.update_crowding_archive(
                self.rep_F, self.rep_CV, F, CV, self.archive_size, self.random_state)
            cell = np.zeros(len(keep), dtype=np.int64)  # no grid
        else:
            update = (compiled.update_repository if compiled.cells_fit(F.shape[1], self.n_div)
                      else update_repository)  # numpy numbers the occupied cells otherwise
            keep, cell = update(
                self.rep_F, self.rep_CV, F, CV, self.archive_size, self.n_div,
                self.random_state)
            crowding = None
        b = self._register(source)
        self.rep_X, self.rep_F, self.rep_CV, self._rep_src, self._rep_row = compiled.gather(
            keep, self.rep_X, X, self.rep_F, F, self.rep_CV, CV, self._rep_src, self._rep_row, b)
        self._rep_pop = None
        self.rep_cell = cell
        self.rep_crowding = crowding
        return keep

    def _mutate(self, X: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        if self.mutation == "coello":
            p = mutation_probability(self.n_iter, self.n_max_iter, self._exponent)
            return compiled_swarm.coello_mutation(X, self.xl, self.xu, p, rng)
        if self.mutation == "polynomial":
            prob = 1.0 / X.shape[1] if self.pm_prob is None else self.pm_prob
            return polynomial_mutation(
                X, self.xl, self.xu, prob, self.pm_eta, rng, fraction=self.pm_fraction
            )
        return X


# inspect.signature(MOPSO) (what experiments.config.algorithms reads to check a config's keys)
# would otherwise be __new__'s (*args, **kwargs): it is __init__'s
MOPSO.__signature__ = inspect.Signature(list(inspect.signature(MOPSO.__init__).parameters
                                             .values())[1:])
_REEVALUATE_AT = list(MOPSO.__signature__.parameters).index("reevaluate")


def _reevaluates(args: tuple[Any, ...], kwargs: dict[str, Any]) -> bool:
    """Whether MOPSO's arguments ask for re-evaluations (reevaluate a positive integer)."""
    if "reevaluate" in kwargs:
        value = kwargs["reevaluate"]
    else:
        value = args[_REEVALUATE_AT] if len(args) > _REEVALUATE_AT else 0
    return (isinstance(value, numbers.Integral) and not isinstance(value, bool)
            and value > 0)
