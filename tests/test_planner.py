"""The planner reaches the goal on the default arenas, stops when stuck, and is reproducible."""

import numpy as np
import pytest
from pymoo.algorithms.moo.nsga2 import NSGA2

from boxpush import (
    ArenaError,
    ModelParams,
    PlanSettings,
    arena_from_mapping,
    choose,
    hypervolume_2d,
    load_arena,
    plan,
    pose_clearance,
)
from boxpush.decision import choose_fixed, fixed_scale
from boxpush.distances import GeodesicDistance
from boxpush.errors import ArgumentError

WALL = arena_from_mapping({"bounds": [0, 0, 16, 10], "start": [2, 5, 0], "goal": [14, 5],
                           "obstacles": [[[7, 2], [7.5, 2], [7.5, 8], [7, 8]]]}, name="wall")


@pytest.mark.parametrize("name", ["map1", "map2"])
def test_nsga2_reaches_goal_on_default_arenas_with_reduced_budget(name):
    arena = load_arena(name)
    traj = plan(arena, NSGA2(pop_size=40), seed=0, settings=PlanSettings(evaluations=2000))
    assert traj.status == "reached", traj.message
    p = ModelParams()
    assert np.hypot(*(traj.final_pose[:2] - arena.goal_xy)) <= p.epsilon_m
    assert 8 <= len(traj.steps) <= 16
    # every pose along the way keeps the hard clearance, and each step starts where the
    # last one ended
    poses = traj.path()
    assert np.all(pose_clearance(arena, poses, p) >= p.min_clearance_m - 1e-9)
    for a, b in zip(traj.steps, traj.steps[1:], strict=False):
        np.testing.assert_array_equal(a.next_pose, b.pose)
    # the path detours: it is longer than the straight line from start to goal
    length = np.sum(np.hypot(*np.diff(poses[:, :2], axis=0).T))
    assert length > 1.02 * np.hypot(*(arena.goal_xy - arena.start_pose[:2]))


def test_step_records_are_consistent():
    arena = load_arena("map1")
    traj = plan(arena, NSGA2(pop_size=20), seed=3,
                settings=PlanSettings(evaluations=400, max_steps=2))
    assert len(traj.steps) == 2 and traj.status == "max_steps"
    for s in traj.steps:
        c = s.components
        assert c["f1"] == pytest.approx(c["t1"] + c["t2"] + c["t3"])
        assert c["f2"] == pytest.approx(c["e1"] + c["e2"] + c["e3"] + c["e4"])
        np.testing.assert_array_equal(s.front_F[s.chosen], [c["f1"], c["f2"]])
        np.testing.assert_array_equal(s.front_X[s.chosen], s.decision)
        assert s.chosen == choose(s.front_F)
        assert s.evaluations == 400
        assert s.hypervolume == pytest.approx(hypervolume_2d(s.front_F, s.reference_point))
        assert len(s.history) >= 1 and s.history[-1][0] == 400
    assert traj.evaluations == 800
    quiet = plan(arena, NSGA2(pop_size=20), seed=3,
                 settings=PlanSettings(evaluations=400, max_steps=2), keep_history=False)
    assert all(s.history == [] for s in quiet.steps)
    np.testing.assert_array_equal(quiet.path(), traj.path())


def test_same_seed_same_trajectory_other_seed_differs():
    arena = load_arena("map1")
    runs = [plan(arena, NSGA2(pop_size=20), seed=s,
                 settings=PlanSettings(evaluations=300, max_steps=2))
            for s in (5, 5, 6)]
    a, b, c = ([s.decision for s in r.steps] for r in runs)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_wall_between_start_and_goal_stuck_with_euclidean_reached_with_geodesic():
    stuck = plan(WALL, NSGA2(pop_size=40), seed=0,
                 settings=PlanSettings(evaluations=2000, max_steps=30))
    assert stuck.status == "stuck", stuck.message
    assert len(stuck.steps) < 10  # ended by detection, well before max_steps
    # it stalled in front of the wall, not past it
    assert stuck.final_pose[0] < 7.0
    around = plan(WALL, NSGA2(pop_size=40), seed=0,
                  settings=PlanSettings(evaluations=2000, max_steps=30, distance="geodesic"))
    assert around.status == "reached", around.message
    assert np.any(np.abs(around.path()[:, 1] - 5.0) > 3.0)  # went round an end of the wall


