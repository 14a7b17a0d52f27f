"""The compiled sweep kernel gives the same floats, bit for bit, as the plain-numpy one.

boxpush/reference_sweep.py keeps that kernel frozen; every value (swept and final
clearance, and StepProblem's F and G) must be array_equal to it, on random batches from
poses near obstacles on every shipped arena, and on edge cases.
"""

import itertools
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import boxpush.problem as problem_module
from boxpush import (
    ModelParams,
    StepProblem,
    arena_from_mapping,
    load_arena,
    pose_clearance,
    reference_sweep,  # the frozen kernel the live one is checked against
)
from boxpush.clearance import StepSweep
from boxpush.geometry import point_segment_sq
from boxpush.kinematics import step_poses
from random_arenas import random_triangles

P = ModelParams()
# the hand-made arenas (generated.yaml is the generator's config: tests/test_arena_generator.py)
ARENAS = sorted(p.stem for p in (Path(__file__).parents[1] / "conf" / "arena").glob("*.yaml")
                if p.stem != "generated")


def reference_problem(arena, pose, model=P):
    """A StepProblem whose sweep is the reference kernel."""
    original = problem_module.StepSweep
    problem_module.StepSweep = reference_sweep.StepSweep
    try:
        return StepProblem(arena, pose, model)
    finally:
        problem_module.StepSweep = original


def near_poses(arena, rng, n_near=10, n_free=3):
    """Poses whose footprint clearance is in (0, 0.3] m, a few free ones and the start."""
    xmin, ymin, xmax, ymax = arena.bounds
    cand = np.column_stack([rng.uniform(xmin, xmax, 3000), rng.uniform(ymin, ymax, 3000),
                            rng.uniform(-np.pi, np.pi, 3000)])
    c = pose_clearance(arena, cand, P)
    return np.vstack([cand[(c > 0) & (c <= 0.3)][:n_near], cand[c > 0.3][:n_free],
                      arena.start_pose[None]])


def random_decisions(rng, n):
    X = P.xl + rng.random((n, 5)) * (np.array(P.xu) - np.array(P.xl))
    # some at the bounds: no turn, no push, the largest turns and pushes
    k = max(1, n // 10)
    X[:k, 0] = rng.choice([-P.alpha_max_rad, 0.0, P.alpha_max_rad], k)
    X[k:2 * k, 4] = rng.choice([0.0, P.d_max_m], len(X[k:2 * k]))
    return X


def assert_same_sweep(arena, pose, X, params=P):
    new, old = StepSweep(arena, pose, params), reference_sweep.StepSweep(arena, pose, params)
    pivot, mid, end = step_poses(pose, X, params)
    for cull in (True, False):
        a = new.evaluate(pivot, X[:, 0], mid, end, cull=cull)
        b = old.evaluate(pivot, X[:, 0], mid, end, cull=cull)
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]), (arena.name, pose)
        # not even the sign of a zero differs
        assert np.array_equal(np.signbit(a[0]), np.signbit(b[0]))
        assert np.array_equal(np.signbit(a[1]), np.signbit(b[1]))


@pytest.mark.parametrize("name", ARENAS)
def test_sweep_and_objectives_bit_identical(name):
    arena = load_arena(name)
    rng = np.random.default_rng(sum(map(ord, name)))
    for pose in near_poses(arena, rng):
        new, old = StepProblem(arena, pose), reference_problem(arena, pose)
        for n in (1, 7, 100):
            X = random_decisions(rng, n)
            assert_same_sweep(arena, pose, X)
            a, b = new.evaluate(X, return_as_dictionary=True), old.evaluate(
                X, return_as_dictionary=True)
            assert np.array_equal(a["F"], b["F"]) and np.array_equal(a["G"], b["G"])


