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
    convex_overlap,
    point_in_convex,
    point_segment_distance,
    point_segment_sq,
    wall_distance,
)
from .kinematics import body_points, to_world
from .params import ModelParams

_WALL_DIRS = np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])
# [m] a term is skipped only when its lower bound exceeds the running minimum by this:
# far above the rounding of any term (1e-14 m in a 60 m arena), so none that could be the
# minimum is ever skipped
_PRUNE_TOL = 1e-6


def _row_min(a: np.ndarray) -> np.ndarray:
    """a.min(-1) for a short last axis (K <= 6 here), as a chain of np.minimum over its
    columns, in order: numpy's reduction along a short last axis costs several times more.
    The values are the same, zeros' signs included (both run the same sequence of pairwise
    minima; tests/test_clearance_equivalence.py checks every pattern of signed zeros)."""
    out = np.minimum(a[..., 0], a[..., 1])
    for k in range(2, a.shape[-1]):
        np.minimum(out, a[..., k], out=out)
    return out


def _row_max(a: np.ndarray) -> np.ndarray:
    """a.max(-1) for a short last axis, like _row_min."""
    out = np.maximum(a[..., 0], a[..., 1])
    for k in range(2, a.shape[-1]):
        np.maximum(out, a[..., k], out=out)
    return out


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
    """Edges a -> a + e (obstacle edges, or the box's), as coordinate columns (M, 1)."""

    def __init__(self, a: np.ndarray, b: np.ndarray) -> None:
        # (M, 1) columns: the edge axis leads every array built from them
        self.ax, self.ay = a[:, 0:1].copy(), a[:, 1:2].copy()
        self.ex, self.ey = b[:, 0:1] - a[:, 0:1], b[:, 1:2] - a[:, 1:2]
        len2 = self.ex**2 + self.ey**2
        self.inv_len2 = 1.0 / np.where(len2 > 0, len2, 1.0)
        self.inv_len = np.sqrt(self.inv_len2)
        self.size = len(a)

    @classmethod
    def of_polygons(cls, polys: list[np.ndarray]) -> _EdgeSet:
        if not polys:
            return cls(np.zeros((0, 2)), np.zeros((0, 2)))
        return cls(np.vstack(polys), np.vstack([np.roll(o, -1, axis=0) for o in polys]))


def _inside(theta: np.ndarray, theta0: np.ndarray, sign: np.ndarray, sweep: np.ndarray,
            sweep_wrap: np.ndarray) -> np.ndarray:
    """True where angle theta lies on the arc from theta0 turning by sign * sweep.

    sweep = |turn| <= pi/2 and sweep_wrap = sweep - 2 pi; angles are atan2 values, so the
    signed difference lies in (-2 pi, 2 pi) and one wrap-around test suffices.
    """
    x = theta - theta0
    x *= sign
    out = x >= 0
    out &= x <= sweep
    out |= x <= sweep_wrap
    return out


def _arc_segment(rho: np.ndarray, th0: np.ndarray, sign: np.ndarray, sweep: np.ndarray,
                 sweep_wrap: np.ndarray, seg: dict[str, np.ndarray]) -> np.ndarray:
    """Interior arc-segment distance, from the angles of the arc and of the segment's foot.

    Arcs of radius rho starting at angle th0, turning by sign * sweep about a centre; the
    segment data ``seg`` (see _segment_data) is relative to that centre: param tau of the
    foot of the perpendicular, its distance h, its angle th_foot, orient = +-1 (is the
    segment's direction counter-clockwise of the foot direction), and inv_len. All arrays
    broadcast together, e.g. arcs (P, K) against one segment each (P, 1), or one arc each
    (P, 1) against four segments (P, 4). Returns 0 where they cross, h - rho where the
    closest approach is interior to both, inf otherwise.
    """
    h, tau, thf, orient = seg["h"], seg["tau"], seg["th_foot"], seg["orient"]
    # in place on its own temporaries, the same operations in the same order as written in
    # the comments (each temporary has the broadcast shape)
    far = h >= rho
    # position of the foot along the arc's turn, in [0, 2 pi): on the arc iff <= sweep
    xf = thf - th0
    xf *= sign  # xf = sign (thf - th0)
    xf = np.where(xf < 0, xf + 2 * np.pi, xf)  # (a masked add is slower)
    gap = np.where(far & seg["on_seg"] & (xf <= sweep), h - rho, np.inf)
    # the crossing points sit at +-ang from the foot: positions in [-pi, 3 pi), on the arc
    # iff in [0, sweep] or [2 pi, 2 pi + sweep]
    ang = h / np.maximum(rho, 1e-300)
    np.minimum(ang, 1.0, out=ang)
    np.arccos(ang, out=ang)
    ang *= sign * orient  # ang = (sign orient) arccos(min(h / max(rho, 1e-300), 1))
    half = rho * rho - h * h
    np.maximum(half, 0.0, out=half)
    np.sqrt(half, out=half)
    half *= seg["inv_len"]  # half = sqrt(max(rho^2 - h^2, 0)) inv_len
    x_hi = xf + ang
    x_lo = np.subtract(xf, ang, out=xf)
    t_hi = tau + half
    t_lo = np.subtract(tau, half, out=half)
    top = sweep + 2 * np.pi
    hit = (((t_hi >= 0) & (t_hi <= 1)
            & (((x_hi >= 0) & (x_hi <= sweep)) | ((x_hi >= 2 * np.pi) & (x_hi <= top))))
           | ((t_lo >= 0) & (t_lo <= 1)
              & (((x_lo >= 0) & (x_lo <= sweep)) | ((x_lo >= 2 * np.pi) & (x_lo <= top)))))
    hit &= ~far
    np.copyto(gap, 0.0, where=hit)  # 0 where ~far & hit, else gap
    return gap


