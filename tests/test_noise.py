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
    assert (info.value.key, info.value.value) == ("noise.d_rel", -0.1)
    with pytest.raises(InputError, match=r"^noise.max_collisions=0: "):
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