@pytest.mark.parametrize("seed", range(4))
def test_bit_identical_on_random_arenas_and_model_constants(seed):
    # other box and robot sizes, turn and push ranges, clearances, and thin slivers
    rng = np.random.default_rng(200 + seed)
    params = ModelParams(box_length_m=rng.uniform(0.5, 1.8), box_width_m=rng.uniform(0.4, 1.0),
                         contact_offset_m=0.15, robot_radius_m=rng.uniform(0.05, 0.3),
                         d1_min_m=0.02, alpha_max_rad=rng.uniform(0.3, np.pi / 2),
                         d_max_m=rng.uniform(0.5, 3.0), min_clearance_m=rng.uniform(0.0, 0.2))
    obstacles = random_triangles(rng, 8, [1.5, 1.5], [10.5, 6.5], size=1.2, sliver=0.02)
    arena = arena_from_mapping({"bounds": [0, 0, 12, 8], "start": [0.8, 0.8, 0],
                                "goal": [11.2, 7.2], "obstacles": obstacles}, name="random")
    xy = rng.uniform([0.5, 0.5], [11.5, 7.5], (400, 2))
    cand = np.column_stack([xy, rng.uniform(-np.pi, np.pi, 400)])
    clear = pose_clearance(arena, cand, params)
    poses = cand[clear > 0][:12]
    assert len(poses) >= 8
    for pose in poses:
        X = np.array(params.xl) + rng.random((60, 5)) * (np.array(params.xu) - params.xl)
        X[:6, 0] = 0.0  # no turn
        X[6:12, 4] = 0.0  # no push
        new, old = StepSweep(arena, pose, params), reference_sweep.StepSweep(arena, pose, params)
        pivot, mid, end = step_poses(pose, X, params)
        for cull in (True, False):
            a = new.evaluate(pivot, X[:, 0], mid, end, cull=cull)
            b = old.evaluate(pivot, X[:, 0], mid, end, cull=cull)
            for got, ref in zip(a, b, strict=True):
                assert np.array_equal(got, ref) and np.array_equal(np.signbit(got),
                                                                   np.signbit(ref))


def test_edge_cases_bit_identical():
    rng = np.random.default_rng(9)
    arena = load_arena("map1")
    obstacle = arena.obstacles[0]
    hl, hw = P.box_length_m / 2, P.box_width_m / 2
    vx, vy = obstacle[np.argmin(obstacle[:, 0])]
    poses = [
        # the box's front-right corner on an obstacle vertex: touching
        np.array([vx - hl, vy + hw, 0.0]),
        # overlapping an obstacle: every candidate is infeasible
        np.array([*obstacle.mean(axis=0), 0.3]),
        # against a wall, and in a corner of the walls
        np.array([arena.bounds[0] + hl + 0.05, 3.0, 0.0]),
        np.array([arena.bounds[2] - hl, arena.bounds[3] - hw, 0.0]),
    ]
    for pose in poses:
        for X in (random_decisions(rng, 1), random_decisions(rng, 100),
                  np.array([[0.0, P.contact_offset_m, P.f_rot_max_n, P.f_trans_max_n, 0.0]])):
            assert_same_sweep(arena, pose, X)
    # the overlapping pose is infeasible for every candidate, in both kernels
    X = random_decisions(rng, 100)
    a = StepProblem(arena, poses[1]).evaluate(X, return_as_dictionary=True)
    assert np.all(a["G"] > 0)


def test_compiled_minimum_and_maximum_follow_numpy_on_signed_zeros_and_nan():
    # the compiled kernel's _mn/_mx must pick the same operand as np.minimum/np.maximum for
    # every pair of special values: the sign of a zero (b on ties) and NaN included
    from boxpush.sweep_kernels import _mn, _mx

    values = [0.0, -0.0, 1.0, -1.0, np.inf, -np.inf, np.nan]
    for a, b in itertools.product(values, repeat=2):
        for ours, ref in ((_mn(a, b), np.minimum(a, b)), (_mx(a, b), np.maximum(a, b))):
            assert np.array_equal(ours, ref, equal_nan=True), (a, b)
            assert np.signbit(ours) == np.signbit(ref), (a, b)


def test_compiled_point_segment_sq_matches_numpy():
    from boxpush.sweep_kernels import _point_segment_sq

    rng = np.random.default_rng(4)
    wx, wy, ex, ey = rng.normal(size=(4, 300))
    ex[:20] = ey[:20] = 0.0  # degenerate segments
    wx[20:40], wy[20:40] = 0.0, 0.0  # at the start: t exactly 0
    len2 = ex * ex + ey * ey
    il2 = 1.0 / np.where(len2 > 0, len2, 1.0)
    ours = np.array([_point_segment_sq(*v) for v in zip(wx, wy, ex, ey, il2, strict=True)])
    assert np.array_equal(ours, point_segment_sq(wx, wy, ex, ey, il2))


def test_point_segment_sq_matches_the_clip_formula():
    rng = np.random.default_rng(3)
    wx, wy = rng.normal(size=(2, 50, 6))
    ex, ey = rng.normal(size=(2, 50, 1))
    ex[:5] = 0.0  # degenerate segments
    ey[:5] = 0.0
    len2 = ex * ex + ey * ey
    il2 = 1.0 / np.where(len2 > 0, len2, 1.0)
    # points at the segments' ends and on them: t exactly 0 and 1
    wx[5:10, 0], wy[5:10, 0] = 0.0, 0.0
    wx[10:15, 0], wy[10:15, 0] = ex[10:15, 0], ey[10:15, 0]
    assert np.array_equal(point_segment_sq(wx, wy, ex, ey, il2),
                          reference_sweep.point_segment_sq(wx, wy, ex, ey, il2))