def test_no_progress_is_detected_by_patience():
    # a goal right behind the wall's middle: euclidean greedy pushes into the wall face
    traj = plan(WALL, NSGA2(pop_size=40), seed=1,
                settings=PlanSettings(evaluations=2000, max_steps=30, stall_patience=1))
    assert traj.status == "stuck"


def test_geodesic_distance_against_hand_worked_path_round_the_wall():
    # from (2, 5) the shortest way to (14, 5) round the wall (x 7..7.5, y 2..8) inflated by
    # W/2 = 0.4 passes the corners (6.6, 8.4) and (7.9, 8.4)
    g = GeodesicDistance(WALL, ModelParams(), cell_m=0.05)
    hand = (np.hypot(6.6 - 2, 8.4 - 5) + (7.9 - 6.6) + np.hypot(14 - 7.9, 8.4 - 5))
    got = float(g(np.array([2.0, 5.0])))
    assert hand <= got <= hand * 1.085  # 8-connected grid paths overestimate by < 8.3 %
    assert float(g(WALL.goal_xy)) == pytest.approx(0.0, abs=0.05)
    # far from obstacles, in sight of the goal, it is the straight-line distance
    assert float(g(np.array([12.0, 5.0]))) == pytest.approx(2.0, rel=0.01)


@pytest.mark.parametrize("kwargs, line", [
    ({"evaluations": 0}, "evaluations=0: must be a positive integer"),
    ({"max_steps": 0}, "max_steps=0: must be a positive integer"),
    ({"stall_patience": True}, "stall_patience=True: must be a positive integer"),
    ({"distance": "manhattan"}, "distance='manhattan': must be one of euclidean, geodesic, "
                                "lattice"),
    ({"geodesic_cell_m": 0.0}, "geodesic_cell_m=0.0: must be > 0"),
    ({"progress_tol_m": -1e-3}, "progress_tol_m=-0.001: must be >= 0"),
    ({"evaluations": 100, "resample_evaluations": 100},
     "resample_evaluations=100: must be an integer in [0, evaluations=100)"),
])
def test_bad_plan_settings_are_named_in_their_own_terms(kwargs, line):
    with pytest.raises(ArgumentError) as info:
        PlanSettings(**kwargs)
    assert str(info.value) == line


def test_a_settings_error_is_renamed_by_its_caller_and_pickles():
    import pickle

    with pytest.raises(ArgumentError) as info:
        PlanSettings(evaluations=100, resample_evaluations=200)
    err = info.value
    assert (err.name, err.value, err.refs) == ("resample_evaluations", 200, ("evaluations",))
    keys = {"evaluations": "budget.evaluations",
            "resample_evaluations": "noise.resample_evaluations"}
    assert str(err.renamed(keys.get)) == ("noise.resample_evaluations=200: must be an integer in "
                                          "[0, budget.evaluations=100)")
    again = pickle.loads(pickle.dumps(err))
    assert type(again) is ArgumentError and str(again) == str(err) and again.refs == err.refs


def test_bad_planner_arguments_raise():
    arena = load_arena("map1")
    with pytest.raises(ArgumentError, match=r"^geodesic_cell_m=0\.0001: the geodesic grid .* "
                                            r"more than geodesic_max_cells=4000000 "):
        plan(arena, NSGA2(pop_size=20), 0, PlanSettings(distance="geodesic",
                                                        geodesic_cell_m=1e-4))
    squeezed = arena_from_mapping({"bounds": [0, 0, 10, 10], "start": [0.7, 5, 0],
                                   "goal": [8, 5]}, name="squeezed")
    with pytest.raises(ArenaError, match=r"start=.*clearance"):
        plan(squeezed, NSGA2(pop_size=20), seed=0, settings=PlanSettings(evaluations=100))


def test_choose_least_normalised_sum_with_deterministic_ties():
    F = np.array([[0.0, 10.0], [1.0, 4.0], [2.0, 3.0], [4.0, 0.0]])
    # normalised sums: 1.0, 0.65, 0.8, 1.0
    assert choose(F) == 1
    tie = np.array([[0.0, 1.0], [1.0, 0.0]])  # both sum to 1: smaller f1 wins
    assert choose(tie) == 0
    assert choose(tie[::-1]) == 1
    assert choose(np.array([[3.0, 3.0]])) == 0