def _segment_data(cx: np.ndarray, cy: np.ndarray, ax: np.ndarray, ay: np.ndarray,
                  ex: np.ndarray, ey: np.ndarray, inv_len2: np.ndarray,
                  inv_len: np.ndarray) -> dict[str, np.ndarray]:
    """Foot of the perpendicular from centres (cx, cy) onto segments a -> a + e.

    All arguments broadcast together; every returned array has the broadcast shape.
    """
    tau = ((cx - ax) * ex + (cy - ay) * ey) * inv_len2
    fx = ax + tau * ex - cx
    fy = ay + tau * ey - cy
    h = np.sqrt(fx * fx + fy * fy)
    # centre on the segment's line: the foot direction is the left normal of the segment
    on_line = h <= 1e-12
    fx = np.where(on_line, -ey, fx)
    fy = np.where(on_line, ex, fy)
    orient = np.where(fx * ey - fy * ex >= 0, 1.0, -1.0)
    return {"tau": tau, "h": h, "th_foot": np.arctan2(fy, fx), "orient": orient,
            "on_seg": (tau >= 0) & (tau <= 1), "inv_len": inv_len}


class StepSweep:
    """Swept and final clearance of many candidate moves from one pose, as arrays.

    Built once per step. Obstacles that no move from this pose can bring within
    ``min_clearance_m`` are left out of the sweep test, and those that can never be the
    nearest one at the final pose are left out of its clearance: both cuts are exact
    (see ``_cull``), they only save work. The kernels work on separate x and y arrays so
    every operation runs over contiguous memory.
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
        self._body_reach = float(np.max(np.hypot(*self.body.T) + self.radii))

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

    def _pose_terms(self, x: np.ndarray, y: np.ndarray, cx: np.ndarray, cy: np.ndarray,
                    c: np.ndarray, s: np.ndarray, es: _EdgeSet) -> np.ndarray:
        """Least distance at poses without the overlap test: points x, y (n, K) -> (n,).

        Footprint points against the walls and obstacle edges, and obstacle vertices
        against the box rectangle (in the box frame: centre cx, cy (n,), heading cos c,
        sin s).
        """
        r = self.radii
        d = _row_min(wall_distance(x, y, self.arena.bounds) - r)
        if es.size:
            # every point against every edge, the points flattened: (M, n K)
            xf, yf = x.reshape(1, -1), y.reshape(1, -1)
            sq = point_segment_sq(xf - es.ax, yf - es.ay, es.ex, es.ey, es.inv_len2)
            dp = np.sqrt(sq.min(0)).reshape(x.shape) - r
            d = np.minimum(d, _row_min(dp))
            vx, vy = es.ax - cx, es.ay - cy  # obstacle vertices relative to the centre (M, n)
            # in place: gu = max(|vx c + vy s| - L / 2, 0), gv = max(|vy c - vx s| - W / 2, 0)
            gu = vx * c
            gu += vy * s
            np.abs(gu, out=gu)
            gu -= self.params.box_length_m / 2
            np.maximum(gu, 0.0, out=gu)
            gv = vy * c
            gv -= vx * s
            np.abs(gv, out=gv)
            gv -= self.params.box_width_m / 2
            np.maximum(gv, 0.0, out=gv)
            gu *= gu
            gv *= gv
            gu += gv
            d = np.minimum(d, np.sqrt(gu.min(0)))
        return d

    def evaluate(self, pivot: np.ndarray, alpha: np.ndarray, mid: np.ndarray,
                 end: np.ndarray, cull: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Swept clearance (n,) of each move and the clearance (n,) of its final pose.

        pivot (n, 2), alpha (n,), mid = pose after the turn (n, 3), end = final pose (n, 3).
        The swept terms are computed for (obstacle edge, move) pairs that a cheap bound
        cannot place farther than min_clearance_m apart (all pairs with ``cull=False``), so
        the swept value is exact wherever it is below min_clearance_m and above it
        otherwise: the constraint it feeds is exact. The final-pose clearance is always
        exact.
        """
        p, r = self.params, self.radii
        hl, hw = p.box_length_m / 2, p.box_width_m / 2
        bu, bv = self.body[:, 0], self.body[:, 1]
        xmin, ymin, xmax, ymax = self.arena.bounds
        c, s = np.cos(mid[:, 2]), np.sin(mid[:, 2])  # (n,)
        cx, cy = mid[:, 0], mid[:, 1]
        tx, ty = end[:, 0] - cx, end[:, 1] - cy  # translation
        mx = cx[:, None] + c[:, None] * bu - s[:, None] * bv  # footprint after the turn (n, K)
        my = cy[:, None] + s[:, None] * bu + c[:, None] * bv
        final = self._pose_terms(mx + tx[:, None], my + ty[:, None], cx + tx, cy + ty, c, s,
                                 self.final_edges)
        mid_walls = _row_min(wall_distance(mx, my, self.arena.bounds) - r)
        swept = np.minimum(np.minimum(final, mid_walls), self.start_clearance)

        # turn: footprint point k runs on an arc about the pivot from angle th0[k]
        px, py = pivot[:, 0], pivot[:, 1]
        dx0, dy0 = self.p0[:, 0] - px[:, None], self.p0[:, 1] - py[:, None]  # (n, K)
        rho = np.sqrt(dx0 * dx0 + dy0 * dy0)
        th0 = np.arctan2(dy0, dx0)
        sign = np.where(alpha >= 0, 1.0, -1.0)[:, None]
        sweep = np.abs(alpha)[:, None]
        wrap = sweep - 2 * np.pi
        pxk, pyk = px[:, None], py[:, None]
        turn_reach = _row_max(rho + r)  # the turn keeps the footprint within this of the pivot
        for theta, room, extreme in (
                (np.pi, lambda: px - turn_reach - xmin, lambda: xmin - (pxk - rho)),
                (0.0, lambda: xmax - (px + turn_reach), lambda: (pxk + rho) - xmax),
                (-np.pi / 2, lambda: py - turn_reach - ymin, lambda: ymin - (pyk - rho)),
                (np.pi / 2, lambda: ymax - (py + turn_reach), lambda: (pyk + rho) - ymax)):
            # a wall farther than every move's running minimum cannot lower it: skipped
            # (the margin dwarfs rounding), so the minimum is the same as with the term
            if np.all(room() > swept + _PRUNE_TOL):
                continue
            hit = _inside(theta, th0, sign, sweep, wrap)
            swept = np.minimum(swept, _row_min(np.where(hit, -extreme() - r, np.inf)))

        es = self.sweep_edges
        if not es.size:
            return swept, final
        n = len(alpha)
        d = np.sqrt(tx * tx + ty * ty)
        best = np.full((es.size, n), np.inf)  # least swept term per (edge, move)
        if cull:
            # the turn keeps the footprint within max(rho + r) of the pivot, the translation
            # within body_reach + d of the centre after the turn
            thr = p.min_clearance_m + 1e-9
            dist = self._edge_distance(np.concatenate([px, cx]), np.concatenate([py, cy]))
            near_turn = dist[:, :n] - turn_reach <= thr
            near_push = dist[:, n:] - (self._body_reach + d) <= thr
        else:
            near_turn = near_push = np.ones((es.size, n), dtype=bool)

        si, ni = np.nonzero(near_turn)
        if len(si):
            ax, ay, ex, ey = es.ax[si], es.ay[si], es.ex[si], es.ey[si]  # (P, 1)
            il2, il = es.inv_len2[si], es.inv_len[si]
            rho_p, th_p = rho[ni], th0[ni]  # (P, K)
            sg, sw, wr = sign[ni], sweep[ni], wrap[ni]  # (P, 1)
            pxp, pyp = px[ni, None], py[ni, None]  # (P, 1)
            # footprint after the turn against the edge (the arcs' end points)
            wx, wy = mx[ni], my[ni]  # gathered copies, made relative in place
            wx -= ax
            wy -= ay
            d_mid = np.sqrt(point_segment_sq(wx, wy, ex, ey, il2))
            # the edge's start vertex seen from the pivot, against the footprint's arcs
            vx, vy = ax - pxp, ay - pyp
            dv = np.sqrt(vx * vx + vy * vy)
            thv = np.arctan2(vy, vx)
            d_pa = dv - rho_p
            np.abs(d_pa, out=d_pa)
            np.copyto(d_pa, np.inf, where=~_inside(thv, th_p, sg, sw, wr))
            seg = _segment_data(pxp, pyp, ax, ay, ex, ey, il2, il)
            d_as = _arc_segment(rho_p, th_p, sg, sw, wr, seg)
            # vals = (min(d_mid, min(d_pa, d_as)) - r).min(-1), in place
            np.minimum(d_pa, d_as, out=d_as)
            np.minimum(d_mid, d_as, out=d_as)
            d_as -= r
            vals = _row_min(d_as)
            # the vertex turns by -alpha about the pivot relative to the box: its arc
            # against the four box edges at the start pose (P, 4)
            # (the segment data depend on the pivot only: computed once per move)
            be = self.box_edges
            bseg = _segment_data(px[:, None], py[:, None], be.ax[:, 0], be.ay[:, 0],
                                 be.ex[:, 0], be.ey[:, 0], be.inv_len2[:, 0], be.inv_len[:, 0])
            bseg = {k: v if k == "inv_len" else v[ni] for k, v in bseg.items()}
            d_vb = _arc_segment(dv, thv, -sg, sw, wr, bseg)
            best[si, ni] = np.minimum(vals, _row_min(d_vb))

        sj, nj = np.nonzero(near_push)
        if len(sj):
            ax, ay, ex, ey = es.ax[sj], es.ay[sj], es.ex[sj], es.ey[sj]  # (Q, 1)
            cq, sq = c[nj, None], s[nj, None]
            dq = d[nj, None]
            # the edge's start vertex against the box rectangle: in the box's frame it moves
            # straight back by d, so the least distance is a gap between intervals
            vx, vy = ax - cx[nj, None], ay - cy[nj, None]
            u = vx * cq + vy * sq
            gu = np.maximum(np.maximum(u - dq - hl, -hl - u), 0.0)
            gv = np.maximum(np.abs(vy * cq - vx * sq) - hw, 0.0)
            vals = np.sqrt(gu * gu + gv * gv)[:, 0]
            # footprint points' straight paths crossing the edge (Q, K)
            tk, tyk = tx[nj, None], ty[nj, None]
            qx, qy = mx[nj], my[nj]  # gathered copies: qx = ax - mx[nj], in place
            np.subtract(ax, qx, out=qx)
            np.subtract(ay, qy, out=qy)
            with np.errstate(divide="ignore", invalid="ignore"):
                inv = 1.0 / (tk * ey - tyk * ex)
                # t = (qx ey - qy ex) inv, w = (qx tyk - qy tk) inv, in place
                t = qx * ey
                b = qy * ex
                t -= b
                t *= inv
                w = qx * tyk
                w -= np.multiply(qy, tk, out=b)
                w *= inv
            crossed = t >= 0
            crossed &= t <= 1
            crossed &= w >= 0
            crossed &= w <= 1
            # a crossing is a contact: the point's disc radius deep (0 for a box corner)
            vals = np.minimum(vals, _row_min(np.where(crossed, -r, np.inf)))
            # the vertex against the robots' paths
            # (robot centre after the turn -> vertex) against the robot's path (Q, 2)
            sq = point_segment_sq(qx[:, 4:], qy[:, 4:], tk, tyk,
                                  1.0 / np.maximum(tk * tk + tyk * tyk, 1e-300))
            vals = np.minimum(vals, _row_min(np.sqrt(sq) - r[4:]))
            best[sj, nj] = np.minimum(best[sj, nj], vals)
        return np.minimum(swept, best.min(0)), final

    def _edge_distance(self, qx: np.ndarray, qy: np.ndarray) -> np.ndarray:
        """Distance from points (n,) to each sweep-set edge -> (M, n)."""
        es = self.sweep_edges
        return np.sqrt(point_segment_sq(qx - es.ax, qy - es.ay, es.ex, es.ey, es.inv_len2))
