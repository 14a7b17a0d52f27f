"""Checks before a run: the start has room, the goal can be reached, a grid fits in memory."""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from .arena import Arena, ArenaError
from .clearance import pose_clearance
from .errors import ArgumentError
from .geometry import point_in_convex, point_segment_distance, wall_distance
from .params import ModelParams

# Nodes of the coarse grid of the reachability check; its cell grows with the arena so
# the check stays cheap (and, being conservative, never calls a reachable goal unreachable).
REACH_MAX_NODES = 250_000


def check_start_clearance(arena: Arena, model: ModelParams) -> None:
    """Raise ArenaError unless the footprint at the start has min_clearance_m of room."""
    clear = float(pose_clearance(arena, arena.start_pose, model))
    if not clear >= model.min_clearance_m:
        raise ArenaError(
            "arena.start", list(arena.start),
            f"the box and robots need clearance >= model.min_clearance_m="
            f"{model.min_clearance_m} m there, have {clear:.3f} m", arena.source)


def grid_shape(bounds: tuple[float, float, float, float], cell_m: float) -> tuple[int, int]:
    """Nodes (nx, ny) of a grid every ``cell_m`` over ``bounds``, as GeodesicDistance builds it.

    Computed in floats first, so an absurd size is reported instead of overflowing.
    """
    xmin, ymin, xmax, ymax = bounds
    fx = math.ceil((xmax - xmin) / cell_m) + 1
    fy = math.ceil((ymax - ymin) / cell_m) + 1
    return int(fx), int(fy)


def check_grid_size(arena: Arena, cell_m: float, max_cells: int, *, key: str = "cell_m",
                    limit_key: str = "max_cells") -> None:
    """Raise ArgumentError if the geodesic grid over ``arena`` would exceed ``max_cells`` nodes.

    The error names ``cell_m`` as ``key`` and ``max_cells`` as ``limit_key``: a caller passes
    the names its user gave them (e.g. its config keys).
    """
    xmin, ymin, xmax, ymax = arena.bounds
    cells = ((xmax - xmin) / cell_m + 1) * ((ymax - ymin) / cell_m + 1)  # float: no overflow
    if not cells <= max_cells:
        raise ArgumentError(
            key, cell_m,
            f"the geodesic grid of arena {arena.name} ({xmax - xmin:g} m x {ymax - ymin:g} m) "
            f"would have {cells:.3g} cells, more than {limit_key}={max_cells} (about "
            f"{_grid_bytes(cells) / 2**30:.3g} GiB); use a larger cell or raise the limit")


def _grid_bytes(cells: float) -> float:
    # the node coordinates, the field and the sparse graph's four edge arrays (measured order)
    return cells * (2 * 8 + 8 + 8 * 3 * 8)


def reach_radius(model: ModelParams) -> float:
    """Radius of the disc that the box's footprint always contains, plus min_clearance_m.

    The box (L x W) contains the disc of diameter min(L, W) about its centre; wherever the
    footprint passes with clearance c, that disc passes with clearance >= c.
    """
    return min(model.box_length_m, model.box_width_m) / 2 + model.min_clearance_m


