"""Collision and clearance code against shapely and against dense sampling of the motion."""

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Point, Polygon, box

from boxpush import ModelParams, arena_from_mapping, pose_clearance
from boxpush.clearance import StepSweep
from boxpush.geometry import cross, dot, point_segment_distance, rotate
from boxpush.kinematics import body_points, box_corners, step_poses, to_world
from random_arenas import random_triangles

P = ModelParams()

# thin slivers and sharp corners are where an edge-based test would slip
ARENA = arena_from_mapping({
    "bounds": [0, 0, 12, 8], "start": [1.5, 1.5, 0.0], "goal": [10, 6],
    "obstacles": [
        [[4, 2], [6, 2], [6, 4], [4, 4]],
        [[7.0, 1.0], [7.05, 1.0], [7.05, 5.0], [7.0, 5.0]],  # 5 cm thin wall
        [[8.5, 5.0], [10.5, 5.5], [8.6, 5.2]],  # needle triangle
        [[2.0, 5.0], [3.5, 4.5], [4.0, 6.0], [3.0, 7.0], [1.8, 6.5]],
    ]}, name="thin")


# Reference arc kernels in plain vector form (cross products, no angles): checked here
# against dense sampling, then used to check the fast angle-based kernel of the sweep.


def in_arc(v: np.ndarray, a0: np.ndarray, a1: np.ndarray, sign: np.ndarray) -> np.ndarray:
    """True where direction v lies on the arc swept from unit a0 to a1 (sign of the turn).

    Valid for sweeps of at most pi/2 in magnitude (the model bounds |alpha| by pi/2), which
    is why the extra half-plane test dot(v, a0 + a1) > 0 is exact and rules out -a0.
    """
    return ((sign * cross(a0, v) >= 0) & (sign * cross(v, a1) >= 0)
            & (dot(v, a0 + a1) > 0))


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
    gap = np.where(far & on_seg & in_arc(v, a0, a1, sign), h - rho, np.inf)
    delta = np.sqrt(np.maximum(rho2 - h2, 0.0) / len2)
    hit = np.zeros(np.broadcast_shapes(gap.shape, delta.shape), dtype=bool)
    for sgn in (1.0, -1.0):
        t = tau + sgn * delta
        q = a + t[..., None] * e
        hit |= (t >= 0) & (t <= 1) & in_arc(q - centre, a0, a1, sign)
    return np.where(~far & hit, 0.0, gap)


def shapely_footprint(pose, params=P):
    body, radii = body_points(params)
    pts = to_world(np.asarray(pose), body)
    poly = Polygon(pts[:4])
    discs = [Point(*pts[k]).buffer(radii[k], quad_segs=256) for k in (4, 5)]
    return shapely.union_all([poly, *discs])


def shapely_clearance(pose, arena=ARENA):
    fp = shapely_footprint(pose)
    walls = box(*arena.bounds)
    if not fp.within(walls):
        return 0.0
    obs = [Polygon(o) for o in arena.obstacles]
    if any(fp.intersects(o) for o in obs):
        return 0.0
    return min([fp.distance(walls.exterior)] + [fp.distance(o) for o in obs])


def random_poses_near_obstacles(rng, n):
    """Poses whose centres lie within ~1.5 m of a random obstacle vertex or edge point."""
    out = []
    for _ in range(n):
        o = ARENA.obstacles[rng.integers(len(ARENA.obstacles))]
        i = rng.integers(len(o))
        t = rng.random() if rng.random() < 0.6 else 0.0  # corners get many samples
        p = o[i] + t * (np.roll(o, -1, 0)[i] - o[i])
        out.append([*(p + rng.normal(0, 0.8, 2)), rng.uniform(-np.pi, np.pi)])
    return np.array(out)


def test_pose_clearance_matches_shapely_on_random_poses():
    rng = np.random.default_rng(7)
    poses = random_poses_near_obstacles(rng, 2500)
    ours = pose_clearance(ARENA, poses, P)
    ref = np.array([shapely_clearance(p) for p in poses])
    # shapely's discs are 1024-gons: their distances may be up to r (1 - cos(pi/1024)) high
    tol = P.robot_radius_m * (1 - np.cos(np.pi / 1024)) + 1e-9
    np.testing.assert_allclose(ours, ref, atol=tol)
    touching = ref == 0
    assert 200 < touching.sum() < 2300  # both cases are well represented
    assert np.array_equal(ours == 0, touching)


def test_corner_contact_counts_as_touching():
    # the box's front-left corner exactly on the square obstacle's corner (4, 2)
    hl, hw = P.box_length_m / 2, P.box_width_m / 2
    pose = np.array([4 - hl, 2 - hw - 0.0, 0.0])
    assert shapely_clearance(pose) == 0.0
    assert float(pose_clearance(ARENA, pose, P)) == 0.0
    pose[1] -= 1e-6
    assert float(pose_clearance(ARENA, pose, P)) == pytest.approx(1e-6, abs=1e-9)


