"""Box frame and the rigid step motion: turn by alpha about the pivot I, then translate by d.

This is eqs. (1)-(8) of the paper with the sign of eqs. (2), (4), (6) corrected: a
counter-clockwise rotation by alpha about I maps (x, y) to
x' = x_I (1 - cos a) + x cos a - sin a (y - y_I), y' = y_I (1 - cos a) + y cos a + sin a (x - x_I).
"""

from __future__ import annotations

import numpy as np

from . import portable_math as pm
from .geometry import rotate
from .params import ModelParams


def body_points(params: ModelParams) -> tuple[np.ndarray, np.ndarray]:
    """Points of the footprint in the body frame (forward, left) and their disc radii.

    Returns (6, 2) points: box corners front-right, front-left, rear-left, rear-right (CCW),
    then the centres of R1 (behind E, left) and R2 (behind F, right); and (6,) radii
    (0 for corners, the robot radius for the robots).
    """
    hl, hw, c, r = (params.box_length_m / 2, params.box_width_m / 2, params.contact_offset_m,
                    params.robot_radius_m)
    pts = np.array([[hl, -hw], [hl, hw], [-hl, hw], [-hl, -hw], [-hl - r, c], [-hl - r, -c]])
    radii = np.array([0.0, 0.0, 0.0, 0.0, r, r])
    return pts, radii


def to_world(pose: np.ndarray, body: np.ndarray) -> np.ndarray:
    """Body-frame points (k, 2) at poses (..., 3) -> world points (..., k, 2)."""
    pose = np.asarray(pose, dtype=float)
    return pose[..., None, :2] + rotate(body, pose[..., None, 2])


def box_corners(pose: np.ndarray, params: ModelParams) -> np.ndarray:
    """The four corners (CCW) of the box at poses (..., 3) -> (..., 4, 2)."""
    return to_world(pose, body_points(params)[0][:4])


def contact_points(pose: np.ndarray, params: ModelParams) -> tuple[np.ndarray, np.ndarray]:
    """Contact points E (R1, left of the heading) and F (R2, right): each (..., 2)."""
    hl, c = params.box_length_m / 2, params.contact_offset_m
    ef = to_world(pose, np.array([[-hl, c], [-hl, -c]]))
    return ef[..., 0, :], ef[..., 1, :]


def pivot_point(pose: np.ndarray, d1: np.ndarray, params: ModelParams) -> np.ndarray:
    """Pivot I on EF at distance d1 from E towards F; pose (..., 3), d1 (...) -> (..., 2)."""
    pose = np.asarray(pose, dtype=float)
    d1 = np.asarray(d1, dtype=float)
    hl, c = params.box_length_m / 2, params.contact_offset_m
    body = np.stack([np.full_like(d1, -hl), c - d1], axis=-1)
    return pose[..., :2] + rotate(body, pose[..., 2])


def step_poses(pose: np.ndarray, X: np.ndarray,
               params: ModelParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Apply decisions X (n, 5) = (alpha, d1, f_rot, f_trans, d) from one pose (3,).

    Returns the pivots (n, 2), the poses after the turn (n, 3) and after the translation
    (n, 3). The heading after the turn is heading + alpha (not wrapped), and the
    translation of eqs. (7)-(8) runs along that new heading.
    """
    pose = np.asarray(pose, dtype=float)
    X = np.atleast_2d(np.asarray(X, dtype=float))
    alpha, d1, d = X[:, 0], X[:, 1], X[:, 4]
    hl, off = params.box_length_m / 2, params.contact_offset_m
    # cos and sin of portable_math: the same bits on every CPU, unlike numpy's
    c0, s0 = pm.cos1(float(pose[2])), pm.sin1(float(pose[2]))
    # pivot in the body frame is (-L/2, offset - d1); written out per coordinate for speed
    lat = off - d1
    ix = pose[0] - hl * c0 - s0 * lat
    iy = pose[1] - hl * s0 + c0 * lat
    ca, sa = pm.cos(alpha), pm.sin(alpha)
    vx, vy = pose[0] - ix, pose[1] - iy
    cx = ix + ca * vx - sa * vy  # corrected eqs. (1)-(2)
    cy = iy + sa * vx + ca * vy
    heading = pose[2] + alpha
    # filled column by column (as np.column_stack would, without its overhead)
    pivot = np.empty((len(X), 2))
    pivot[:, 0], pivot[:, 1] = ix, iy
    mid = np.empty((len(X), 3))
    mid[:, 0], mid[:, 1], mid[:, 2] = cx, cy, heading
    end = np.empty((len(X), 3))
    end[:, 0], end[:, 1], end[:, 2] = cx + d * pm.cos(heading), cy + d * pm.sin(heading), heading
    return pivot, mid, end


def r2_turn_force(f_rot: float, d1: float, model: ModelParams) -> float:
    """R2's force [N] in a turn where R1 applies ``f_rot`` at ``d1`` from the pivot: the
    torques about the pivot balance, so R2 at 2 * contact_offset - d1 needs f_rot * d1 / d2."""
    return f_rot * d1 / (2.0 * model.contact_offset_m - d1)
