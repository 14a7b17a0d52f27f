"""Objective values against hand-worked numbers, and vectorised against one-at-a-time."""

import math

import numpy as np
import pytest

from boxpush import ModelParams, StepProblem, arena_from_mapping, load_arena

P = ModelParams()
EMPTY = arena_from_mapping({"bounds": [0, 0, 10, 10], "start": [5, 5, 0], "goal": [9, 5]},
                           name="empty")


def test_hand_worked_vector_turn_and_push():
    # defaults: L=1.2, W=0.8, m=40, contact_offset=0.25, k=20, k1=400, k2=500
    prob = StepProblem(EMPTY, np.array([5.0, 5.0, 0.0]))
    c = prob.components(np.array([[0.5, 0.1, 50.0, 20.0, 1.0]]))
    # J_c = 40 (1.44 + 0.64) / 12 = 6.93333; |c - I|^2 = 0.6^2 + 0.15^2 = 0.3825
    # J_I = 6.93333 + 40 * 0.3825 = 22.23333; T = 2 * 50 * 0.1 = 10 N m
    assert math.isclose(c["t1"][0], math.sqrt(2 * 0.5 * 22.233333333 / 10), rel_tol=1e-9)
    assert math.isclose(c["t1"][0], 1.491084, rel_tol=1e-6)
    assert math.isclose(c["e1"][0], 5.0, rel_tol=1e-12)  # T |alpha|
    assert math.isclose(c["t2"][0], math.sqrt(2.0), rel_tol=1e-12)  # sqrt(2 m d / 2F)
    assert math.isclose(c["e2"][0], 40.0, rel_tol=1e-12)  # 2 F d
    # centre after the move: (5 - 0.001536 + 0.877583, 5 + 0.306018 + 0.479426)
    nxt = c["next_pose"][0]
    np.testing.assert_allclose(nxt[:2], [5.876047, 5.785444], atol=1e-6)
    s = math.hypot(9 - 5.876047, 5 - 5.785444)  # 3.221
    assert math.isclose(c["distance_to_goal"][0], s, rel_tol=1e-6)
    assert math.isclose(c["t3"][0], 20 * math.sqrt(s), rel_tol=1e-6)
    assert math.isclose(c["e3"][0], 400 * s, rel_tol=1e-6)
    assert math.isclose(c["f1"][0], c["t1"][0] + c["t2"][0] + c["t3"][0], rel_tol=1e-12)


def test_hand_worked_null_move_penalty_from_walls():
    # standing still at (5, 5, 0) in a 10 m square: the robots' discs reach back to
    # x = 5 - 0.6 - 0.15 - 0.15 = 4.1, the nearest wall gap; E4 = 500 * 2^-4.1 = 29.157 J
    prob = StepProblem(EMPTY, np.array([5.0, 5.0, 0.0]))
    c = prob.components(np.array([[0.0, 0.25, 10.0, 10.0, 0.0]]))
    assert math.isclose(c["clearance"][0], 4.1, abs_tol=1e-12)
    assert math.isclose(c["e4"][0], 29.1573, rel_tol=1e-4)
    assert c["t1"][0] == 0 and c["t2"][0] == 0 and c["e1"][0] == 0 and c["e2"][0] == 0
    assert math.isclose(c["t3"][0], 20 * 2.0, rel_tol=1e-12)  # S = 4 m
    assert math.isclose(c["f2"][0], 400 * 4 + 500 * 2 ** -4.1, rel_tol=1e-12)


def test_clockwise_turn_costs_like_counter_clockwise():
    # eq. (9) must use |alpha|: mirror decisions give the same time and energy of the turn
    prob = StepProblem(EMPTY, np.array([5.0, 5.0, 0.0]))
    c = prob.components(np.array([[0.4, 0.2, 30.0, 20.0, 0.5], [-0.4, 0.2, 30.0, 20.0, 0.5]]))
    assert c["t1"][0] == c["t1"][1] and c["e1"][0] == c["e1"][1] > 0


def test_vectorised_equals_one_at_a_time():
    arena = load_arena("map1")
    prob = StepProblem(arena, np.array([5.0, 4.5, 0.3]))
    rng = np.random.default_rng(1)
    X = prob.xl + rng.random((300, 5)) * (prob.xu - prob.xl)
    out = prob.evaluate(X, return_as_dictionary=True)
    for i in range(0, 300, 7):
        one = prob.evaluate(X[i:i + 1], return_as_dictionary=True)
        np.testing.assert_array_equal(one["F"][0], out["F"][i])
        np.testing.assert_array_equal(one["G"][0], out["G"][i])
    assert out["F"].shape == (300, 2) and out["G"].shape == (300, 1)
    assert 0 < np.mean(out["G"] <= 0) < 1  # a pose near an obstacle: both kinds occur


@pytest.mark.parametrize("key,value", [("mass_kg", -1.0), ("f_rot_min_n", -5.0),
                                       ("box_width_m", 0.0)])
def test_bad_parameters_raise_clear_errors(key, value):
    from boxpush import ParameterError
    with pytest.raises(ParameterError, match=rf"^{key}={value!r}: must be"):
        ModelParams(**{key: value})


def test_lower_bound_above_upper_bound_is_rejected():
    from boxpush import ParameterError
    with pytest.raises(ParameterError, match=r"^f_trans_min_n=50.0: lower bound must "
                       r"not exceed upper bound f_trans_max_n=10\.0$"):
        ModelParams(f_trans_min_n=50.0, f_trans_max_n=10.0)