def test_point_segment_kernel_matches_shapely():
    rng = np.random.default_rng(3)
    p, a, b = (rng.uniform(0, 4, (3000, 2)) for _ in range(3))
    d = point_segment_distance(p, a, b)
    ref = np.array([Point(*p[i]).distance(LineString([a[i], b[i]])) for i in range(3000)])
    np.testing.assert_allclose(d, ref, atol=1e-12)


def test_arc_segment_distance_against_dense_arc_samples():
    rng = np.random.default_rng(5)
    n = 3000
    centre = rng.uniform(-1, 1, (n, 2))
    rho = rng.uniform(0.2, 2, n)
    phi = rng.uniform(-np.pi, np.pi, n)
    alpha = rng.uniform(-np.pi / 2, np.pi / 2, n)
    a, b = rng.uniform(-3, 3, (n, 2)), rng.uniform(-3, 3, (n, 2))
    a0 = np.column_stack([np.cos(phi), np.sin(phi)])
    a1 = rotate(a0, alpha)
    sign = np.where(alpha >= 0, 1.0, -1.0)
    interior = arc_segment_interior_distance(centre, rho, a0, a1, sign, a, b)
    # full arc-segment distance: interior terms plus every endpoint-to-other distance
    ts = np.linspace(0, 1, 4001)
    arc = centre[:, None] + rho[:, None, None] * rotate(a0[:, None], alpha[:, None] * ts)
    dense = point_segment_distance(arc, a[:, None], b[:, None]).min(1)
    ends = np.minimum(point_segment_distance(centre + rho[:, None] * a0, a, b),
                      point_segment_distance(centre + rho[:, None] * a1, a, b))
    ends = np.minimum(ends, np.minimum(np.linalg.norm(arc - a[:, None], axis=-1).min(1),
                                       np.linalg.norm(arc - b[:, None], axis=-1).min(1)))
    exact = np.minimum(interior, ends)
    step = rho * np.abs(alpha) / 4000  # arc length between samples
    assert np.all(exact <= dense + 1e-9)
    assert np.all(exact >= dense - step / 2 - 1e-9)


def dense_swept_clearance(pose, X, n_turn=300, n_push=150, arena=ARENA, params=P):
    """Least exact pose clearance over densely sampled poses of each move: (n,) and slack."""
    pose = np.asarray(pose)
    pivot, mid, end = step_poses(pose, X, params)
    t = np.linspace(0, 1, n_turn)
    centre = pivot[:, None] + rotate(pose[:2] - pivot[:, None], X[:, :1] * t)
    turn = np.concatenate([centre, (pose[2] + X[:, :1] * t)[..., None]], axis=-1)
    s = np.linspace(0, 1, n_push)
    push = mid[:, None] + (end - mid)[:, None] * s[None, :, None]
    poses = np.concatenate([turn, push], axis=1)
    clear = pose_clearance(arena, poses, params).min(1)
    body, radii = body_points(params)
    reach = (np.linalg.norm(to_world(pose, body) - pivot[:, None], axis=-1).max(1)
             + params.robot_radius_m)
    slack = np.maximum(reach * np.abs(X[:, 0]) / (n_turn - 1), X[:, 4] / (n_push - 1)) / 2
    return clear, slack


def check_culled(culled, full, params):
    """Culling pairs may only raise values that are at or above min_clearance_m."""
    low = full < params.min_clearance_m
    np.testing.assert_array_equal(culled[low], full[low])
    assert np.all(culled[~low] >= params.min_clearance_m)


def test_swept_clearance_brackets_dense_sampling_of_the_motion():
    rng = np.random.default_rng(11)
    checked = collide = 0
    for pose in random_poses_near_obstacles(rng, 120):
        if float(pose_clearance(ARENA, pose, P)) <= 0.02:
            continue
        sweep = StepSweep(ARENA, pose, P)
        lo, hi = np.array(P.xl), np.array(P.xu)
        X = lo + rng.random((40, 5)) * (hi - lo)
        pivot, mid, end = step_poses(pose, X, P)
        swept, final = sweep.evaluate(pivot, X[:, 0], mid, end, cull=False)
        culled, final_c = sweep.evaluate(pivot, X[:, 0], mid, end)
        check_culled(culled, swept, P)
        np.testing.assert_array_equal(final_c, final)
        dense, slack = dense_swept_clearance(pose, X)
        ours = np.maximum(swept, 0.0)  # dense sampling reports overlaps as 0
        # exact value can only be below every sample and above them minus the slack
        assert np.all(ours <= dense + 1e-9)
        assert np.all(ours >= dense - slack - 1e-9)
        # where the move is collision-free, the final-pose value is the exact clearance
        ok = swept > 0
        np.testing.assert_allclose(final[ok], pose_clearance(ARENA, end[ok], P),
                                   atol=1e-9, rtol=0, err_msg="final-pose clearance")
        checked += len(X)
        collide += int(np.sum(dense == 0))
    assert checked > 1000 and collide > 100


