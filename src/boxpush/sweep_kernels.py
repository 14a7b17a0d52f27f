"""Compiled loops of the step sweep (clearance.StepSweep): all but its transcendental functions.

numba compiles the arithmetic of StepSweep.evaluate, one loop over (move, point, edge)
instead of numpy's many calls on small arrays, whose fixed cost per call dominated. The
angles (arctan2) and arc-crossing angles (arccos) are computed between the two compiled
stages by boxpush.portable_math, whose bits are the same on every CPU (numpy's are not:
its SIMD kernels differ in the last bit between AVX2 and AVX-512 machines);
tests/test_clearance_equivalence.py checks every value against the numpy kernel kept in
tests/, which uses the same angle functions.

Each scalar expression is written in the order numpy's kernel evaluated it, and every
minimum and maximum follows numpy's rule (the second operand on ties, so the sign of a zero
is the same too; NaN propagates). No fast-math: LLVM neither reassociates nor fuses, so
IEEE 754 gives the same bits on every machine. The last minimum, over the sweep edges, runs
here too, edge by edge: numpy's minimum.reduce goes in its vector width's order, which
decided a zero's sign for a batch of one.
"""

from __future__ import annotations

import math
import traceback
import warnings
from pathlib import Path

import numpy as np
from numba import njit

TWO_PI = 2 * np.pi
INF = np.inf
# edge table columns: start (ax, ay), direction (ex, ey), 1 / |e|^2, 1 / |e|
AX, AY, EX, EY, IL2, IL = range(6)
# the four walls: the angle of the outward direction of each (as numpy's loop had them)
_WALL_ANGLES = (np.pi, 0.0, -np.pi / 2, np.pi / 2)


class _Compiled:
    """A function compiled by numba with its on-disk cache (no recompilation per process).

    Where no cache folder can be written, or numba's cache code fails on its files
    (truncated, overwritten: numba raises then), it compiles in memory instead, once per
    process, and says so in one warning; any other error is raised as it is.
    """

    def __init__(self, fn) -> None:
        self._fn = fn
        try:
            self._call = njit(cache=True, error_model="numpy")(fn)
            self._cached = True
        except RuntimeError:  # numba finds no writable cache folder
            self._call = njit(error_model="numpy")(fn)
            self._cached = False
        self.__doc__, self.__name__ = fn.__doc__, fn.__name__

    def __call__(self, *args):
        try:
            return self._call(*args)
        except Exception as error:
            if not (self._cached and _raised_in_numba_cache(error)):
                raise
            warnings.warn(f"boxpush: numba's cache of {self.__name__} cannot be used "
                          f"({type(error).__name__}: {error}); compiling without it. "
                          "Deleting its files (sweep_kernels.*.nbi, *.nbc in __pycache__ "
                          "beside boxpush's source, or in NUMBA_CACHE_DIR) rebuilds it.",
                          RuntimeWarning, stacklevel=2)
            self._call = njit(error_model="numpy")(self._fn)
            self._cached = False
            return self._call(*args)


def _raised_in_numba_cache(error: BaseException) -> bool:
    """True if the error comes from numba's cache code (reading or writing its files), not
    from compiling or running the function: only then does compiling without it help."""
    return any(Path(frame.f_code.co_filename).parts[-3:] == ("numba", "core", "caching.py")
               for frame, _ in traceback.walk_tb(error.__traceback__))


@njit(inline="always")
def _mn(a, b):
    """np.minimum(a, b) for floats: b on ties (so -0.0 vs 0.0 as numpy), NaN propagates."""
    return a if (a < b or a != a) else b


@njit(inline="always")
def _mx(a, b):
    """np.maximum(a, b) for floats, like _mn."""
    return a if (a > b or a != a) else b


@njit(inline="always")
def _point_segment_sq(wx, wy, ex, ey, inv_len2):
    """geometry.point_segment_sq for one point (relative to the segment's start)."""
    t = wx * ex
    dy = wy * ey
    t = t + dy
    t = t * inv_len2
    t = _mx(t, 0.0)
    t = _mn(t, 1.0)
    dy = t * ey
    dy = wy - dy
    t = t * ex
    t = wx - t
    t = t * t
    dy = dy * dy
    return t + dy


