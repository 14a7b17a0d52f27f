"""Clearance of the box-and-robots footprint: at a pose, and exact over a step's swept motion.

The footprint is the box polygon plus the two robot discs. The swept motion of a step
(turn about the pivot, then translation) is checked exactly, not by sampling poses: two
convex shapes that start apart can only meet at a vertex-edge contact, so the least
distance over the motion is the least of
- the distances at the three poses (start, after the turn, after the translation),
- each footprint point's path (an arc, then a segment) against each obstacle edge and
  vertex, minus its disc radius (0 for a box corner),
- each obstacle vertex's path relative to the box (the inverse arc, then segment) against
  each box edge,
- each footprint point's arc against the walls.
Each term is a closed-form point-arc, arc-segment, point-segment or crossing test, so no
obstacle edge can slip between samples: there are no samples.
"""

from __future__ import annotations

import numpy as np

from . import portable_math as pm
from .arena import Arena
from .geometry import (
    convex_overlap,
    point_in_convex,
    point_segment_distance,
    wall_distance,
)
from .kinematics import body_points, to_world
from .params import ModelParams
from .sweep_kernels import sweep_finish, sweep_prepare


def pose_clearance(arena: Arena, pose: np.ndarray, params: ModelParams) -> np.ndarray:
    """Exact clearance of the footprint at poses (..., 3) -> (...), 0 where it touches.

    The distance from the box-and-robots footprint to the nearest obstacle or wall; 0 where
    the footprint overlaps an obstacle or leaves the walls (the convention of shapely's
    distance). Independent of the sweep kernel below, so tests can compare the two.
    """
    pose = np.asarray(pose, dtype=float)
    body, radii = body_points(params)
    pts = to_world(pose, body)  # (..., 6, 2)
    corners = pts[..., :4, :]
    d = (wall_distance(pts[..., 0], pts[..., 1], arena.bounds) - radii).min(-1)
    touching = d <= 0
    for poly in arena.obstacles:
        a, b = poly, np.roll(poly, -1, axis=0)
        dp = (point_segment_distance(pts[..., :, None, :], a, b) - radii[:, None]).min((-1, -2))
        dv = point_segment_distance(poly[:, None, :], corners[..., None, :, :],
                                    np.roll(corners, -1, axis=-2)[..., None, :, :]).min((-1, -2))
        d = np.minimum(d, np.minimum(dp, dv))
        touching |= convex_overlap(corners, poly) | point_in_convex(pts[..., 4:, :], poly).any(-1)
    return np.where(touching | (d <= 0), 0.0, d)


class _EdgeSet:
    """Edges a -> a + e (obstacle edges, or the box's) as one table (M, 6) for the compiled
    kernels: columns ax, ay, ex, ey, 1 / |e|^2, 1 / |e| (sweep_kernels.AX..IL)."""

    def __init__(self, a: np.ndarray, b: np.ndarray) -> None:
        ex, ey = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
        len2 = ex**2 + ey**2
        inv_len2 = 1.0 / np.where(len2 > 0, len2, 1.0)  # a zero-length edge: its start point
        self.table = np.ascontiguousarray(
            np.column_stack([a[:, 0], a[:, 1], ex, ey, inv_len2, np.sqrt(inv_len2)]))
        self.size = len(a)

    @classmethod
    def of_polygons(cls, polys: list[np.ndarray]) -> _EdgeSet:
        if not polys:
            return cls(np.zeros((0, 2)), np.zeros((0, 2)))
        return cls(np.vstack(polys), np.vstack([np.roll(o, -1, axis=0) for o in polys]))


