"""Vectorised 2-D kernels: cross and dot products, rotation, point-segment distance, convexity.

Every kernel broadcasts its arguments; a trailing axis of length 2 holds (x, y).
"""

from __future__ import annotations

import numpy as np

from . import portable_math as pm


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z-component of a x b; (..., 2), (..., 2) -> (...)."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a . b; (..., 2), (..., 2) -> (...)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def rotate(v: np.ndarray, angle: np.ndarray | float) -> np.ndarray:
    """Rotate vectors counter-clockwise; v (..., 2), angle broadcast to (...) -> (..., 2)."""
    angle = np.asarray(angle, dtype=float)
    c, s = pm.cos(angle), pm.sin(angle)  # the same bits on every CPU (portable_math)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points p to segments [a, b]; all (..., 2) broadcast -> (...)."""
    e = b - a
    w = p - a
    t = np.clip(dot(w, e) / np.maximum(dot(e, e), 1e-300), 0.0, 1.0)
    dx = w[..., 0] - t * e[..., 0]
    dy = w[..., 1] - t * e[..., 1]
    return np.sqrt(dx * dx + dy * dy)


def wall_distance(x: np.ndarray, y: np.ndarray,
                  bounds: tuple[float, float, float, float]) -> np.ndarray:
    """Signed distance of points (x, y) to the nearest side of the rectangle ``bounds``
    (xmin, ymin, xmax, ymax), negative outside; x, y broadcast."""
    xmin, ymin, xmax, ymax = bounds
    return np.minimum(np.minimum(x - xmin, xmax - x), np.minimum(y - ymin, ymax - y))


def point_segment_sq(wx: np.ndarray, wy: np.ndarray, ex: np.ndarray, ey: np.ndarray,
                     inv_len2: np.ndarray) -> np.ndarray:
    """Squared distance from points to segments, coordinates given separately.

    (wx, wy) is the point relative to the segment's start, (ex, ey) the segment and
    inv_len2 = 1 / |e|^2; wx and wy have the broadcast shape of all five. The sweep kernels
    use this form so every operation runs on contiguous arrays; it works in place on its
    own temporaries (the same operations, in the same order, as
    t = clip((wx ex + wy ey) inv_len2, 0, 1), (wx - t ex)^2 + (wy - t ey)^2).
    """
    t = wx * ex
    dy = wy * ey
    t += dy
    t *= inv_len2
    # clamped to [0, 1] as np.clip does, without its call overhead (a hot path): the two
    # differ at most in the sign of a zero t, which the squares below do not see
    np.maximum(t, 0.0, out=t)
    np.minimum(t, 1.0, out=t)
    np.multiply(t, ey, out=dy)
    np.subtract(wy, dy, out=dy)
    t *= ex
    np.subtract(wx, t, out=t)
    t *= t
    dy *= dy
    t += dy
    return t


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