@njit(inline="always")
def _wall_distance(x, y, xmin, ymin, xmax, ymax):
    """geometry.wall_distance for one point."""
    return _mn(_mn(x - xmin, xmax - x), _mn(y - ymin, ymax - y))


@njit(inline="always")
def _inside(theta, theta0, sign, sweep, wrap):
    """True where angle theta lies on the arc from theta0 turning by sign * sweep."""
    x = (theta - theta0) * sign
    return (x >= 0 and x <= sweep) or x <= wrap


@njit(inline="always")
def _foot(cx, cy, ax, ay, ex, ey, inv_len2):
    """Foot of the perpendicular from (cx, cy) onto a -> a + e: (tau, fx, fy, h, orient),
    the foot direction the segment's left normal where the centre is on its line."""
    tau = ((cx - ax) * ex + (cy - ay) * ey) * inv_len2
    fx = (ax + tau * ex) - cx
    fy = (ay + tau * ey) - cy
    h = math.sqrt(fx * fx + fy * fy)
    if h <= 1e-12:
        fx = -ey
        fy = ex
    orient = 1.0 if fx * ey - fy * ex >= 0 else -1.0
    return tau, fx, fy, h, orient


@njit(inline="always")
def _ratio(h, rho):
    """The argument of the crossing angle arccos: min(h / max(rho, 1e-300), 1)."""
    return _mn(h / _mx(rho, 1e-300), 1.0)


@njit(inline="always")
def _arc_segment(rho, th0, sign, sweep, wrap, h, tau, thf, orient, inv_len, acos_ratio):
    """Interior arc-segment distance (clearance._arc_segment of numpy's kernel, one pair).

    The arc: radius rho from angle th0, turning by sign * sweep about a centre; the segment:
    its foot (tau, h, angle thf, orient) seen from that centre and 1 / its length;
    acos_ratio = arccos(_ratio(h, rho)). 0 where they cross, h - rho where the closest
    approach is interior to both, inf otherwise.
    """
    far = h >= rho
    xf = (thf - th0) * sign
    if xf < 0:
        xf = xf + TWO_PI
    gap = h - rho if (far and tau >= 0 and tau <= 1 and xf <= sweep) else INF
    ang = acos_ratio * (sign * orient)
    half = rho * rho - h * h
    half = _mx(half, 0.0)
    half = math.sqrt(half)
    half = half * inv_len
    x_hi = xf + ang
    x_lo = xf - ang
    t_hi = tau + half
    t_lo = tau - half
    top = sweep + TWO_PI
    hit = ((t_hi >= 0 and t_hi <= 1
            and ((x_hi >= 0 and x_hi <= sweep) or (x_hi >= TWO_PI and x_hi <= top)))
           or (t_lo >= 0 and t_lo <= 1
               and ((x_lo >= 0 and x_lo <= sweep) or (x_lo >= TWO_PI and x_lo <= top))))
    if hit and not far:
        gap = 0.0
    return gap


