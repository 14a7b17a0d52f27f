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

from .arena import Arena
from .geometry import (
    arc_segment_interior_distance,
    convex_overlap,
    in_arc,
    point_arc_interior_distance,
    point_in_convex,
    point_segment_distance,
    rotate,
    segments_cross,
)
from .kinematics import body_points, to_world
from .params import ModelParams

_WALL_DIRS = np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])


def _walls(p: np.ndarray, bounds: tuple[float, float, float, float]) -> np.ndarray:
    """Signed distance of points (..., 2) to the nearest wall (negative outside)."""
    xmin, ymin, xmax, ymax = bounds
    return np.minimum(np.minimum(p[..., 0] - xmin, xmax - p[..., 0]),
                      np.minimum(p[..., 1] - ymin, ymax - p[..., 1]))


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
    d = (_walls(pts, arena.bounds) - radii).min(-1)
    touching = d <= 0
    for poly in arena.obstacles:
        a, b = poly, np.roll(poly, -1, axis=0)
        dp = (point_segment_distance(pts[..., :, None, :], a, b) - radii[:, None]).min((-1, -2))
        dv = point_segment_distance(poly[:, None, :], corners[..., None, :, :],
                                    np.roll(corners, -1, axis=-2)[..., None, :, :]).min((-1, -2))
        d = np.minimum(d, np.minimum(dp, dv))
        touching |= convex_overlap(corners, poly) | point_in_convex(pts[..., 4:, :], poly).any(-1)
    return np.where(touching | (d <= 0), 0.0, d)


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
        self.start_clearance = float(pose_clearance(arena, self.pose, params))
        self.sweep_set, self.final_set = self._cull()

    def _cull(self) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
        p = self.params
        hl = p.box_length_m / 2
        rear = to_world(self.pose, np.array([[-hl, 0.0]]))[0]
        # every footprint point stays within reach of the rear-edge centre: the pivot is
        # within contact_offset of it, the turn keeps distances to the pivot, d <= d_max.
        reach = (float(np.max(np.hypot(*(self.p0 - rear).T) + self.radii))
                 + 2 * p.contact_offset_m + p.d_max_m)
        dist = np.array([float(point_segment_distance(rear, o, np.roll(o, -1, 0)).min())
                         for o in self.arena.obstacles])
        wall = float(_walls(rear, self.arena.bounds))
        # upper bound on any reachable pose's clearance (a footprint point lies within reach)
        upper = min([wall + reach] + list(dist + reach))
        sweep = [i for i, d in enumerate(dist) if d - reach <= p.min_clearance_m + 1e-9]
        final = [i for i, d in enumerate(dist) if d - reach <= upper + 1e-9]
        return self._edges(sweep), self._edges(final)

    def _edges(self, ids: list[int]) -> tuple[np.ndarray, np.ndarray]:
        if not ids:
            return np.zeros((0, 2)), np.zeros((0, 2))
        polys = [self.arena.obstacles[i] for i in ids]
        return np.vstack(polys), np.vstack([np.roll(o, -1, axis=0) for o in polys])

    def _pose_terms(self, pts: np.ndarray, edges: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        """Distance terms at poses: footprint points (n, 6, 2) -> (n,), without overlap test."""
        r = self.radii
        d = (_walls(pts, self.arena.bounds) - r).min(-1)
        a, b = edges
        if len(a):
            dp = point_segment_distance(pts[:, :, None, :], a, b) - r[:, None]
            corners = pts[:, :4]
            ca, cb = corners[:, None], np.roll(corners, -1, axis=1)[:, None]
            dv = point_segment_distance(a[None, :, None, :], ca, cb)
            d = np.minimum(d, np.minimum(dp.min((1, 2)), dv.min((1, 2))))
        return d

    def evaluate(self, pivot: np.ndarray, alpha: np.ndarray, mid: np.ndarray,
                 end: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Swept clearance (n,) of each move and the clearance (n,) of its final pose.

        pivot (n, 2), alpha (n,), mid = pose after the turn (n, 3), end = final pose (n, 3).
        The swept value is exact wherever it is below min_clearance_m + (distance to the
        nearest obstacle left out), so the constraint it feeds is exact.
        """
        r = self.radii
        n = len(alpha)
        p_mid = to_world(mid, self.body)
        p_end = to_world(end, self.body)
        final = self._pose_terms(p_end, self.final_set)
        swept = np.minimum(np.minimum(final, self._pose_terms(p_mid, self.sweep_set)),
                           self.start_clearance)

        # turn: footprint points run on arcs about the pivot
        v0 = self.p0[None] - pivot[:, None]  # (n, 6, 2)
        rho = np.sqrt(np.sum(v0 * v0, axis=-1))
        a0 = v0 / np.maximum(rho, 1e-300)[..., None]
        a1 = rotate(a0, alpha[:, None])
        sign = np.where(alpha >= 0, 1.0, -1.0)
        centre = pivot[:, None]
        for k, (dx, dy) in enumerate(_WALL_DIRS):
            hit = in_arc(_WALL_DIRS[k], a0, a1, sign[:, None])
            extreme = centre[..., 0] * dx + centre[..., 1] * dy + rho  # max of p.dir on arc
            lim = (-self.arena.bounds[0], self.arena.bounds[2], -self.arena.bounds[1],
                   self.arena.bounds[3])[k]
            swept = np.minimum(swept, np.where(hit, lim - extreme - r, np.inf).min(-1))

        a, b = self.sweep_set
        if len(a):
            c3 = pivot[:, None, None]
            s3 = sign[:, None, None]
            d_pa = point_arc_interior_distance(a[None, None], c3, rho[..., None],
                                               a0[:, :, None], a1[:, :, None], s3)
            d_as = arc_segment_interior_distance(c3, rho[..., None], a0[:, :, None],
                                                 a1[:, :, None], s3, a[None, None], b[None, None])
            swept = np.minimum(swept, (np.minimum(d_pa, d_as) - r[:, None]).min((1, 2)))
            # obstacle vertices turn by -alpha about the pivot in the box's frame
            w0 = a[None] - pivot[:, None]  # (n, M, 2)
            rho_v = np.sqrt(np.sum(w0 * w0, axis=-1))
            b0 = w0 / np.maximum(rho_v, 1e-300)[..., None]
            b1 = rotate(b0, -alpha[:, None])
            d_vb = arc_segment_interior_distance(c3, rho_v[..., None], b0[:, :, None],
                                                 b1[:, :, None], -s3, self.box_a0[None, None],
                                                 self.box_b0[None, None])
            swept = np.minimum(swept, d_vb.reshape(n, -1).min(-1))

            # translation: footprint points run on segments p_mid -> p_end
            pm, pe = p_mid[:, :, None], p_end[:, :, None]
            cross_e = segments_cross(pm, pe, a[None, None], b[None, None])
            d_vp = point_segment_distance(a[None, None], pm, pe)
            d_tr = np.where(cross_e, 0.0, d_vp) - r[:, None]
            swept = np.minimum(swept, d_tr.min((1, 2)))
            shift = (end[:, :2] - mid[:, :2])[:, None]  # (n, 1, 2)
            cm = p_mid[:, :4]
            cross_v = segments_cross(a[None, :, None], (a[None] - shift)[:, :, None],
                                     cm[:, None], np.roll(cm, -1, axis=1)[:, None])
            swept = np.where(cross_v.any((1, 2)), np.minimum(swept, 0.0), swept)
        return swept, final
