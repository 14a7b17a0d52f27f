"""The step-by-step planner: optimise one step, choose a solution, move, until done."""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any

import numpy as np
from pymoo.core.algorithm import Algorithm
from pymoo.core.callback import Callback
from pymoo.optimize import minimize

from .arena import Arena, ArenaError
from .clearance import pose_clearance
from .decision import choose, hypervolume_2d
from .distance import Distance, EuclideanDistance, make_distance
from .lattice import LatticeSettings
from .params import ModelParams
from .problem import StepProblem
from .trajectory import COMPONENT_NAMES, StepRecord, Trajectory

AlgorithmFactory = Callable[[], Algorithm]


class _FrontHistory(Callback):
    """Keeps (evaluations so far, current front F) after every iteration."""

    def __init__(self) -> None:
        super().__init__()
        self.fronts: list[tuple[int, np.ndarray]] = []

    def notify(self, algorithm: Algorithm) -> None:
        rep_F, rep_CV = getattr(algorithm, "rep_F", None), getattr(algorithm, "rep_CV", None)
        if rep_F is not None and rep_CV is not None:
            # an algorithm that keeps its front as arrays (boxpush.mopso.MOPSO's repository)
            self.fronts.append((int(algorithm.evaluator.n_eval), rep_F[rep_CV <= 0].copy()))
            return
        opt = algorithm.opt
        if opt is None or len(opt) == 0:
            F = np.zeros((0, 2))
        else:
            # read the attributes directly: Population.get("feas") recomputes every
            # individual's violation in Python and cost ~20 % of a MOPSO step
            F = np.array([ind.F for ind in opt], dtype=float)
            G = np.array([ind.G for ind in opt], dtype=float).reshape(len(F), -1)
            F = F[np.all(G <= 0, axis=1)]  # StepProblem has inequality constraints only
        self.fronts.append((int(algorithm.evaluator.n_eval), F))


def check_start_clearance(arena: Arena, model: ModelParams) -> None:
    """Raise ArenaError unless the footprint at the start has min_clearance_m of room."""
    clear = float(pose_clearance(arena, arena.start_pose, model))
    if not clear >= model.min_clearance_m:
        raise ArenaError(
            f"arena {arena.source}: start={list(arena.start)!r}: the box and robots need "
            f"clearance >= model.min_clearance_m={model.min_clearance_m} m there, have "
            f"{clear:.3f} m")


def step_seeds(seed: int, n: int) -> np.ndarray:
    """Independent per-step optimiser seeds derived from the run seed."""
    return np.random.default_rng(seed).integers(0, 2**31 - 1, size=n)


def plan(arena: Arena, algorithm: Algorithm | AlgorithmFactory, seed: int, *,
         model: ModelParams | None = None, evaluations: int = 10_000, max_steps: int = 30,
         distance: str = "euclidean", geodesic_cell_m: float = 0.1,
         lattice: LatticeSettings | None = None,
         progress_tol_m: float = 1e-3, stall_patience: int = 3, keep_history: bool = True,
         on_step: Callable[[StepRecord], Any] | None = None) -> Trajectory:
    """Plan a whole run from ``arena.start`` to ``arena.goal``.

    ``algorithm`` is a pymoo Algorithm (deep-copied fresh for every step) or a factory that
    returns one. Each step gets ``evaluations`` problem evaluations and its own seed drawn
    from ``seed``. The run ends ``reached`` when the centre is within ``model.epsilon_m``
    of the goal, ``stuck`` when ``stall_patience`` steps in a row bring the distance to goal
    (by the chosen metric) below the least distance reached so far by less than
    ``progress_tol_m``, or the optimiser finds no collision-free move,
    and ``max_steps`` otherwise. ``on_step`` is called with every finished StepRecord.
    ``distance`` is one of boxpush.distance.DISTANCES; ``geodesic_cell_m`` is read by
    'geodesic', ``lattice`` (boxpush.lattice.LatticeSettings, default settings if None) by
    'lattice', whose cost-to-go is built or loaded from its disk cache here.
    """
    model = model or ModelParams()
    if evaluations < 1:
        raise ValueError(f"budget.evaluations={evaluations!r}: must be a positive integer")
    if max_steps < 1:
        raise ValueError(f"planner.max_steps={max_steps!r}: must be a positive integer")
    check_start_clearance(arena, model)
    dist: Distance = make_distance(distance, arena, model, geodesic_cell_m, lattice)
    # S of a pose: the lattice reads the heading, the other distances the centre only
    pose_s = bool(getattr(dist, "uses_heading", False))
    goal_metric = EuclideanDistance(arena)
    factory: AlgorithmFactory = (algorithm if callable(algorithm)
                                 and not isinstance(algorithm, Algorithm)
                                 else (lambda: copy.deepcopy(algorithm)))
    seeds = step_seeds(seed, max_steps)
    pose = arena.start_pose
    steps: list[StepRecord] = []
    status, message, stalled = "max_steps", f"max_steps={max_steps} reached", 0
    best = float(dist(pose if pose_s else pose[:2]))  # least distance to goal so far
    # the goal is checked on the start pose and after every step, before the stall test
    at_goal = float(goal_metric(pose[:2])) <= model.epsilon_m
    for k in range(0 if at_goal else max_steps):
        problem = StepProblem(arena, pose, model, distance=dist)
        history = _FrontHistory() if keep_history else Callback()
        res = minimize(problem, factory(), ("n_eval", evaluations), seed=int(seeds[k]),
                       callback=history, verbose=False, copy_algorithm=False)
        if res.F is None or res.X is None:
            status, message = "stuck", f"step {k}: the optimiser found no collision-free move"
            break
        front_F = np.atleast_2d(res.F)
        front_X = np.atleast_2d(res.X)
        order = np.lexsort((front_F[:, 1], front_F[:, 0]))  # stable, comparable fronts
        front_F, front_X = front_F[order], front_X[order]
        i = choose(front_F)
        comp = problem.components(front_X[i:i + 1])
        ref = problem.null_move()
        record = StepRecord(
            index=k, pose=pose.copy(), next_pose=comp["next_pose"][0].copy(),
            decision=front_X[i].copy(), pivot=comp["pivot"][0].copy(),
            components={name: float(comp[name][0]) for name in COMPONENT_NAMES},
            front_F=front_F, front_X=front_X, chosen=i,
            evaluations=int(res.algorithm.evaluator.n_eval),
            hypervolume=hypervolume_2d(front_F, ref), reference_point=ref,
            history=history.fronts if keep_history else [])
        steps.append(record)
        if on_step is not None:
            on_step(record)
        pose = record.next_pose
        at_goal = float(goal_metric(pose[:2])) <= model.epsilon_m
        if at_goal:
            break
        # progress is measured against the best distance so far, so a run that
        # oscillates (gain, loss, gain, ...) without getting closer also stalls
        s_next = record.components["distance_to_goal"]
        if best - s_next < progress_tol_m:
            stalled += 1
        else:
            stalled = 0
        best = min(best, s_next)
        if stalled >= stall_patience:
            status = "stuck"
            message = (f"{stall_patience} steps in a row gained less than {progress_tol_m} m "
                       f"towards the goal ({dist.name} distance)")
            break
    if at_goal:
        status, message = "reached", "within epsilon of the goal"
    return Trajectory(arena_name=arena.name, seed=seed, steps=steps, status=status,
                      final_pose=np.asarray(pose, dtype=float), message=message)