@_Compiled
def sweep_prepare(pivot, alpha, mid, end, c, s, p0, body, radii, bounds, final_edges,
                  sweep_edges, box_edges, consts, cull):
    """First stage: every term without an angle, and the arguments of the angles.

    pivot (n, 2), alpha (n,), mid and end (n, 3), c and s (n,) = cos, sin of mid's heading;
    p0 (K, 2) the footprint at the start pose, body (K, 2) and radii (K,) the footprint in
    the body frame; bounds (4,); edge tables (M, 6) (columns AX..IL); consts = (start
    clearance, L / 2, W / 2, min_clearance_m + 1e-9, body reach). Returns
      final (n,): clearance of the final pose (exact);
      swept (n,): the running swept minimum without the arcs' terms;
      best (M, n): the push terms per (sweep edge, move), inf where culled;
      mx, my (n, K): the footprint after the turn; rho (n, K): its radii about the pivot;
      pairs (P, 2): (sweep edge, move) pairs of the turn terms;
      pair_feet (P, 4): per pair, the edge's start vertex distance from the pivot and the
        edge's foot seen from it (tau, h, orient); box_feet (n, 4, 3): the box edges' feet
        (tau, h, orient) from each move's pivot (computed once, read by sweep_finish);
      at_y, at_x (n K + 2 P + 4 n,): arguments of one arctan2 call: the start footprint from the
        pivot, each pair's edge start vertex and edge foot from the pivot, and the box
        edges' feet from each move's pivot;
      ratio (6 P + 4 P,): arguments of one arccos call: each pair's arcs (point k) against
        the edge, then the vertex's arc against the four box edges.
    """
    n, K = alpha.shape[0], body.shape[0]
    M, Mf = sweep_edges.shape[0], final_edges.shape[0]
    xmin, ymin, xmax, ymax = bounds[0], bounds[1], bounds[2], bounds[3]
    start, hl, hw, thr, body_reach = consts[0], consts[1], consts[2], consts[3], consts[4]
    final = np.empty(n)
    swept = np.empty(n)
    mx = np.empty((n, K))
    my = np.empty((n, K))
    rho = np.empty((n, K))
    reach = np.empty(n)
    dtrans = np.empty(n)
    for i in range(n):
        cx, cy = mid[i, 0], mid[i, 1]
        tx, ty = end[i, 0] - cx, end[i, 1] - cy
        ci, si = c[i], s[i]
        cxf, cyf = cx + tx, cy + ty
        d = INF
        dm = INF
        for k in range(K):
            mxk = (cx + ci * body[k, 0]) - si * body[k, 1]
            myk = (cy + si * body[k, 0]) + ci * body[k, 1]
            mx[i, k], my[i, k] = mxk, myk
            x, y = mxk + tx, myk + ty
            w = _wall_distance(x, y, xmin, ymin, xmax, ymax) - radii[k]
            wm = _wall_distance(mxk, myk, xmin, ymin, xmax, ymax) - radii[k]
            # chains of minima over the points, as numpy's _row_min: (a0, a1), then a2...
            if k == 0:
                d, dm = w, wm
            else:
                d, dm = _mn(d, w), _mn(dm, wm)
        if Mf:
            dp = INF
            for k in range(K):
                x, y = mx[i, k] + tx, my[i, k] + ty
                sq = INF
                for m in range(Mf):
                    e = final_edges[m]
                    v = _point_segment_sq(x - e[AX], y - e[AY], e[EX], e[EY], e[IL2])
                    sq = v if m == 0 else _mn(sq, v)
                v = math.sqrt(sq) - radii[k]
                dp = v if k == 0 else _mn(dp, v)
            d = _mn(d, dp)
            g = INF
            for m in range(Mf):
                e = final_edges[m]
                vx, vy = e[AX] - cxf, e[AY] - cyf
                gu = vx * ci
                gu = gu + vy * si
                gu = abs(gu) - hl
                gu = _mx(gu, 0.0)
                gv = vy * ci
                gv = gv - vx * si
                gv = abs(gv) - hw
                gv = _mx(gv, 0.0)
                q = gu * gu + gv * gv
                g = q if m == 0 else _mn(g, q)
            d = _mn(d, math.sqrt(g))
        final[i] = d
        swept[i] = _mn(_mn(d, dm), start)
        px, py = pivot[i, 0], pivot[i, 1]
        r_max = INF
        for k in range(K):
            dx0, dy0 = p0[k, 0] - px, p0[k, 1] - py
            rho[i, k] = math.sqrt(dx0 * dx0 + dy0 * dy0)
            v = rho[i, k] + radii[k]
            r_max = v if k == 0 else _mx(r_max, v)
        reach[i] = r_max
        dtrans[i] = math.sqrt(tx * tx + ty * ty)

    # the (edge, move) pairs a cheap bound cannot place farther than min_clearance_m apart
    near_turn = np.ones((M, n), dtype=np.bool_)
    near_push = np.ones((M, n), dtype=np.bool_)
    if cull:
        for m in range(M):
            e = sweep_edges[m]
            for i in range(n):
                dt = math.sqrt(_point_segment_sq(pivot[i, 0] - e[AX], pivot[i, 1] - e[AY],
                                                 e[EX], e[EY], e[IL2]))
                near_turn[m, i] = dt - reach[i] <= thr
                dp = math.sqrt(_point_segment_sq(mid[i, 0] - e[AX], mid[i, 1] - e[AY],
                                                 e[EX], e[EY], e[IL2]))
                near_push[m, i] = dp - (body_reach + dtrans[i]) <= thr

    # push terms: the translation, in the box's frame and the points' straight paths
    best = np.full((M, n), INF)
    for m in range(M):
        e = sweep_edges[m]
        ax, ay, ex, ey = e[AX], e[AY], e[EX], e[EY]
        for i in range(n):
            if not near_push[m, i]:
                continue
            cq, sq = c[i], s[i]
            tk, tyk = end[i, 0] - mid[i, 0], end[i, 1] - mid[i, 1]
            vx, vy = ax - mid[i, 0], ay - mid[i, 1]
            u = vx * cq + vy * sq
            gu = _mx(_mx((u - dtrans[i]) - hl, -hl - u), 0.0)
            gv = _mx(abs(vy * cq - vx * sq) - hw, 0.0)
            vals = math.sqrt(gu * gu + gv * gv)
            inv = 1.0 / (tk * ey - tyk * ex)
            il2 = 1.0 / _mx(tk * tk + tyk * tyk, 1e-300)
            cross = INF
            rob = INF
            for k in range(K):
                qx, qy = ax - mx[i, k], ay - my[i, k]
                t = (qx * ey - qy * ex) * inv
                w = (qx * tyk - qy * tk) * inv
                v = -radii[k] if (t >= 0 and t <= 1 and w >= 0 and w <= 1) else INF
                cross = v if k == 0 else _mn(cross, v)
                if k >= 4:  # the vertex against the robots' paths
                    v = math.sqrt(_point_segment_sq(qx, qy, tk, tyk, il2)) - radii[k]
                    rob = v if k == 4 else _mn(rob, v)
            vals = _mn(vals, cross)
            vals = _mn(vals, rob)
            best[m, i] = vals

    # turn pairs and the arguments of their angles
    P = 0
    for m in range(M):
        for i in range(n):
            if near_turn[m, i]:
                P += 1
    pairs = np.empty((P, 2), dtype=np.int64)
    at_y = np.empty(n * K + 2 * P + 4 * n)
    at_x = np.empty(n * K + 2 * P + 4 * n)
    ratio = np.empty(K * P + 4 * P)
    box_feet = np.empty((n, 4, 3))  # (tau, h, orient) of each box edge from each pivot
    pair_feet = np.empty((P, 4))  # (dv, tau, h, orient): vertex distance, edge foot
    for i in range(n):
        for k in range(K):
            at_y[i * K + k] = p0[k, 1] - pivot[i, 1]
            at_x[i * K + k] = p0[k, 0] - pivot[i, 0]
        for j in range(4):
            b = box_edges[j]
            tau, fx, fy, h, orient = _foot(pivot[i, 0], pivot[i, 1], b[AX], b[AY], b[EX],
                                           b[EY], b[IL2])
            box_feet[i, j, 0], box_feet[i, j, 1], box_feet[i, j, 2] = tau, h, orient
            at_y[n * K + 2 * P + 4 * i + j] = fy
            at_x[n * K + 2 * P + 4 * i + j] = fx
    p = 0
    for m in range(M):
        e = sweep_edges[m]
        for i in range(n):
            if not near_turn[m, i]:
                continue
            pairs[p, 0], pairs[p, 1] = m, i
            px, py = pivot[i, 0], pivot[i, 1]
            vx, vy = e[AX] - px, e[AY] - py
            at_y[n * K + p], at_x[n * K + p] = vy, vx
            tau, fx, fy, h, orient = _foot(px, py, e[AX], e[AY], e[EX], e[EY], e[IL2])
            at_y[n * K + P + p], at_x[n * K + P + p] = fy, fx
            for k in range(K):
                ratio[K * p + k] = _ratio(h, rho[i, k])
            dv = math.sqrt(vx * vx + vy * vy)
            pair_feet[p, 0], pair_feet[p, 1], pair_feet[p, 2], pair_feet[p, 3] = (
                dv, tau, h, orient)
            for j in range(4):
                ratio[K * P + 4 * p + j] = _ratio(box_feet[i, j, 1], dv)
            p += 1
    return final, swept, best, mx, my, rho, pairs, pair_feet, box_feet, at_y, at_x, ratio