def test_choose_fixed_hand_worked_and_blind_to_the_front_extent():
    F = np.array([[0.0, 4.0], [1.0, 1.0], [4.0, 0.0]])
    # min-max over F: sums 1, .5, 1 -> (1, 1)
    assert choose(F) == 1
    # a dominated point far out in f2 stretches the front's extent to (4, 100): sums
    # .04, .26, 1, 1.25 -> the paper's rule now takes (0, 4)
    wide = np.vstack([F, [1.0, 100.0]])
    assert choose(wide) == 0
    # fixed divisors (1, 1): sums 4, 2, 4 (and 101): (1, 1) with or without the far point
    assert choose_fixed(F, np.array([1.0, 1.0])) == choose_fixed(wide, np.array([1.0, 1.0])) == 1
    # (1, 0.1): 40, 11, 4 -> (4, 0)
    assert choose_fixed(F, np.array([1.0, 0.1])) == 2
    # ties as in choose: the smaller f1 wins, whatever the order
    tie = np.array([[0.0, 2.0], [1.0, 1.0]])
    assert choose_fixed(tie, np.array([1.0, 1.0])) == 0
    assert choose_fixed(tie[::-1], np.array([1.0, 1.0])) == 1
    with pytest.raises(ValueError):
        choose_fixed(F, np.array([1.0, 0.0]))
    with pytest.raises(ValueError):
        choose_fixed(np.zeros((0, 2)), np.array([1.0, 1.0]))


def test_fixed_scale_is_the_given_pair_else_the_null_move():
    null = np.array([84.6, 7388.7])
    np.testing.assert_array_equal(fixed_scale(null), null)
    np.testing.assert_array_equal(fixed_scale(null, (2.0, 300.0)), [2.0, 300.0])
    # a divisor that is not a positive finite number counts as 1
    np.testing.assert_array_equal(fixed_scale(np.array([0.0, np.nan])), [1.0, 1.0])


def test_plan_with_the_fixed_decision_takes_the_least_fixed_sum():
    arena = load_arena("map1")
    s = dict(evaluations=400, max_steps=2)
    front = plan(arena, NSGA2(pop_size=20), seed=3, settings=PlanSettings(**s))
    assert plan(arena, NSGA2(pop_size=20), seed=3,
                settings=PlanSettings(**s, decision="front")).path().tolist() \
        == front.path().tolist()
    fixed = plan(arena, NSGA2(pop_size=20), seed=3, settings=PlanSettings(**s, decision="fixed"))
    # the same first front (same seed, same pose), another choice from it
    first, other = front.steps[0], fixed.steps[0]
    np.testing.assert_array_equal(first.front_F, other.front_F)
    for step in fixed.steps:  # the divisors: the step's null move (its HV reference point)
        assert step.chosen == choose_fixed(step.front_F, step.reference_point)
    assert other.chosen != first.chosen
    given = plan(arena, NSGA2(pop_size=20), seed=3,
                 settings=PlanSettings(**s, decision="fixed", decision_scale=(1.0, 1000.0)))
    for step in given.steps:
        assert step.chosen == choose_fixed(step.front_F, np.array([1.0, 1000.0]))


@pytest.mark.parametrize("kw, field", [({"decision": "best"}, "decision"),
                                       ({"decision_scale": (1.0, -2.0)}, "decision_scale"),
                                       ({"decision_scale": (1.0,)}, "decision_scale"),
                                       ({"decision_scale": (True, 2.0)}, "decision_scale")])
def test_plan_settings_refuse_a_bad_decision(kw, field):
    with pytest.raises(ArgumentError) as info:
        PlanSettings(**kw)
    assert info.value.key == field


def test_hypervolume_2d_hand_worked():
    F = np.array([[1.0, 3.0], [2.0, 2.0], [3.0, 1.0], [2.5, 2.5]])  # last one dominated
    # staircase under ref (4, 4): 1*(4-3)... widths 1,1,1 heights 1,2,3 -> 6
    assert hypervolume_2d(F, np.array([4.0, 4.0])) == pytest.approx(6.0)
    assert hypervolume_2d(F, np.array([0.5, 0.5])) == 0.0