class StepSweep:
    """Swept and final clearance of many candidate moves from one pose, as arrays.

    Built once per step. Obstacles that no move from this pose can bring within
    ``min_clearance_m`` are left out of the sweep test, and those that can never be the
    nearest one at the final pose are left out of its clearance: both cuts are exact
    (see ``_cull``), they only save work.
    """

    def __init__(self, arena: Arena, pose: np.ndarray, params: ModelParams) -> None:
        self.arena = arena
        self.params = params
        self.pose = np.asarray(pose, dtype=float)
        self.body, self.radii = body_points(params)
        self.p0 = to_world(self.pose, self.body)  # (6, 2)
        c0 = self.p0[:4]
        self.box_a0, self.box_b0 = c0, np.roll(c0, -1, axis=0)
        self.box_edges = _EdgeSet.of_polygons([c0])
        self.start_clearance = float(pose_clearance(arena, self.pose, params))
        sweep_ids, final_ids = self._cull()
        self.sweep_edges = _EdgeSet.of_polygons([arena.obstacles[i] for i in sweep_ids])
        self.final_edges = _EdgeSet.of_polygons([arena.obstacles[i] for i in final_ids])
        # every footprint point lies within this distance of the box centre
        body_reach = float(np.max(np.hypot(*self.body.T) + self.radii))
        self._bounds = np.array(arena.bounds, dtype=float)
        self._consts = np.array([self.start_clearance, params.box_length_m / 2,
                                 params.box_width_m / 2, params.min_clearance_m + 1e-9,
                                 body_reach])

    def _cull(self) -> tuple[list[int], list[int]]:
        p = self.params
        hl = p.box_length_m / 2
        rear = to_world(self.pose, np.array([[-hl, 0.0]]))[0]
        # every footprint point stays within reach of the rear-edge centre: the pivot is
        # within contact_offset of it, the turn keeps distances to the pivot, d <= d_max.
        reach = (float(np.max(np.hypot(*(self.p0 - rear).T) + self.radii))
                 + 2 * p.contact_offset_m + p.d_max_m)
        dist = np.array([float(point_segment_distance(rear, o, np.roll(o, -1, 0)).min())
                         for o in self.arena.obstacles])
        wall = float(wall_distance(rear[0], rear[1], self.arena.bounds))
        # upper bound on any reachable pose's clearance (a footprint point lies within reach)
        upper = min([wall + reach] + list(dist + reach))
        sweep = [i for i, d in enumerate(dist) if d - reach <= p.min_clearance_m + 1e-9]
        final = [i for i, d in enumerate(dist) if d - reach <= upper + 1e-9]
        return sweep, final

    def evaluate(self, pivot: np.ndarray, alpha: np.ndarray, mid: np.ndarray,
                 end: np.ndarray, cull: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Swept clearance (n,) of each move and the clearance (n,) of its final pose.

        pivot (n, 2), alpha (n,), mid = pose after the turn (n, 3), end = final pose (n, 3).
        The swept terms are computed for (obstacle edge, move) pairs that a cheap bound
        cannot place farther than min_clearance_m apart (all pairs with ``cull=False``), so
        the swept value is exact wherever it is below min_clearance_m and above it
        otherwise: the constraint it feeds is exact. The final-pose clearance is always
        exact. The loops are compiled (boxpush.sweep_kernels); the angles are
        portable_math's, so the bits are the same on every CPU.
        """
        n = len(alpha)
        if np.shape(alpha) != (n,) or np.shape(pivot) != (n, 2) or not (
                np.shape(mid) == np.shape(end) == (n, 3)):
            # the compiled loops read by index without bounds checks: refuse, as numpy did
            raise ValueError(f"StepSweep.evaluate: pivot {np.shape(pivot)}, alpha "
                             f"{np.shape(alpha)}, mid {np.shape(mid)}, end {np.shape(end)}; "
                             f"expected ({n}, 2), ({n},), ({n}, 3), ({n}, 3)")
        c, s = pm.cos(mid[:, 2]), pm.sin(mid[:, 2])
        # float64, as step_poses makes them (other dtypes are converted, not kept)
        pivot, alpha, mid, end = (np.ascontiguousarray(a, dtype=float)
                                  for a in (pivot, alpha, mid, end))
        (final, swept, best, mx, my, rho, pairs, pair_feet, box_feet, at_y, at_x,
         ratio) = sweep_prepare(
            pivot, alpha, mid, end, c, s, self.p0, self.body, self.radii, self._bounds,
            self.final_edges.table, self.sweep_edges.table, self.box_edges.table,
            self._consts, cull)
        theta = pm.arctan2(at_y, at_x)
        acos = pm.arccos(ratio)
        swept, best = sweep_finish(pivot, alpha, self.radii, self._bounds,
                                   self.sweep_edges.table, self.box_edges.table, swept, best,
                                   mx, my, rho, pairs, pair_feet, box_feet, theta,
                                   acos)
        return swept, final