@_Compiled
def sweep_finish(pivot, alpha, radii, bounds, sweep_edges, box_edges, swept, best, mx, my,
                 rho, pairs, pair_feet, box_feet, theta, acos):
    """Second stage: the turn's terms, given theta = arctan2(at_y, at_x) and acos =
    arccos(ratio) of sweep_prepare's outputs. Returns the swept minimum (n,), with the
    walls' arc terms and the least term over the sweep edges, and the least term per
    (sweep edge, move) (M, n)."""
    n, K = alpha.shape[0], rho.shape[1]
    M, P = sweep_edges.shape[0], pairs.shape[0]
    xmin, ymin, xmax, ymax = bounds[0], bounds[1], bounds[2], bounds[3]
    out = swept.copy()
    # the walls against each footprint point's arc: where the arc passes the wall's
    # outward direction, its extreme point is that far beyond the wall
    for i in range(n):
        a = alpha[i]
        sign = 1.0 if a >= 0 else -1.0
        sweep = abs(a)
        wrap = sweep - TWO_PI
        px, py = pivot[i, 0], pivot[i, 1]
        for wall in range(4):
            theta_w = _WALL_ANGLES[wall]
            row = INF
            for k in range(K):
                r = rho[i, k]
                if wall == 0:
                    extreme = xmin - (px - r)
                elif wall == 1:
                    extreme = (px + r) - xmax
                elif wall == 2:
                    extreme = ymin - (py - r)
                else:
                    extreme = (py + r) - ymax
                v = (-extreme - radii[k]) if _inside(theta_w, theta[i * K + k], sign, sweep,
                                                     wrap) else INF
                row = v if k == 0 else _mn(row, v)
            out[i] = _mn(out[i], row)
    if M == 0:
        return out, best
    for p in range(P):
        m, i = pairs[p, 0], pairs[p, 1]
        e = sweep_edges[m]
        ax, ay, ex, ey, il2, il = e[AX], e[AY], e[EX], e[EY], e[IL2], e[IL]
        a = alpha[i]
        sign = 1.0 if a >= 0 else -1.0
        sweep = abs(a)
        wrap = sweep - TWO_PI
        px, py = pivot[i, 0], pivot[i, 1]
        dv, tau, h, orient = pair_feet[p, 0], pair_feet[p, 1], pair_feet[p, 2], pair_feet[p, 3]
        thv = theta[n * K + p]
        thf = theta[n * K + P + p]
        vals = INF
        for k in range(K):
            r, th0 = rho[i, k], theta[i * K + k]
            # the arc's end point (after the turn), the edge's start vertex against the arc,
            # and the arc against the edge's interior
            d_mid = math.sqrt(_point_segment_sq(mx[i, k] - ax, my[i, k] - ay, ex, ey, il2))
            d_pa = abs(dv - r)
            if not _inside(thv, th0, sign, sweep, wrap):
                d_pa = INF
            d_as = _arc_segment(r, th0, sign, sweep, wrap, h, tau, thf, orient, il,
                                acos[K * p + k])
            v = _mn(d_mid, _mn(d_pa, d_as)) - radii[k]
            vals = v if k == 0 else _mn(vals, v)
        # the vertex turns by -alpha about the pivot relative to the box: its arc against
        # the four box edges at the start pose
        vb = INF
        for j in range(4):
            v = _arc_segment(dv, thv, -sign, sweep, wrap, box_feet[i, j, 1], box_feet[i, j, 0],
                             theta[n * K + 2 * P + 4 * i + j], box_feet[i, j, 2],
                             box_edges[j, IL], acos[K * P + 4 * p + j])
            vb = v if j == 0 else _mn(vb, v)
        best[m, i] = _mn(_mn(vals, vb), best[m, i])
    # the least term over the sweep edges, edge by edge in a fixed order (numpy's
    # minimum.reduce runs in the vector width's order, which decided a zero's sign)
    for i in range(n):
        v = best[0, i]
        for m in range(1, M):
            v = _mn(v, best[m, i])
        out[i] = _mn(out[i], v)
    return out, best
