"""The step motion is a rigid turn about the pivot then a translation (corrected eqs. 1-8)."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from boxpush import ModelParams
from boxpush.kinematics import box_corners, contact_points, pivot_point, step_poses

P = ModelParams()
pose_st = st.tuples(st.floats(-50, 50), st.floats(-50, 50), st.floats(-7, 7))
dec_st = st.tuples(st.floats(-P.alpha_max_rad, P.alpha_max_rad),
                   st.floats(P.d1_min_m, P.contact_span_m - P.d1_min_m),
                   st.floats(5, 100), st.floats(5, 100), st.floats(0, 2))


@settings(max_examples=200, deadline=None)
@given(pose_st, dec_st)
def test_turn_is_rigid_about_pivot_and_turns_heading_by_alpha(pose, x):
    pose = np.array(pose)
    X = np.array([x])
    pivot, mid, end = step_poses(pose, X, P)
    before = box_corners(pose, P)
    after = box_corners(mid[0], P)
    # distances to the pivot and between all corners are preserved by the turn
    np.testing.assert_allclose(np.linalg.norm(before - pivot[0], axis=1),
                               np.linalg.norm(after - pivot[0], axis=1), atol=1e-9)
    pair = lambda c: np.linalg.norm(c[:, None] - c[None], axis=-1)  # noqa: E731
    np.testing.assert_allclose(pair(before), pair(after), atol=1e-9)
    assert math.isclose(mid[0, 2] - pose[2], x[0], abs_tol=1e-12)
    # the pivot is a fixed point of the turn: it sits on EF at d1 from E, before and after
    e0, f0 = contact_points(pose, P)
    e1, f1 = contact_points(mid[0], P)
    for e, f in ((e0, f0), (e1, f1)):
        assert math.isclose(np.linalg.norm(pivot[0] - e), x[1], abs_tol=1e-9)
        assert math.isclose(np.linalg.norm(pivot[0] - f), P.contact_span_m - x[1], abs_tol=1e-9)
    # translation by d along the new heading, orientation unchanged
    step = end[0, :2] - mid[0, :2]
    np.testing.assert_allclose(step, x[4] * np.array([math.cos(mid[0, 2]), math.sin(mid[0, 2])]),
                               atol=1e-9)
    assert end[0, 2] == mid[0, 2]


def test_hand_worked_turn_uses_corrected_sign_of_eq2():
    # pose (2, 2, 0), alpha = 0.5, d1 = 0.1: pivot I = (2 - 0.6, 2 + 0.25 - 0.1) = (1.4, 2.15)
    pose = np.array([2.0, 2.0, 0.0])
    X = np.array([[0.5, 0.1, 50.0, 20.0, 1.0]])
    pivot, mid, end = step_poses(pose, X, P)
    np.testing.assert_allclose(pivot[0], [1.4, 2.15], atol=1e-12)
    ca, sa = math.cos(0.5), math.sin(0.5)
    xi, yi, xc, yc = 1.4, 2.15, 2.0, 2.0
    x_new = xi * (1 - ca) + xc * ca - sa * (yc - yi)  # eq. (1), correct in the paper
    y_right = yi * (1 - ca) + yc * ca + sa * (xc - xi)  # eq. (2) with the sign corrected
    y_paper = yi * (1 - ca) + yc * ca - sa * (xc - xi)  # eq. (2) as printed
    # worked by hand: x' = 1.998464, y' = 2.306018 (the paper's sign gives 1.730708)
    assert math.isclose(x_new, 1.998464, abs_tol=1e-6)
    assert math.isclose(y_right, 2.306018, abs_tol=1e-6)
    np.testing.assert_allclose(mid[0, :2], [x_new, y_right], atol=1e-12)
    assert abs(mid[0, 1] - y_paper) > 0.5
    # then 1 m along heading 0.5 (eqs. 7-8)
    np.testing.assert_allclose(end[0], [x_new + ca, y_right + sa, 0.5], atol=1e-12)


def test_r1_contact_is_left_of_heading_and_pivot_between_contacts():
    pose = np.array([0.0, 0.0, math.pi / 2])  # heading +y: left is -x
    e, f = contact_points(pose, P)
    np.testing.assert_allclose(e, [-P.contact_offset_m, -P.box_length_m / 2], atol=1e-12)
    np.testing.assert_allclose(f, [P.contact_offset_m, -P.box_length_m / 2], atol=1e-12)
    mid = pivot_point(pose, np.array(P.contact_offset_m), P)
    np.testing.assert_allclose(mid, [0.0, -P.box_length_m / 2], atol=1e-12)


def test_counter_clockwise_turn_moves_r1_back_and_r2_forward():
    # R1 pulls and R2 pushes in a counter-clockwise turn: E moves against the heading.
    pose = np.array([0.0, 0.0, 0.0])
    X = np.array([[0.3, P.contact_offset_m, 50.0, 50.0, 0.0]])
    _, mid, _ = step_poses(pose, X, P)
    e0, f0 = contact_points(pose, P)
    e1, f1 = contact_points(mid[0], P)
    assert e1[0] < e0[0] and f1[0] > f0[0]
