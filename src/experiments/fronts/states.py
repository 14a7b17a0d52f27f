"""The fixed set of poses per arena at which the ``fronts`` benchmark compares optimisers.

The states depend only on the arena and the model, never on an optimiser, so every
algorithm, budget and seed is measured at exactly the same poses:

- **line** states: ``N_LINE`` poses on the straight segment from the start to the goal, at
  fractions 0, 1/N_LINE, ..., (N_LINE-1)/N_LINE of it (fraction 0 is the start pose with
  its heading; the others head towards the goal);
- **obstacle** states: for the ``N_OBSTACLE`` obstacles whose centroid is closest to that
  segment (ties by list order), the pose on the ray from the obstacle's centroid towards
  the start (rotated by +-45 or +-90 degrees when that side is blocked) whose footprint is
  ``GAP_M`` from that obstacle, heading towards the goal.

A candidate is kept only where the box-and-robots footprint has at least twice
``model.min_clearance_m`` of room and the box is farther than ``model.epsilon_m`` from the
goal (a reached state has nothing to optimise). States are numbered in that order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from boxpush import Arena, ModelParams, pose_clearance
from boxpush import portable_math as pm

N_LINE = 6  # states along the start-goal segment
N_OBSTACLE = 6  # states next to obstacles
GAP_M = 0.3  # [m] footprint-to-obstacle distance of an obstacle state
_RAY_STEP_M = 0.02  # [m] resolution of the search along the ray
_TURNS = (0.0, math.pi / 4, -math.pi / 4, math.pi / 2, -math.pi / 2)


def _norm(v: np.ndarray) -> float:
    """|v| of a 2-vector, as sqrt(x^2 + y^2) (the same bits on every CPU)."""
    return math.sqrt(float(v[0]) * float(v[0]) + float(v[1]) * float(v[1]))


@dataclass(frozen=True)
class State:
    """One benchmark state: its number, how it was made, and the pose (x, y, heading)."""

    index: int
    kind: str  # "line" or "obstacle"
    pose: tuple[float, float, float]
    note: str  # e.g. "t=0.50" or "obstacle 2"


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    # written out, not np.dot / np.linalg.norm: BLAS picks its kernel by CPU
    w = p - a
    t = float(np.clip((w[0] * ab[0] + w[1] * ab[1]) / max(float(ab[0] * ab[0] + ab[1] * ab[1]),
                                                         1e-12), 0.0, 1.0))
    return _norm(p - (a + t * ab))


def _heading_to(goal: np.ndarray, xy: np.ndarray) -> float:
    d = goal - xy
    return float(pm.atan2_1(d[1], d[0]))


def _ok(arena: Arena, pose: np.ndarray, model: ModelParams) -> bool:
    room = float(pose_clearance(arena, pose, model))
    far = _norm(pose[:2] - arena.goal_xy) > model.epsilon_m
    return room >= 2.0 * model.min_clearance_m and far


def _obstacle_pose(arena: Arena, k: int, model: ModelParams) -> np.ndarray | None:
    poly = arena.obstacles[k]
    c = poly.mean(axis=0)
    alone = Arena(name="one", bounds=(-1e6, -1e6, 1e6, 1e6), obstacles=(poly,),
                  start=arena.start, goal=arena.goal)
    back = arena.start_pose[:2] - c
    base = pm.atan2_1(back[1], back[0]) if _norm(back) > 0 else 0.0
    reach = float(np.max(np.sqrt(((poly - c) ** 2).sum(axis=1))))
    reach += model.box_length_m + model.robot_radius_m * 2 + GAP_M + 1.0
    s = np.arange(0.0, reach, _RAY_STEP_M)
    for turn in _TURNS:
        u = np.array([pm.cos1(base + turn), pm.sin1(base + turn)])
        xy = c + s[:, None] * u
        heading = pm.arctan2(arena.goal_xy[1] - xy[:, 1], arena.goal_xy[0] - xy[:, 0])
        poses = np.column_stack([xy, heading])
        clear = pose_clearance(alone, poses, model)
        hit = np.flatnonzero(clear >= GAP_M)
        if len(hit) == 0:
            continue
        pose = poses[hit[0]]
        if _ok(arena, pose, model):
            return pose
    return None


def arena_states(arena: Arena, model: ModelParams | None = None) -> list[State]:
    """The benchmark states of ``arena`` (see the module docstring for the rule)."""
    model = model or ModelParams()
    start, goal = arena.start_pose, arena.goal_xy
    states: list[State] = []
    for k in range(N_LINE):
        t = k / N_LINE
        xy = start[:2] + t * (goal - start[:2])
        pose = start.copy() if k == 0 else np.array([*xy, _heading_to(goal, xy)])
        if _ok(arena, pose, model):
            states.append(State(len(states), "line", tuple(float(v) for v in pose),
                                f"t={t:.2f}"))
    order = sorted(range(len(arena.obstacles)),
                   key=lambda i: (_segment_distance(arena.obstacles[i].mean(axis=0),
                                                    start[:2], goal), i))
    found = 0
    for i in order:
        if found == N_OBSTACLE:
            break
        pose = _obstacle_pose(arena, i, model)
        if pose is not None:
            states.append(State(len(states), "obstacle", tuple(float(v) for v in pose),
                                f"obstacle {i}"))
            found += 1
    return states
