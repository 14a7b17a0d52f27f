"""Noisy sensing and acting: parameters, deterministic draws, contacts found against shapely."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, Polygon, box

from boxpush import ModelParams, arena_from_mapping
from boxpush.errors import InputError
from boxpush.kinematics import body_points, step_poses, to_world
from boxpush.noise import CONTACT_GAP_M, NoiseParams, act, execute, noise_rng, perceive
from boxpush.problem import StepProblem

P = ModelParams()
ARENA = arena_from_mapping({"bounds": [0, 0, 10, 6], "start": [2, 3, 0], "goal": [8, 3],
                            "obstacles": [[[4, 2], [4.5, 2], [4.5, 4], [4, 4]]]})


def footprint(pose):
    pts, radii = body_points(P)
    world = to_world(np.asarray(pose, float), pts)
    discs = [Point(*world[i]).buffer(radii[i], quad_segs=64) for i in (4, 5)]
    return shapely.union_all([Polygon(world[:4]), *discs])


def true_clearance(pose):
    fp = footprint(pose)
    walls = box(*ARENA.bounds).exterior
    return min(fp.distance(walls), *(fp.distance(Polygon(o)) for o in ARENA.obstacles))


def test_defaults_are_noise_free_and_bad_values_are_typed_errors():
    assert not NoiseParams().enabled
    assert NoiseParams(pose_xy_m=0.01).enabled and not NoiseParams(margin_k=3).enabled
    with pytest.raises(InputError) as info:
        NoiseParams(d_rel=-0.1)
    assert (info.value.key, info.value.value) == ("d_rel", -0.1)  # the core's name
    with pytest.raises(InputError, match=r"^max_collisions=0: "):
        NoiseParams(max_collisions=0)
    assert NoiseParams(clearance_m=0.02, margin_k=2).planning_clearance(0.05) == \
        pytest.approx(0.09)


def test_draws_are_deterministic_per_seed_and_independent_of_the_optimiser_seeds():
    nz = NoiseParams(pose_xy_m=0.1, pose_heading_rad=0.05, alpha_rel=0.2, d_rel=0.2)
    a = [perceive(ARENA.start_pose, nz, noise_rng(3)) for _ in range(2)]
    assert np.array_equal(a[0], a[1])
    assert not np.array_equal(a[0], perceive(ARENA.start_pose, nz, noise_rng(4)))
    x = np.array([0.3, 0.2, 50.0, 50.0, 1.0])
    r1, r2 = noise_rng(3), noise_rng(3)
    assert np.array_equal(act(x, nz, r1), act(x, nz, r2))
    assert act(x, NoiseParams(), noise_rng(0)).tolist() == x.tolist()


@pytest.mark.parametrize("start, decision", [
    ([2.9, 3.0, 0.0], [0.0, 0.25, 50.0, 50.0, 2.0]),   # straight into the obstacle's face
    ([2.9, 3.0, 0.0], [0.6, 0.1, 50.0, 50.0, 2.0]),    # turn, then push diagonally into it
    ([2.0, 1.0, 0.0], [-1.0, 0.4, 50.0, 50.0, 1.5]),   # turn right towards the wall, push
    ([3.2, 1.0, 0.9], [-1.0, 0.05, 50.0, 50.0, 0.0]),  # the turn itself hits the obstacle
])
def test_a_contact_stops_at_the_first_contact_checked_with_shapely(start, decision):
    pose = np.array(start)
    assert true_clearance(pose) > CONTACT_GAP_M
    truth = StepProblem(ARENA, pose, P)
    ex = execute(truth, np.array(decision))
    assert ex.contact
    # the stopped pose keeps the gap (independent geometry), and a hair further would not
    assert true_clearance(ex.next_pose) >= CONTACT_GAP_M - 1e-6
    # dense sampling of the commanded motion with shapely: the first sample closer than
    # the gap lies just past where the motion was cut
    x = np.array(decision, float)
    s = np.linspace(0, 2, 801)
    X = np.repeat(x[None], len(s), axis=0)
    X[:, 0] = x[0] * np.clip(s, 0, 1)
    X[:, 4] = x[4] * np.clip(s - 1, 0, 1)
    _, _, ends = step_poses(pose, X, P)
    dense = np.array([true_clearance(e) for e in ends])
    first = s[np.argmax(dense < CONTACT_GAP_M)]
    cut = (ex.decision[0] / x[0] if x[0] and ex.decision[4] == 0
           else 1.0 + ex.decision[4] / x[4])
    assert cut <= first + 1e-9 and first - cut <= 2 * (s[1] - s[0]) + 1e-6


def test_a_free_motion_is_executed_whole():
    truth = StepProblem(ARENA, np.array([2.0, 3.0, 0.0]), P)
    x = np.array([0.2, 0.25, 50.0, 50.0, 0.5])
    ex = execute(truth, x)
    assert not ex.contact and np.array_equal(ex.decision, x)
    assert ex.swept_clearance > CONTACT_GAP_M


class NoisyZDT1:
    """ZDT1 whose every evaluation is multiplied by (1 + N(0, sigma)), per objective."""

    @staticmethod
    def make(sigma: float, seed: int):
        from pymoo.core.problem import Problem
        from pymoo.problems import get_problem

        base = get_problem("zdt1", n_var=10)
        rng = np.random.default_rng(seed)

        class _P(Problem):
            def __init__(self):
                super().__init__(n_var=10, n_obj=2, xl=0.0, xu=1.0)
                self.n_evals = 0

            def _evaluate(self, X, out, *args, **kwargs):
                self.n_evals += len(X)
                F = base.evaluate(X)
                out["F"] = F * (1.0 + sigma * rng.standard_normal(F.shape))

        return _P(), base


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_resampling_stays_in_budget_and_shrinks_the_perceived_vs_true_gap(seed):
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.optimize import minimize

    from boxpush.resampling import resample_front

    budget, reserve = 6000, 2000
    gaps = {}
    for scheme in ("none", "resample"):
        problem, truth = NoisyZDT1.make(0.2, seed)
        run_budget = budget - (reserve if scheme == "resample" else 0)
        res = minimize(problem, NSGA2(pop_size=50), ("n_eval", run_budget), seed=seed,
                       verbose=False)
        X, F = res.X, res.F
        if scheme == "resample":
            rs = resample_front(problem, X, F, reserve)
            assert rs.samples >= 1 and rs.evaluations <= reserve
            F = rs.F
        assert problem.n_evals <= budget  # the scheme is paid from the same budget
        gaps[scheme] = float(np.mean(np.abs(F - truth.evaluate(X))))
    assert gaps["resample"] < 0.75 * gaps["none"], gaps


def test_resampling_with_too_small_a_reserve_changes_nothing():
    from boxpush.resampling import resample_front

    problem, _ = NoisyZDT1.make(0.2, 0)
    X = np.full((5, 10), 0.5)
    F = np.ones((5, 2))
    rs = resample_front(problem, X, F, reserve=4)
    assert rs.samples == 0 and np.array_equal(rs.F, F) and problem.n_evals == 0


HEAVY = NoiseParams(pose_xy_m=0.05, pose_heading_rad=0.05, clearance_m=0.05,
                    objective_rel=0.05, alpha_rel=0.8, d_rel=0.8, max_collisions=2)


def _noisy_run(seed, noise=HEAVY, resample=0):
    from pymoo.algorithms.moo.nsga2 import NSGA2

    from boxpush import PlanSettings, load_arena, plan

    return plan(load_arena("map1"), NSGA2(pop_size=20), seed,
                PlanSettings(evaluations=400, max_steps=12, resample_evaluations=resample),
                noise=noise)


def test_noisy_runs_are_deterministic_per_seed():
    from experiments.rundir.layout import NOISE_COLUMNS
    from experiments.rundir.runfiles import steps_csv

    a, b, c = (steps_csv(_noisy_run(s)) for s in (0, 0, 1))
    assert a == b and a != c
    assert a.splitlines()[0].endswith(",".join(NOISE_COLUMNS))


def test_noise_free_runs_keep_the_paper_columns_and_values():
    from experiments.rundir.layout import STEPS_COLUMNS
    from experiments.rundir.runfiles import steps_csv

    off, zero = _noisy_run(0, NoiseParams()), _noisy_run(0, NoiseParams(margin_k=3.0))
    assert steps_csv(off) == steps_csv(zero)
    assert steps_csv(off).splitlines()[0] == ",".join(STEPS_COLUMNS)


def test_true_motion_rebuilt_from_steps_csv_agrees_with_shapely(tmp_path):
    """Independent check: from steps.csv alone, redo each executed motion and sample it."""
    import csv
    import io

    from experiments.rundir.runfiles import steps_csv

    contacts = 0
    for seed in range(4):
        traj = _noisy_run(seed)
        rows = list(csv.DictReader(io.StringIO(steps_csv(traj))))
        for r in rows:
            f = {k: float(v) for k, v in r.items()}
            pose = np.array([f["x"], f["y"], f["heading"]])
            x = np.array([f["alpha_executed"], f["d1"], f["f_rot"], f["f_trans"],
                          f["d_executed"]])
            s = np.linspace(0, 2, 121)
            X = np.repeat(x[None], len(s), axis=0)
            X[:, 0] = x[0] * np.clip(s, 0, 1)
            X[:, 4] = x[4] * np.clip(s - 1, 0, 1)
            _, _, ends = step_poses(pose, X, P)
            assert np.allclose(ends[-1], [f["x_next"], f["y_next"], f["heading_next"]],
                               atol=1e-9)
            arena = _map1()
            dense = min(_clearance_in(arena, e) for e in ends)
            # the motion never overlaps an obstacle, and the recorded swept clearance is
            # the least clearance of the motion (dense samples can only be farther)
            assert dense >= 0.0
            assert dense >= f["swept_clearance"] - 1e-6
            if int(f["contact"]):
                contacts += 1
                assert f["swept_clearance"] >= CONTACT_GAP_M - 1e-6
                assert dense < CONTACT_GAP_M + 0.05  # it did stop next to something
        if traj.collisions >= HEAVY.max_collisions:
            assert traj.status == "collided" and "contact number" in traj.message
    assert contacts > 0  # the heavy noise does make contacts: the check above ran


def _map1():
    from boxpush import load_arena

    return load_arena("map1")


def _clearance_in(arena, pose):
    fp = footprint(pose)
    walls = box(*arena.bounds).exterior
    return min(fp.distance(walls), *(fp.distance(Polygon(o)) for o in arena.obstacles))


def test_resampling_inside_the_planner_stays_in_the_budget():
    traj = _noisy_run(0, resample=100)
    assert all(s.evaluations <= 400 for s in traj.steps)
    assert all(s.noisy.resampled > 0 for s in traj.steps)


@pytest.mark.parametrize("level", ["low", "high"])
def test_noise_levels_from_the_config_group_run_and_repeat_byte_for_byte(tmp_path, level,
                                                                        compose_cfg):
    from experiments.run.app import run
    from experiments.rundir.layout import NOISE_COLUMNS

    cfg = compose_cfg(f"noise={level}", "budget.evaluations=400", "algorithm.pop_size=20",
                      "planner.max_steps=4", "output.recording=false",
                      "noise.resample_evaluations=100")
    choices = dict(cfg.hydra.runtime.choices)
    a = run(cfg, output_dir=tmp_path / "a", choices=choices)
    run(cfg, output_dir=tmp_path / "b", choices=choices)
    text = (tmp_path / "a" / "steps.csv").read_text()
    assert text == (tmp_path / "b" / "steps.csv").read_text()
    assert text.splitlines()[0].endswith(",".join(NOISE_COLUMNS))
    assert a["collisions"] >= 0 and a["status"] in ("reached", "max_steps", "stuck", "collided")
    assert a["perceived_energy_J"] != a["total_energy_J"]  # noise separates belief and truth


def test_the_recording_shows_the_perceived_box_and_the_contacts(tmp_path):
    from rerun.chunk import RrdReader

    from boxpush import ModelParams as MP
    from experiments.viz.recording import write_recording

    traj = None
    for seed in range(4):
        traj = _noisy_run(seed)
        if traj.collisions:
            break
    assert traj is not None and traj.collisions
    path = tmp_path / "noisy.rrd"
    write_recording(path, _map1(), traj, MP(), recording_id="noisy")
    entities = {c.entity_path for c in RrdReader(path).stream().to_chunks()}
    assert "/world/perceived_box" in entities and "/world/contacts" in entities


def test_the_noise_figure_needs_two_levels(tmp_path):
    import pandas as pd

    from experiments.report.figures import plot_noise

    rows = [{"arena": "map1", "algorithm": a, "noise.pose_xy_m": lvl,
             "noise.resample_evaluations": r, "success": int(s), "collided": int(not s)}
            for a in ("mopso", "nsga2") for lvl in ("0.0", "0.05") for r in ("0", "2000")
            for s in (True, lvl == "0.0")]
    frame = pd.DataFrame(rows)
    keys = ["arena", "noise.pose_xy_m", "noise.resample_evaluations"]
    assert plot_noise(frame, keys, "map1", tmp_path / "n.png", "nsga2")
    assert (tmp_path / "n.png").stat().st_size > 0
    one = frame[frame["noise.pose_xy_m"] == "0.0"]
    assert not plot_noise(one, keys, "map1", tmp_path / "m.png", "nsga2")


def test_a_collided_run_counts_as_finished_in_the_report():
    from experiments.report.sweep import FINISHED

    assert "collided" in FINISHED