def test_oscillating_run_is_stuck_not_max_steps(monkeypatch):
    # a run whose steps alternate gain and loss never beats its best distance: the
    # patience counter must not be reset by a step that only wins back a loss
    import boxpush.planner as planner_mod

    arena = load_arena("map1")
    real = planner_mod.StepProblem

    class Wobble(real):
        calls = 0

        def components(self, X):
            c = super().components(X)
            X = np.atleast_2d(X)
            if len(X) == 1 and X[0, 4] != 0.0:  # the chosen solution, not the null move
                Wobble.calls += 1
                c["distance_to_goal"] = c["distance_to_goal"] * 0 + (
                    10.0 if Wobble.calls % 2 else 10.5)
            return c

    monkeypatch.setattr(planner_mod, "StepProblem", Wobble)
    traj = plan(arena, NSGA2(pop_size=20), seed=0,
                settings=PlanSettings(evaluations=200, max_steps=30, stall_patience=3))
    assert traj.status == "stuck" and len(traj.steps) <= 5, (traj.status, len(traj.steps))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["map1", "map2"])
def test_calibration_every_seed_reaches_in_10_to_13_steps_at_default_budget(name):
    # issue 2's calibration claim, at the default budget (10,000 evaluations, population 100)
    arena = load_arena(name)
    for seed in range(10):
        traj = plan(arena, NSGA2(pop_size=100), seed=seed,
                    settings=PlanSettings(evaluations=10_000), keep_history=False)
        assert traj.status == "reached", (seed, traj.message)
        assert 10 <= len(traj.steps) <= 13, (seed, len(traj.steps))


@pytest.mark.parametrize("algorithm", ["mopso", "nsga2", "smsemoa"])
def test_front_history_reads_every_algorithm_through_opt(algorithm):
    from pymoo.optimize import minimize

    from boxpush import StepProblem
    from boxpush.planner import _FrontHistory
    from experiments.config.algorithms import build_algorithm

    arena = load_arena("map1")
    problem = StepProblem(arena, np.array([5.2, 4.6, 0.69]))
    history = _FrontHistory()
    res = minimize(problem, build_algorithm({"_target_": _TARGETS[algorithm], "name": algorithm,
                                             "pop_size": 30}),
                   ("n_eval", 600), seed=1, callback=history)
    n, F = history.fronts[-1]
    assert n == 600 and len(F) > 1 and [k for k, _ in history.fronts] == list(range(30, 601, 30))
    # independent check: re-evaluate the final front's X and keep the feasible rows
    out = problem.evaluate(res.X, return_as_dictionary=True)
    feasible = np.all(out["G"] <= 0, axis=1)
    np.testing.assert_array_equal(np.sort(F, axis=0), np.sort(out["F"][feasible], axis=0))
    if algorithm == "mopso":  # MOPSO's own arrays say the same
        alg = res.algorithm
        np.testing.assert_array_equal(F, alg.rep_F[alg.rep_CV <= 0])


def test_front_history_equals_mopso_repository_after_every_generation():
    # the history reads each member of opt once; check every generation against MOPSO's
    # own repository arrays, recorded by a second callback in the same run
    from pymoo.core.callback import Callback
    from pymoo.optimize import minimize

    from boxpush import StepProblem
    from boxpush.mopso import MOPSO
    from boxpush.planner import _FrontHistory

    class Both(Callback):
        def __init__(self):
            super().__init__()
            self.history, self.arrays = _FrontHistory(), []

        def notify(self, algorithm):
            self.history.notify(algorithm)
            self.arrays.append(algorithm.rep_F[algorithm.rep_CV <= 0].copy())

    both = Both()
    arena = load_arena("map1")
    minimize(StepProblem(arena, np.array([5.2, 4.6, 0.69])), MOPSO(pop_size=30),
             ("n_eval", 1500), seed=4, callback=both)
    assert len(both.arrays) == len(both.history.fronts) == 50
    for (_, F), R in zip(both.history.fronts, both.arrays, strict=True):
        np.testing.assert_array_equal(F, R)


_TARGETS = {"mopso": "boxpush.mopso.MOPSO", "nsga2": "pymoo.algorithms.moo.nsga2.NSGA2",
            "smsemoa": "pymoo.algorithms.moo.sms.SMSEMOA"}