def test_thin_wall_cannot_be_jumped_by_a_long_push():
    # the box sits left of the 5 cm wall at x = 7 and pushes 1.8 m right straight through it:
    # start and end poses are both clear, only the sweep sees the wall
    pose = np.array([7.0 - 0.6 - 0.15, 4.5, 0.0])
    X = np.array([[0.0, 0.25, 50.0, 50.0, 1.8]])
    pivot, mid, end = step_poses(pose, X, P)
    assert float(pose_clearance(ARENA, pose, P)) > 0
    assert float(pose_clearance(ARENA, end[0], P)) > 0
    swept, _ = StepSweep(ARENA, pose, P).evaluate(pivot, X[:, 0], mid, end)
    assert swept[0] <= 0


def test_corners_in_step_sweep_are_the_box_corners():
    pose = np.array([3.0, 1.0, 0.4])
    np.testing.assert_allclose(StepSweep(ARENA, pose, P).box_a0, box_corners(pose, P))


def test_sweep_arc_kernel_equals_vector_reference_kernel():
    # boxpush.sweep_kernels._arc_segment works on angles (fast, compiled), geometry's
    # reference on cross products; random arcs of every orientation against random segments
    from boxpush.sweep_kernels import _arc_segment, _foot, _ratio

    rng = np.random.default_rng(17)
    n, a_count, s_count = 400, 6, 9
    centre = rng.uniform(-1, 1, (n, 2))
    rho = rng.uniform(0.05, 2.5, (n, a_count))
    th0 = rng.uniform(-np.pi, np.pi, (n, a_count))
    alpha = rng.uniform(-np.pi / 2, np.pi / 2, n)
    a = rng.uniform(-3, 3, (s_count, 2))
    b = a + rng.normal(0, 1.5, (s_count, 2))
    sign = np.where(alpha >= 0, 1.0, -1.0)
    sweep = np.abs(alpha)
    e = b - a
    il2 = 1.0 / np.sum(e * e, axis=1)
    got = np.empty((s_count, n, a_count))
    for j in range(s_count):
        for i in range(n):
            tau, fx, fy, h, orient = _foot(*centre[i], *a[j], *e[j], il2[j])
            thf = np.arctan2(fy, fx)
            for k in range(a_count):
                got[j, i, k] = _arc_segment(rho[i, k], th0[i, k], sign[i], sweep[i],
                                            sweep[i] - 2 * np.pi, h, tau, thf, orient,
                                            np.sqrt(il2[j]), np.arccos(_ratio(h, rho[i, k])))
    a0 = np.stack([np.cos(th0), np.sin(th0)], axis=-1)  # (n, A, 2)
    a1 = rotate(a0, alpha[:, None])
    ref = arc_segment_interior_distance(centre[:, None, None], rho[:, :, None],
                                        a0[:, :, None], a1[:, :, None],
                                        sign[:, None, None], a[None, None], b[None, None])
    ref = np.moveaxis(ref, -1, 0)  # (S, n, A)
    assert np.isfinite(ref).mean() > 0.05 and (ref == 0).mean() > 0.01
    np.testing.assert_allclose(got, ref, atol=1e-9)


@pytest.mark.parametrize("seed", [0, 1])
def test_swept_clearance_on_random_arenas_and_constants(seed):
    # random convex obstacles (triangles and thin slivers) and other box/robot sizes
    rng = np.random.default_rng(100 + seed)
    params = ModelParams(box_length_m=rng.uniform(0.6, 1.6), box_width_m=rng.uniform(0.5, 1.0),
                         contact_offset_m=0.2, robot_radius_m=rng.uniform(0.05, 0.25),
                         d1_min_m=0.03, alpha_max_rad=np.pi / 2, d_max_m=2.5)
    obstacles = random_triangles(rng, 6, [2, 2], [10, 6], size=1.0, sliver=0.05)
    arena = arena_from_mapping({"bounds": [0, 0, 12, 8], "start": [0.5, 0.5, 0],
                                "goal": [11.5, 7.5], "obstacles": obstacles}, name="random")
    checked = collide = 0
    for _ in range(30):
        pose = np.array([*rng.uniform([1, 1], [11, 7]), rng.uniform(-np.pi, np.pi)])
        if float(pose_clearance(arena, pose, params)) <= 0.02:
            continue
        X = np.array(params.xl) + rng.random((30, 5)) * (np.array(params.xu) - params.xl)
        pivot, mid, end = step_poses(pose, X, params)
        sweep = StepSweep(arena, pose, params)
        swept, _ = sweep.evaluate(pivot, X[:, 0], mid, end, cull=False)
        check_culled(sweep.evaluate(pivot, X[:, 0], mid, end)[0], swept, params)
        dense, slack = dense_swept_clearance(pose, X, n_turn=200, n_push=100, arena=arena,
                                             params=params)
        ours = np.maximum(swept, 0.0)
        assert np.all(ours <= dense + 1e-9)
        assert np.all(ours >= dense - slack - 1e-9)
        checked += len(X)
        collide += int(np.sum(dense == 0))
    assert checked >= 300 and collide > 20
