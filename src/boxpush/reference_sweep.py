"""A frozen oracle: the step-sweep kernel in plain numpy, as it was before the compiled kernels
(commit 953adcc). tests/test_clearance_equivalence.py and benchmarks/evaluate.py compare the
live kernel (boxpush.clearance, boxpush.sweep_kernels) with it, bit for bit and for speed;
nothing else uses it. The static pose_clearance and the edge selection (_cull), which the
compiled kernels did not change, are the package's own. Kept as it was: do not edit."""

# ruff: noqa
from __future__ import annotations

import numpy as np

from boxpush import portable_math as pm  # the angles: the package's portable ones (were numpy's)

from boxpush.arena import Arena
from boxpush.clearance import StepSweep as _LiveSweep
from boxpush.clearance import pose_clearance  # the static kernel: not what is compared here
from boxpush.geometry import wall_distance
from boxpush.kinematics import body_points, to_world
from boxpush.params import ModelParams

def point_segment_sq(wx, wy, ex, ey, inv_len2):
    """boxpush.geometry.point_segment_sq as it was (np.clip, fresh temporaries)."""
    t = np.clip((wx * ex + wy * ey) * inv_len2, 0.0, 1.0)
    dx, dy = wx - t * ex, wy - t * ey
    return dx * dx + dy * dy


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
    x = sign * (theta - theta0)
    return ((x >= 0) & (x <= sweep)) | (x <= sweep_wrap)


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
    far = h >= rho
    # position of the foot along the arc's turn, in [0, 2 pi): on the arc iff <= sweep
    xf = sign * (thf - th0)
    xf = np.where(xf < 0, xf + 2 * np.pi, xf)
    gap = np.where(far & seg["on_seg"] & (xf <= sweep), h - rho, np.inf)
    # the crossing points sit at +-ang from the foot: positions in [-pi, 3 pi), on the arc
    # iff in [0, sweep] or [2 pi, 2 pi + sweep]
    ang = (sign * orient) * pm.arccos(np.minimum(h / np.maximum(rho, 1e-300), 1.0))
    half = np.sqrt(np.maximum(rho * rho - h * h, 0.0)) * seg["inv_len"]
    x_hi, x_lo = xf + ang, xf - ang
    t_hi, t_lo = tau + half, tau - half
    top = sweep + 2 * np.pi
    hit = (((t_hi >= 0) & (t_hi <= 1)
            & (((x_hi >= 0) & (x_hi <= sweep)) | ((x_hi >= 2 * np.pi) & (x_hi <= top))))
           | ((t_lo >= 0) & (t_lo <= 1)
              & (((x_lo >= 0) & (x_lo <= sweep)) | ((x_lo >= 2 * np.pi) & (x_lo <= top)))))
    return np.where(~far & hit, 0.0, gap)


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
    return {"tau": tau, "h": h, "th_foot": pm.arctan2(fy, fx), "orient": orient,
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

    _cull = _LiveSweep._cull  # the edge selection (unchanged by the speed work)

    def _pose_terms(self, x: np.ndarray, y: np.ndarray, cx: np.ndarray, cy: np.ndarray,
                    c: np.ndarray, s: np.ndarray, es: _EdgeSet) -> np.ndarray:
        """Least distance at poses without the overlap test: points x, y (n, K) -> (n,).

        Footprint points against the walls and obstacle edges, and obstacle vertices
        against the box rectangle (in the box frame: centre cx, cy (n,), heading cos c,
        sin s).
        """
        r = self.radii
        d = (wall_distance(x, y, self.arena.bounds) - r).min(-1)
        if es.size:
            ax, ay, ex, ey = es.ax[..., None], es.ay[..., None], es.ex[..., None], es.ey[..., None]
            sq = point_segment_sq(x - ax, y - ay, ex, ey, es.inv_len2[..., None])  # (M, n, K)
            dp = np.sqrt(sq.min(0)) - r
            d = np.minimum(d, dp.min(-1))
            vx, vy = es.ax - cx, es.ay - cy  # obstacle vertices relative to the centre (M, n)
            gu = np.maximum(np.abs(vx * c + vy * s) - self.params.box_length_m / 2, 0.0)
            gv = np.maximum(np.abs(vy * c - vx * s) - self.params.box_width_m / 2, 0.0)
            d = np.minimum(d, np.sqrt((gu * gu + gv * gv).min(0)))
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
        c, s = pm.cos(mid[:, 2]), pm.sin(mid[:, 2])  # (n,)
        cx, cy = mid[:, 0], mid[:, 1]
        tx, ty = end[:, 0] - cx, end[:, 1] - cy  # translation
        mx = cx[:, None] + c[:, None] * bu - s[:, None] * bv  # footprint after the turn (n, K)
        my = cy[:, None] + s[:, None] * bu + c[:, None] * bv
        final = self._pose_terms(mx + tx[:, None], my + ty[:, None], cx + tx, cy + ty, c, s,
                                 self.final_edges)
        mid_walls = (wall_distance(mx, my, self.arena.bounds) - r).min(-1)
        swept = np.minimum(np.minimum(final, mid_walls), self.start_clearance)

        # turn: footprint point k runs on an arc about the pivot from angle th0[k]
        px, py = pivot[:, 0], pivot[:, 1]
        dx0, dy0 = self.p0[:, 0] - px[:, None], self.p0[:, 1] - py[:, None]  # (n, K)
        rho = np.sqrt(dx0 * dx0 + dy0 * dy0)
        th0 = pm.arctan2(dy0, dx0)
        sign = np.where(alpha >= 0, 1.0, -1.0)[:, None]
        sweep = np.abs(alpha)[:, None]
        wrap = sweep - 2 * np.pi
        pxk, pyk = px[:, None], py[:, None]
        for theta, extreme in ((np.pi, xmin - (pxk - rho)), (0.0, (pxk + rho) - xmax),
                               (-np.pi / 2, ymin - (pyk - rho)), (np.pi / 2, (pyk + rho) - ymax)):
            hit = _inside(theta, th0, sign, sweep, wrap)
            swept = np.minimum(swept, np.where(hit, -extreme - r, np.inf).min(-1))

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
            near_turn = self._edge_distance(px, py) - (rho + r).max(-1) <= thr
            near_push = self._edge_distance(cx, cy) - (self._body_reach + d) <= thr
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
            d_mid = np.sqrt(point_segment_sq(mx[ni] - ax, my[ni] - ay, ex, ey, il2))
            # the edge's start vertex seen from the pivot, against the footprint's arcs
            vx, vy = ax - pxp, ay - pyp
            dv = np.sqrt(vx * vx + vy * vy)
            thv = pm.arctan2(vy, vx)
            d_pa = np.where(_inside(thv, th_p, sg, sw, wr), np.abs(dv - rho_p), np.inf)
            seg = _segment_data(pxp, pyp, ax, ay, ex, ey, il2, il)
            d_as = _arc_segment(rho_p, th_p, sg, sw, wr, seg)
            vals = (np.minimum(d_mid, np.minimum(d_pa, d_as)) - r).min(-1)
            # the vertex turns by -alpha about the pivot relative to the box: its arc
            # against the four box edges at the start pose (P, 4)
            be = self.box_edges
            bseg = _segment_data(pxp, pyp, be.ax[:, 0], be.ay[:, 0], be.ex[:, 0], be.ey[:, 0],
                                 be.inv_len2[:, 0], be.inv_len[:, 0])
            d_vb = _arc_segment(dv, thv, -sg, sw, wr, bseg)
            best[si, ni] = np.minimum(vals, d_vb.min(-1))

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
            qx, qy = ax - mx[nj], ay - my[nj]
            with np.errstate(divide="ignore", invalid="ignore"):
                inv = 1.0 / (tk * ey - tyk * ex)
                t = (qx * ey - qy * ex) * inv
                w = (qx * tyk - qy * tk) * inv
            crossed = (t >= 0) & (t <= 1) & (w >= 0) & (w <= 1)
            # a crossing is a contact: the point's disc radius deep (0 for a box corner)
            vals = np.minimum(vals, np.where(crossed, -r, np.inf).min(-1))
            # the vertex against the robots' paths
            # (robot centre after the turn -> vertex) against the robot's path (Q, 2)
            sq = point_segment_sq(qx[:, 4:], qy[:, 4:], tk, tyk,
                                  1.0 / np.maximum(tk * tk + tyk * tyk, 1e-300))
            vals = np.minimum(vals, (np.sqrt(sq) - r[4:]).min(-1))
            best[sj, nj] = np.minimum(best[sj, nj], vals)
        if not len(best):
            return swept, final
        # edge by edge in a fixed order, as the package now does (numpy's best.min(0) runs in
        # its vector width's order, which decides a zero's sign for a batch of one)
        least = best[0]
        for row in best[1:]:
            least = np.minimum(least, row)
        return np.minimum(swept, least), final

    def _edge_distance(self, qx: np.ndarray, qy: np.ndarray) -> np.ndarray:
        """Distance from points (n,) to each sweep-set edge -> (M, n)."""
        es = self.sweep_edges
        return np.sqrt(point_segment_sq(qx - es.ax, qy - es.ay, es.ex, es.ey, es.inv_len2))
