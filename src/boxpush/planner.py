"""The step-by-step planner: optimise one step, choose a solution, move, until done."""

from __future__ import annotations

import copy
import logging
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from pymoo.core.algorithm import Algorithm
from pymoo.core.callback import Callback
from pymoo.optimize import minimize

from .arena import Arena
from .decision import choose, choose_fixed, fixed_scale, hypervolume_2d
from .distances import Distance, EuclideanDistance, make_distance
from .feasibility import check_grid_size, check_start_clearance
from .noise import NoiseParams, NoisyStepProblem, act, execute, noise_rng, perceive
from .params import ModelParams
from .problem import StepProblem
from .resampling import resample_front
from .settings import PlanSettings
from .trajectory import COMPONENT_NAMES, NoisyStep, StepRecord, Trajectory

AlgorithmFactory = Callable[[], Algorithm]

log = logging.getLogger(__name__)

__all__ = ["PlanSettings", "check_start_clearance", "plan", "step_seeds"]

PROGRESS_EVERY_S = 10.0  # a step that runs longer than this logs its evaluations so far


class _FrontHistory(Callback):
    """Keeps (evaluations so far, current feasible front F) after every iteration.

    Reads every algorithm through pymoo's public interface, ``algorithm.opt`` (the
    Population of the current optimum) and each member's ``F`` and ``feas``, except one that
    offers ``feasible_front()``: the F (k, m) of the feasible members of its ``opt``, in
    ``opt``'s order, as an array (boxpush.mopso.MOPSO, whose ``opt`` is built when read).
    """

    def __init__(self) -> None:
        super().__init__()
        self.fronts: list[tuple[int, np.ndarray]] = []
        # an evaluated Individual does not change, and most of the front survives from one
        # generation to the next: read each member once (reading ~100 properties per
        # generation cost ~20 % of a MOPSO step)
        self._seen: dict[Any, tuple[np.ndarray, bool]] = {}

    def notify(self, algorithm: Algorithm) -> None:
        front = getattr(algorithm, "feasible_front", None)
        if front is not None:  # MOPSO: its repository's arrays, the same rows as opt's
            F = front()
            self.fronts.append((int(algorithm.evaluator.n_eval),
                                F if len(F) else np.zeros((0, 2))))
            return
        opt = algorithm.opt
        seen = self._seen
        rows = []
        for ind in () if opt is None else opt:
            row = seen.get(ind)
            if row is None:
                row = seen[ind] = (np.asarray(ind.F, dtype=float), bool(ind.feas))
            if row[1]:
                rows.append(row[0])
        F = np.array(rows, dtype=float).reshape(len(rows), -1) if rows else np.zeros((0, 2))
        self.fronts.append((int(algorithm.evaluator.n_eval), F))


class _StepProgress(Callback):
    """Calls ``inner`` after every iteration and logs the evaluations of a long step."""

    def __init__(self, inner: Callback, step: int, budget: int,
                 every_s: float | None = None) -> None:
        super().__init__()
        self.inner, self.step, self.budget = inner, step, budget
        self.every_s = PROGRESS_EVERY_S if every_s is None else every_s
        self.t0 = self.last = time.monotonic()

    def notify(self, algorithm: Algorithm) -> None:
        self.inner.notify(algorithm)
        now = time.monotonic()
        if now - self.last >= self.every_s:
            self.last = now
            log.info("step %d: %d of %d evaluations after %.0f s", self.step,
                     int(algorithm.evaluator.n_eval), self.budget, now - self.t0)


def step_seeds(seed: int, n: int) -> np.ndarray:
    """Independent per-step optimiser seeds derived from the run seed."""
    return np.random.default_rng(seed).integers(0, 2**31 - 1, size=n)