def test_compiled_kernels_fall_back_to_no_cache_where_none_can_be_written():
    # a function numba cannot cache (no source file: no cache folder to find) still compiles
    from boxpush.sweep_kernels import _Compiled

    namespace = {}
    exec("def twice(x):\n    return 2.0 * x\n", namespace)  # noqa: S102  (defined in <string>)
    assert _Compiled(namespace["twice"])(1.5) == 3.0


def test_a_broken_numba_cache_file_is_a_warning_not_a_traceback(tmp_path):
    # the kernels' cache files truncated or overwritten: the next process warns once,
    # compiles without the cache and gives the same value
    module = tmp_path / "kernel_mod.py"
    module.write_text("from boxpush.sweep_kernels import _Compiled\n\n\n"
                      "@_Compiled\ndef twice(x):\n    return 2.0 * x\n")
    run = [sys.executable, "-c", "import kernel_mod; print(kernel_mod.twice(1.5))"]
    first = subprocess.run(run, cwd=tmp_path, capture_output=True, text=True, check=True)
    assert first.stdout.strip() == "3.0" and "Warning" not in first.stderr
    caches = list((tmp_path / "__pycache__").glob("kernel_mod.twice-*"))
    assert {p.suffix for p in caches} == {".nbi", ".nbc"}
    for path in caches:
        path.write_bytes(b"garbage\n")
    second = subprocess.run(run, cwd=tmp_path, capture_output=True, text=True)
    assert second.returncode == 0, second.stderr
    assert second.stdout.strip() == "3.0"
    assert "numba's cache of twice cannot be used" in second.stderr
    assert "Traceback" not in second.stderr


def test_a_batch_of_one_keeps_the_sign_of_a_zero():
    # found by review: with one move, numpy's best.min(0) over an (M, 1) array runs in SIMD
    # order, so the order of minima decides whether a touching move's 0 is +0 or -0
    params = ModelParams(box_length_m=1.0, box_width_m=0.5, contact_offset_m=0.125,
                         robot_radius_m=0.125, d1_min_m=0.0625, alpha_max_rad=np.pi / 2,
                         d_max_m=2.0, min_clearance_m=0.0625)

    def square(x, y, h):
        return [[x, y], [x + h, y], [x + h, y + h], [x, y + h]]

    arena = arena_from_mapping({"bounds": [0, 0, 8, 8], "start": [0.8, 0.8, 0], "goal": [7, 7],
                                "obstacles": [square(5.3125, 4.25, 0.3125),
                                              square(4.8125, 2.9375, 0.25),
                                              square(4.625, 4.3125, 0.3125)]},
                               name="squares", check_free=False)
    pose = np.array([4.0, 4.0, np.pi])
    X = np.array([[np.pi / 2, 0.1875, 50.0, 50.0, 0.25]])
    assert_same_sweep(arena, pose, X, params)
    # and every batch of one from a grid of exact decisions at that pose
    for a, d1, d in itertools.product(np.linspace(-np.pi / 2, np.pi / 2, 9), (0.0625, 0.1875),
                                      np.linspace(0, 2, 9)):
        assert_same_sweep(arena, pose, np.array([[a, d1, 50.0, 50.0, d]]), params)


def test_inputs_of_mismatched_lengths_are_refused():
    arena = load_arena("map1")
    sweep = StepSweep(arena, arena.start_pose, P)
    X = random_decisions(np.random.default_rng(0), 5)
    pivot, mid, end = step_poses(arena.start_pose, X, P)
    with pytest.raises(ValueError, match="expected"):
        sweep.evaluate(pivot, X[:, 0], mid, end[:2])
    with pytest.raises(ValueError, match="expected"):
        sweep.evaluate(pivot, np.zeros(50), mid, end)


def test_an_error_that_is_not_the_caches_is_raised_without_the_cache_warning(recwarn):
    from boxpush.sweep_kernels import sweep_finish

    with pytest.raises(Exception) as caught:  # numba's typing error: a wrong argument count
        sweep_finish(np.zeros((2, 2)))
    assert "cache" not in str(caught.value).lower()
    assert not [w for w in recwarn if "numba's cache" in str(w.message)]
