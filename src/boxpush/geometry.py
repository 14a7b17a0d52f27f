"""Vectorised 2-D distance kernels: point-segment, segment crossing, and exact arc sweeps.

Every kernel broadcasts its arguments; a trailing axis of length 2 holds (x, y).
"""

from __future__ import annotations

import numpy as np

INF = np.inf


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z-component of a x b; (..., 2), (..., 2) -> (...)."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a . b; (..., 2), (..., 2) -> (...)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def rotate(v: np.ndarray, angle: np.ndarray | float) -> np.ndarray:
    """Rotate vectors counter-clockwise; v (..., 2), angle broadcast to (...) -> (..., 2)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points p to segments [a, b]; all (..., 2) broadcast -> (...)."""
    e = b - a
    w = p - a
    t = np.clip(dot(w, e) / np.maximum(dot(e, e), 1e-300), 0.0, 1.0)
    dx = w[..., 0] - t * e[..., 0]
    dy = w[..., 1] - t * e[..., 1]
    return np.sqrt(dx * dx + dy * dy)


def segments_cross(p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """True where segment [p0, p1] meets [q0, q1] (touching counts); (..., 2) -> (...) bool.

    Collinear overlaps are reported as False; callers pair this test with endpoint
    distances, which are zero in every collinear-touching case.
    """
    r = p1 - p0
    s = q1 - q0
    qp = q0 - p0
    den = cross(r, s)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = cross(qp, s) / den
        u = cross(qp, r) / den
    return (den != 0) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)


def in_arc(v: np.ndarray, a0: np.ndarray, a1: np.ndarray, sign: np.ndarray) -> np.ndarray:
    """True where direction v lies on the arc swept from unit a0 to a1 (sign of the turn).

    Valid for sweeps of at most pi/2 in magnitude (the model bounds |alpha| by pi/2), which
    is why the extra half-plane test dot(v, a0 + a1) > 0 is exact and rules out -a0.
    """
    return ((sign * cross(a0, v) >= 0) & (sign * cross(v, a1) >= 0)
            & (dot(v, a0 + a1) > 0))


def point_arc_interior_distance(q: np.ndarray, centre: np.ndarray, rho: np.ndarray,
                                a0: np.ndarray, a1: np.ndarray, sign: np.ndarray) -> np.ndarray:
    """Distance from points q to the arc's interior where q's direction falls on the arc.

    Shapes: q, centre, a0, a1 (..., 2); rho, sign (...). Returns (...), inf where the
    nearest arc point is an endpoint (the caller covers endpoints by pose distances).
    """
    v = q - centre
    dist = np.sqrt(dot(v, v))
    return np.where(in_arc(v, a0, a1, sign), np.abs(dist - rho), INF)


def arc_segment_interior_distance(centre: np.ndarray, rho: np.ndarray, a0: np.ndarray,
                                  a1: np.ndarray, sign: np.ndarray, a: np.ndarray,
                                  b: np.ndarray) -> np.ndarray:
    """Distance between an arc and a segment, from interior points of both.

    The arc is centred at ``centre`` with radius ``rho`` from unit direction a0 to a1; the
    segment is [a, b]. Returns 0 where they cross, the perpendicular gap h - rho where the
    closest approach is interior to both, and inf otherwise (then an endpoint of one of
    them is nearest, which the caller covers with point distances). Shapes broadcast:
    points (..., 2), scalars (...).
    """
    e = b - a
    len2 = dot(e, e)
    w = centre - a
    tau = dot(w, e) / len2
    foot = a + tau[..., None] * e
    v = foot - centre
    h2 = dot(v, v)
    h = np.sqrt(h2)
    rho2 = rho * rho
    far = h2 >= rho2
    on_seg = (tau >= 0) & (tau <= 1)
    gap = np.where(far & on_seg & in_arc(v, a0, a1, sign), h - rho, INF)
    delta = np.sqrt(np.maximum(rho2 - h2, 0.0) / len2)
    hit = np.zeros(np.broadcast_shapes(gap.shape, delta.shape), dtype=bool)
    for sgn in (1.0, -1.0):
        t = tau + sgn * delta
        q = a + t[..., None] * e
        hit |= (t >= 0) & (t <= 1) & in_arc(q - centre, a0, a1, sign)
    return np.where(~far & hit, 0.0, gap)


def convex_polygon_is_ccw_convex(poly: np.ndarray) -> bool:
    """True if the (k, 2) vertices form a strictly convex counter-clockwise polygon.

    Every turn must be a left turn *and* the turns must add up to one full revolution:
    a pentagram turns left at every vertex too, but twice round.
    """
    e = np.roll(poly, -1, axis=0) - poly
    nxt = np.roll(e, -1, axis=0)
    turns = cross(e, nxt)
    total = float(np.sum(np.arctan2(turns, dot(e, nxt))))
    return bool(len(poly) >= 3 and np.all(turns > 0) and abs(total - 2 * np.pi) < 1e-6)


def polygon_area(poly: np.ndarray) -> float:
    """Signed area (positive for counter-clockwise); poly (k, 2)."""
    return 0.5 * float(np.sum(cross(poly, np.roll(poly, -1, axis=0))))


def point_in_convex(p: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """True where points p (..., 2) lie inside or on the CCW convex polygon poly (k, 2)."""
    a = poly
    b = np.roll(poly, -1, axis=0)
    side = cross(b - a, p[..., None, :] - a)  # (..., k)
    return np.all(side >= 0, axis=-1)


def convex_overlap(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Separating-axis test for convex CCW polygons p (..., k, 2) and q (m, 2) -> (...) bool.

    True where the polygons share any point (touching counts).
    """
    def normals(poly: np.ndarray) -> np.ndarray:
        e = np.roll(poly, -1, axis=-2) - poly
        return np.stack([e[..., 1], -e[..., 0]], axis=-1)

    axes = np.concatenate([normals(p), np.broadcast_to(normals(q), p.shape[:-2] + q.shape)],
                          axis=-2)  # (..., k + m, 2)
    proj_p = np.einsum("...ai,...ki->...ak", axes, p)
    proj_q = np.einsum("...ai,ki->...ak", axes, q)
    separated = (proj_p.max(-1) < proj_q.min(-1)) | (proj_q.max(-1) < proj_p.min(-1))
    return ~np.any(separated, axis=-1)