def plan(arena: Arena, algorithm: Algorithm | AlgorithmFactory, seed: int,
         settings: PlanSettings | None = None, *, model: ModelParams | None = None,
         noise: NoiseParams | None = None, keep_history: bool = True,
         on_step: Callable[[StepRecord], Any] | None = None) -> Trajectory:
    """Plan a whole run from ``arena.start`` to ``arena.goal``.

    ``algorithm`` is a pymoo Algorithm (deep-copied fresh for every step) or a factory that
    returns one. ``settings`` (boxpush.settings.PlanSettings; None: the defaults) gives the
    step budget, the limits and the distance. Each step gets ``settings.evaluations``
    problem evaluations and its own seed drawn from ``seed``. The run ends ``reached`` when
    the centre is within ``model.epsilon_m`` of the goal, ``stuck`` when
    ``settings.stall_patience`` steps in a row bring the distance to goal (by the chosen
    metric) below the least distance reached so far by less than ``settings.progress_tol_m``,
    or the optimiser finds no collision-free move, and ``max_steps`` otherwise. ``on_step``
    is called with every finished StepRecord.

    ``noise`` (boxpush.noise.NoiseParams) plans on a perceived pose with noisy evaluations
    and moves the truth by the executed motion, stopped at a first contact; the run ends
    ``collided`` after ``noise.max_collisions`` contacts. ``settings.resample_evaluations``
    of each step's budget are kept back to resample the final front before the decision
    (boxpush.resampling); the optimiser runs on the rest. Without noise and resampling
    the run is exactly the paper's.
    ``settings.decision`` is the decision rule: "front" (the paper's, ``choose``) or "fixed"
    (``choose_fixed`` with ``fixed_scale(null move, settings.decision_scale)``).
    ``settings.distance`` is one of boxpush.distances.DISTANCES, or a distance object
    already built for this arena and model (boxpush.distances.make_distance);
    ``geodesic_cell_m`` is read by 'geodesic', ``lattice`` (default settings if None) by
    'lattice', whose cost-to-go is built or loaded from its disk cache here.
    """
    s = PlanSettings() if settings is None else settings
    model = model or ModelParams()
    evaluations, max_steps = s.evaluations, s.max_steps
    check_start_clearance(arena, model)
    if isinstance(s.distance, str):
        if s.distance == "geodesic":  # refuse a grid that cannot fit before numpy tries
            check_grid_size(arena, s.geodesic_cell_m, s.geodesic_max_cells,
                            key="geodesic_cell_m", limit_key="geodesic_max_cells")
        dist: Distance = make_distance(s.distance, arena, model, s.geodesic_cell_m, s.lattice)
    else:  # a distance object built by the caller (e.g. to draw its cost map)
        dist = s.distance
    # S of a pose: the lattice reads the heading, the other distances the centre only
    pose_s = bool(getattr(dist, "uses_heading", False))
    goal_metric = EuclideanDistance(arena)
    factory: AlgorithmFactory = (algorithm if callable(algorithm)
                                 and not isinstance(algorithm, Algorithm)
                                 else (lambda: copy.deepcopy(algorithm)))
    seeds = step_seeds(seed, max_steps)
    noise = noise or NoiseParams()
    noisy = noise.enabled
    rng = noise_rng(seed) if noisy else None
    resample_evaluations = s.resample_evaluations
    collisions = 0
    pose = arena.start_pose
    steps: list[StepRecord] = []
    status, message, stalled = "max_steps", f"max_steps={max_steps} reached", 0
    best = float(dist(pose if pose_s else pose[:2]))  # least distance to goal so far
    # the goal is checked on the start pose and after every step, before the stall test
    at_goal = float(goal_metric(pose[:2])) <= model.epsilon_m
    for k in range(0 if at_goal else max_steps):
        if noisy:
            assert rng is not None
            seen = perceive(pose, noise, rng)
            problem = NoisyStepProblem(arena, seen, model, distance=dist, noise=noise,
                                       rng=np.random.default_rng(rng.integers(2**63)))
        else:
            problem = StepProblem(arena, pose, model, distance=dist)
        history = _FrontHistory() if keep_history else Callback()
        progress = _StepProgress(history, k + 1, evaluations)
        res = minimize(problem, factory(), ("n_eval", evaluations - resample_evaluations),
                       seed=int(seeds[k]), callback=progress, verbose=False,
                       copy_algorithm=False)
        if res.F is None or res.X is None:
            # steps are counted from 1 everywhere, as in steps.csv
            status, message = ("stuck", f"step {k + 1}: the optimiser found no collision-free "
                               "move")
            break
        front_F = np.atleast_2d(res.F)
        front_X = np.atleast_2d(res.X)
        order = np.lexsort((front_F[:, 1], front_F[:, 0]))  # stable, comparable fronts
        front_F, front_X = front_F[order], front_X[order]
        # samples behind each member's values (more than one: already a mean, e.g. the
        # dynamic MOPSO's repository), so that resampling weights them right
        samples = np.array([ind.data.get("samples", 1) for ind in res.algorithm.opt])[order]
        used = int(res.algorithm.evaluator.n_eval)
        decide_F, resampled = front_F, 0
        if resample_evaluations:
            rs = resample_front(problem, front_X, front_F, resample_evaluations,
                                samples=samples)
            decide_F, resampled = rs.F, rs.evaluations
            used += resampled
        ref = problem.null_move()
        if s.decision == "fixed":  # weights of the state, not of the front found
            i = choose_fixed(decide_F, fixed_scale(ref, s.decision_scale))
        else:
            i = choose(decide_F)
        extra = None
        if noisy:
            assert rng is not None
            ex = execute(StepProblem(arena, pose, model, distance=dist),
                         act(front_X[i], noise, rng))
            comp = {name: np.array([v]) for name, v in ex.components.items()}
            comp["next_pose"], comp["pivot"] = ex.next_pose[None], ex.pivot[None]
            extra = NoisyStep(perceived_pose=problem.pose.copy(), executed=ex.decision,
                              f_perceived=decide_F[i].copy(), contact=ex.contact,
                              swept_clearance=ex.swept_clearance, resampled=resampled)
            collisions += ex.contact
        else:
            comp = problem.components(front_X[i:i + 1])
        record = StepRecord(
            index=k, pose=pose.copy(), next_pose=comp["next_pose"][0].copy(),
            decision=front_X[i].copy(), pivot=comp["pivot"][0].copy(),
            components={name: float(comp[name][0]) for name in COMPONENT_NAMES},
            front_F=front_F, front_X=front_X, chosen=i, evaluations=used,
            hypervolume=hypervolume_2d(front_F, ref), reference_point=ref,
            history=history.fronts if keep_history else [], noisy=extra)
        steps.append(record)
        if on_step is not None:
            on_step(record)
        pose = record.next_pose
        at_goal = float(goal_metric(pose[:2])) <= model.epsilon_m
        if at_goal:
            break
        if collisions >= noise.max_collisions:
            status = "collided"
            message = (f"step {k + 1}: contact number {collisions} (noise.max_collisions="
                       f"{noise.max_collisions})")
            break
        # progress is measured against the best distance so far, so a run that
        # oscillates (gain, loss, gain, ...) without getting closer also stalls
        s_next = record.components["distance_to_goal"]
        if best - s_next < s.progress_tol_m:
            stalled += 1
        else:
            stalled = 0
        best = min(best, s_next)
        if stalled >= s.stall_patience:
            status = "stuck"
            message = (f"{s.stall_patience} steps in a row gained less than {s.progress_tol_m} "
                       f"m towards the goal ({dist.name} distance)")
            break
    if at_goal:
        status, message = "reached", "within epsilon of the goal"
    return Trajectory(arena_name=arena.name, seed=seed, steps=steps, status=status,
                      final_pose=np.asarray(pose, dtype=float), message=message)