def goal_unreachable_reason(arena: Arena, model: ModelParams) -> str | None:
    """Why the goal cannot be reached for certain from the start, or None if it may be.

    A disc of ``reach_radius`` r must travel from the start to within ``epsilon_m`` of the
    goal through points with clearance >= r. Two tests, each certain on its own, since
    clearance is 1-Lipschitz and a grid node of cell h lies within h / sqrt(2) of every
    point of its cell:

    - room at the goal: no sample of a fine grid (cell r / 32) within epsilon + its slack of
      the goal has clearance >= r - slack;
    - connection: on a coarse grid (cell r / 4), no node within epsilon + slack of the goal
      with clearance >= r - slack is 8-connected to the start's node.

    Both only over-approximate the free space, so a reachable goal is never refused.
    """
    r = reach_radius(model)
    eps = model.epsilon_m
    xmin, ymin, xmax, ymax = arena.bounds
    # room at the goal
    hf = max(r / 32, (eps + r) / 256)  # at most ~200,000 samples however large epsilon is
    slack = hf / math.sqrt(2)
    n = int(math.ceil((eps + slack) / hf))
    off = hf * np.arange(-n, n + 1)
    gx, gy = arena.goal_xy[0] + off, arena.goal_xy[1] + off
    pts = np.stack(np.meshgrid(gx, gy, indexing="ij"), axis=-1)
    near = np.hypot(pts[..., 0] - arena.goal_xy[0], pts[..., 1] - arena.goal_xy[1]) <= eps + slack
    if not np.any(room_on_grid(arena, gx, gy, r - slack)[near]):
        return (f"no point within model.epsilon_m={eps} m of the goal has room for the box: "
                f"a disc of radius {r:.3g} m (half the box's narrowest width plus "
                "model.min_clearance_m) does not fit there (too close to a wall or obstacle)")
    # connection
    h = max(r / 4, math.sqrt((xmax - xmin) * (ymax - ymin) / REACH_MAX_NODES))
    slack = h / math.sqrt(2)
    nx, ny = grid_shape(arena.bounds, h)
    gx = xmin + h * np.arange(nx)
    gy = ymin + h * np.arange(ny)
    grid = np.stack(np.meshgrid(gx, gy, indexing="ij"), axis=-1)
    free = room_on_grid(arena, gx, gy, r - slack)
    labels, _ = ndimage.label(free, structure=np.ones((3, 3), dtype=bool))
    start_ij = tuple(np.clip(np.round((arena.start_pose[:2] - [xmin, ymin]) / h).astype(int),
                             0, [nx - 1, ny - 1]))
    near_goal = np.hypot(grid[..., 0] - arena.goal[0], grid[..., 1] - arena.goal[1]) \
        <= eps + slack
    start_label = labels[start_ij]
    if start_label == 0 or not np.any(labels[near_goal] == start_label):
        return (f"no point within model.epsilon_m={eps} m of the goal connects to the start "
                f"for a disc of radius {r:.3g} m (half the box's narrowest width plus "
                "model.min_clearance_m): the goal is enclosed by obstacles or walls")
    return None


def room_on_grid(arena: Arena, gx: np.ndarray, gy: np.ndarray, need: float) -> np.ndarray:
    """``arena.point_clearance(grid) >= need`` on the grid of sorted ``gx`` (nx,) x ``gy``
    (ny,) (``meshgrid(..., indexing="ij")``): (nx, ny) bool, the same values.

    Each obstacle is measured only at the nodes within ``need`` of its bounding box: a node
    farther away is farther than ``need`` from the obstacle, so it cannot decide the test.
    The cost follows the obstacles' area, not their number times the grid (10,000 small
    obstacles: seconds, where the whole grid per obstacle took hours).
    """
    gx, gy = np.asarray(gx, dtype=float), np.asarray(gy, dtype=float)
    X, Y = np.meshgrid(gx, gy, indexing="ij")
    free = wall_distance(X, Y, arena.bounds) >= need
    reach = max(float(need), 0.0)
    for o in arena.obstacles:
        lo, hi = o.min(axis=0) - reach, o.max(axis=0) + reach
        i0, i1 = np.searchsorted(gx, lo[0], "left"), np.searchsorted(gx, hi[0], "right")
        j0, j1 = np.searchsorted(gy, lo[1], "left"), np.searchsorted(gy, hi[1], "right")
        if i0 >= i1 or j0 >= j1:
            continue
        sub = np.stack((X[i0:i1, j0:j1], Y[i0:i1, j0:j1]), axis=-1)
        d = point_segment_distance(sub[..., None, :], o, np.roll(o, -1, axis=0)).min(-1)
        free[i0:i1, j0:j1] &= np.where(point_in_convex(sub, o), -d, d) >= need
    return free


def _reach_key(arena: Arena, model: ModelParams) -> tuple:
    """Everything goal_unreachable_reason reads: the geometry, the disc radius and epsilon."""
    return (tuple(map(float, arena.bounds)), tuple(o.tobytes() for o in arena.obstacles),
            tuple(map(float, arena.start)), tuple(map(float, arena.goal)),
            reach_radius(model), float(model.epsilon_m))


# a sweep validates every job before it starts: the jobs of one arena (different algorithms,
# budgets, seeds) share one answer, so it is computed once per geometry in a process
_REASONS: dict[tuple, str | None] = {}
_REASONS_MAX = 256


def check_goal_reachable(arena: Arena, model: ModelParams) -> None:
    """Raise ArenaError (key ``arena.goal``) if the goal is unreachable for certain."""
    key = _reach_key(arena, model)
    if key not in _REASONS:
        if len(_REASONS) >= _REASONS_MAX:
            _REASONS.clear()
        _REASONS[key] = goal_unreachable_reason(arena, model)
    reason = _REASONS[key]
    if reason is not None:
        raise ArenaError("arena.goal", list(arena.goal),
                         f"arena {arena.name} cannot be solved from start="
                         f"{list(arena.start)!r}: {reason}", arena.source)
