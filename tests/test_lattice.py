"""The lattice distance: its values, its heading awareness, its cache and size bound, its runs."""

import math
import os

import numpy as np
import pytest
import shapely
from pymoo.algorithms.moo.nsga2 import NSGA2

from boxpush import ModelParams, PlanSettings, arena_from_mapping, load_arena, plan
from boxpush.distances.lattice import (
    LatticeDistance,
    LatticeSettings,
    build_cost_to_go,
    cache_key,
    lattice_size_check,
    load_or_build,
)
from boxpush.errors import ArgumentError, CacheNotWritten
from boxpush.kinematics import body_points, to_world
from boxpush.mopso import MOPSO

M = ModelParams()
EMPTY = arena_from_mapping({"bounds": [0, 0, 10, 6], "start": [2, 2, 0], "goal": [8, 4]},
                           name="empty")


def shapely_clearance(arena, pose):
    """Footprint clearance by shapely: box polygon and robot discs against walls, obstacles."""
    body, radii = body_points(M)
    pts = to_world(np.asarray(pose, float), body)
    foot = shapely.union_all([shapely.Polygon(pts[:4])]
                             + [shapely.Point(*p).buffer(r, 256) for p, r in
                                zip(pts[4:], radii[4:], strict=True)])
    xmin, ymin, xmax, ymax = arena.bounds
    walls = shapely.box(xmin - 5, ymin - 5, xmax + 5, ymax + 5).difference(
        shapely.box(xmin, ymin, xmax, ymax))
    geoms = [walls] + [shapely.Polygon(o) for o in arena.obstacles]
    return min(foot.distance(g) for g in geoms)


@pytest.fixture
def settings(tmp_path):
    return LatticeSettings(cache_dir=str(tmp_path / "cache"))


def test_open_space_value_is_a_path_length_close_to_the_straight_line(settings):
    v = LatticeDistance(EMPTY, M, settings)
    rng = np.random.default_rng(1)
    poses = np.column_stack([rng.uniform(1.5, 8.5, 200), rng.uniform(1.5, 4.5, 200),
                             rng.uniform(-math.pi, math.pi, 200)])
    s = v(poses)
    straight = np.hypot(*(poses[:, :2] - EMPTY.goal_xy).T)
    # a path length: never (much) below the straight line, which the grid's interpolation
    # can undercut by at most the goal radius plus a cell diagonal
    assert np.all(s >= straight - M.epsilon_m - math.hypot(0.2, 0.2))
    # facing the goal, the cost is near the straight line (within the grid's detours)
    facing = np.arctan2(*(EMPTY.goal_xy - poses[:, :2]).T[::-1])
    s_facing = v(np.column_stack([poses[:, :2], facing]))
    far = straight > 2
    assert np.all(s_facing[far] <= 1.15 * straight[far] + 0.5)
    # facing away, the box must turn round first: dearer
    s_away = v(np.column_stack([poses[:, :2], facing + math.pi]))
    assert np.all(s_away[far] > s_facing[far] + 0.5)


def test_nodes_are_free_exactly_where_shapely_says_the_footprint_has_room(settings):
    arena = load_arena("passage")
    raw = build_cost_to_go(arena, M, settings)
    nx, ny, nh = raw.shape
    rng = np.random.default_rng(0)
    need = M.min_clearance_m + settings.margin_m
    checked = 0
    for _ in range(300):
        i, j, k = rng.integers(0, nx), rng.integers(0, ny), rng.integers(0, nh)
        pose = (16 * i / (nx - 1), 10 * j / (ny - 1), 2 * math.pi * k / nh)
        c = shapely_clearance(arena, pose)
        if abs(c - need) < 1e-3:
            continue  # too close to the threshold to call
        checked += 1
        if c < need:
            assert raw[i, j, k] == np.inf, (pose, c)
    assert checked > 250


def test_inside_the_passage_only_headings_along_its_axis_have_a_way_on(settings):
    arena = load_arena("passage")
    d = LatticeDistance(arena, M, settings)
    for x in (8.0, 9.0, 10.0):
        assert np.isfinite(d.node_value(np.array([x, 5.0, 0.0])))
        for th in (0.196, -0.196, 0.39, math.pi / 2):  # (facing back it can leave)
            assert d.node_value(np.array([x, 5.0, th])) == np.inf
            # and the interpolated S there carries the dead-end penalty
            assert d(np.array([x, 5.0, th])) > d(np.array([x, 5.0, 0.0])) + 5.0
        # shapely agrees that a box turned by one heading bin does not fit in there
        assert shapely_clearance(arena, (x, 5.0, 0.196)) < M.min_clearance_m + 1e-9
        assert shapely_clearance(arena, (x, 5.0, 0.0)) == pytest.approx(0.15, abs=1e-6)
    # facing into the wall beside the mouth, the box has no way on either
    assert d(np.array([6.3, 3.0, 0.0])) > d(np.array([6.3, 5.0, 0.0])) + 5.0


def test_cost_map_follows_the_recording_interface(settings):
    arena = load_arena("utrap")
    d = LatticeDistance(arena, M, settings)
    values, extent = d.cost_map()
    assert extent == arena.bounds
    nx, ny = values.shape
    assert values.shape == d.raw.shape[:2]
    np.testing.assert_array_equal(values, d.raw.min(axis=2))
    # node (i, j) sits at x = xmin + i (xmax - xmin)/(nx - 1): inside an obstacle it is inf,
    # at the goal it is ~0
    xmin, ymin, xmax, ymax = extent
    i, j = round((12.2 - xmin) / (xmax - xmin) * (nx - 1)), round(6.0 / (ymax - ymin) * (ny - 1))
    assert values[i, j] == np.inf
    gi = round((16.0 - xmin) / (xmax - xmin) * (nx - 1))
    assert values[gi, j] < 0.01


def test_cache_is_reused_and_keyed_by_everything_that_changes_the_values(settings, tmp_path):
    arena = load_arena("utrap")
    first, hit = load_or_build(arena, M, settings)
    assert not hit
    files = os.listdir(tmp_path / "cache")
    assert len(files) == 1 and files[0].endswith(".npy")  # no temporary file left behind
    again, hit = load_or_build(arena, M, settings)
    assert hit
    np.testing.assert_array_equal(first, again)
    base = cache_key(arena, M, settings)
    assert cache_key(arena, M, LatticeSettings(headings=16)) != base
    assert cache_key(arena, ModelParams(box_width_m=0.7), settings) != base
    assert cache_key(load_arena("slalom"), M, settings) != base
    # settings that do not change the values share the file
    assert cache_key(arena, M, LatticeSettings(max_nodes=10**7, cache_dir="/x")) == base
    # a corrupt file is rebuilt, not trusted
    (tmp_path / "cache" / files[0]).write_bytes(b"not a numpy file")
    rebuilt, hit = load_or_build(arena, M, settings)
    assert not hit
    np.testing.assert_array_equal(rebuilt, first)


def test_cache_dir_from_the_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("BOXPUSH_LATTICE_CACHE", str(tmp_path / "env"))
    load_or_build(EMPTY, M, LatticeSettings())
    assert len(os.listdir(tmp_path / "env")) == 1


def test_size_check_names_the_field_and_the_size_before_allocating():
    big = arena_from_mapping({"bounds": [0, 0, 2000, 2000], "start": [2, 2, 0],
                              "goal": [8, 4]}, name="huge")
    with pytest.raises(ArgumentError) as info:
        lattice_size_check(big, M, LatticeSettings())
    err = info.value
    assert err.name == "cell_m" and err.value == 0.2
    assert "3,200,640,032 nodes" in err.rule  # (2000 / 0.2 + 1)^2 x 32
    assert "over max_nodes=4,000,000;" in err.rule
    # the caller names the fields its way, the limit in the rule too (nothing is parsed)
    named = err.renamed(lambda field: f"planner.lattice_{field}")
    assert named.key == "planner.lattice_cell_m" and named.value == 0.2
    assert "over planner.lattice_max_nodes=4,000,000;" in named.rule
    assert lattice_size_check(EMPTY, M, LatticeSettings()) == 51 * 31 * 32
    with pytest.raises(ArgumentError) as info:
        lattice_size_check(EMPTY, M, LatticeSettings(headings=30))
    assert info.value.name == "headings"
    with pytest.raises(ArgumentError) as info:
        lattice_size_check(EMPTY, M, LatticeSettings(turn_bins=9))
    assert info.value.name == "turn_bins"


def test_cli_rejects_an_oversized_lattice_with_one_line(tmp_path):
    import subprocess
    import sys
    out = subprocess.run([sys.executable, "-m", "experiments", "run", "arena=large",
                          "planner.distance=lattice", "planner.lattice_cell_m=0.05",
                          f"hydra.run.dir={tmp_path / 'run'}"], capture_output=True, text=True,
                         cwd=os.path.dirname(os.path.dirname(__file__)))
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert lines[-1].startswith("error: planner.lattice_cell_m=0.05: the lattice of arena large")
    assert "Traceback" not in out.stderr
    assert not (tmp_path / "run").exists()


REDUCED = {"passage": (0,), "utrap": (0,), "slalom": (0,)}  # seeds


@pytest.mark.parametrize("name", sorted(REDUCED))
@pytest.mark.parametrize("algorithm", ["mopso", "nsga2"])
def test_lattice_gets_through_at_a_reduced_budget(name, algorithm, tmp_path):
    arena = load_arena(name)
    factory = ((lambda: MOPSO(pop_size=40)) if algorithm == "mopso"
               else (lambda: NSGA2(pop_size=40)))
    for seed in REDUCED[name]:
        lattice = LatticeSettings(cache_dir=str(tmp_path))
        traj = plan(arena, factory, seed,
                    PlanSettings(evaluations=2000, distance="lattice", lattice=lattice),
                    keep_history=False)
        assert traj.status == "reached", (name, algorithm, seed, traj.message)
        assert math.dist(traj.final_pose[:2], arena.goal) <= M.epsilon_m


@pytest.mark.parametrize("name", ["utrap", "slalom"])
def test_straight_line_distance_gets_stuck_where_the_lattice_gets_through(name):
    traj = plan(load_arena(name), NSGA2(pop_size=40), 0, PlanSettings(evaluations=2000),
                keep_history=False)
    assert traj.status == "stuck"


@pytest.mark.slow
@pytest.mark.parametrize("name", ["passage", "utrap", "slalom", "large"])
@pytest.mark.parametrize("algorithm", ["mopso", "nsga2"])
def test_lattice_gets_through_at_the_default_budget(name, algorithm, tmp_path):
    arena = load_arena(name)
    factory = ((lambda: MOPSO(pop_size=100)) if algorithm == "mopso"
               else (lambda: NSGA2(pop_size=100)))
    traj = plan(arena, factory, 0,
                PlanSettings(evaluations=10_000, max_steps=80 if name == "large" else 30,
                             distance="lattice", lattice=LatticeSettings(cache_dir=str(tmp_path))),
                keep_history=False)
    assert traj.status == "reached", traj.message


def random_arena(seed: int):
    """A 14 m x 9 m hall with 2-4 random convex obstacles between start and goal."""
    rng = np.random.default_rng(seed)
    obstacles = []
    for _ in range(int(rng.integers(2, 5))):
        c = rng.uniform([4.0, 1.0], [10.0, 8.0])
        k = int(rng.integers(3, 7))
        ang = np.arange(k) * 2 * math.pi / k + rng.uniform(0, 2 * math.pi)
        r = rng.uniform(0.6, 1.8)
        poly = np.column_stack([c[0] + r * np.cos(ang), c[1] + r * np.sin(ang)])
        obstacles.append(np.clip(poly, [0.0, 0.0], [14.0, 9.0]).round(3).tolist())
    start = [1.5, float(rng.uniform(1.5, 7.5)), float(rng.uniform(-1.0, 1.0))]
    goal = [12.5, float(rng.uniform(1.5, 7.5))]
    return arena_from_mapping({"bounds": [0, 0, 14, 9], "start": start, "goal": goal,
                               "obstacles": obstacles}, name=f"random{seed}")


def lattice_has_path(arena, settings):
    from boxpush import pose_clearance
    if pose_clearance(arena, arena.start_pose, M) < M.min_clearance_m:
        return False
    return bool(np.isfinite(LatticeDistance(arena, M, settings).node_value(arena.start_pose)))


def _property(seeds, settings, evaluations, pop):
    tried = 0
    for seed in seeds:
        try:
            arena = random_arena(seed)
        except ValueError:
            continue  # start or goal inside an obstacle: not an arena
        if not lattice_has_path(arena, settings):
            continue
        tried += 1
        factory = (lambda: MOPSO(pop_size=pop)) if seed % 2 else (lambda: NSGA2(pop_size=pop))
        traj = plan(arena, factory, seed,
                    PlanSettings(evaluations=evaluations, distance="lattice", lattice=settings),
                    keep_history=False)
        assert traj.status == "reached", (seed, traj.message, traj.final_pose)
    return tried


def test_random_arenas_with_a_lattice_path_are_solved(settings):
    assert _property(range(4), settings, 2000, 40) >= 2


@pytest.mark.slow
def test_random_arenas_with_a_lattice_path_are_solved_at_the_default_budget(settings):
    assert _property(range(4, 24), settings, 10_000, 100) >= 10


def test_geodesic_cost_map_follows_the_same_interface():
    from boxpush.distances import GeodesicDistance
    arena = load_arena("utrap")
    g = GeodesicDistance(arena, M)
    values, (xmin, ymin, xmax, ymax) = g.cost_map()
    nx, ny = values.shape
    assert (xmin, ymin) == arena.bounds[:2] and xmax >= arena.bounds[2] - 1e-9
    step_x, step_y = (xmax - xmin) / (nx - 1), (ymax - ymin) / (ny - 1)
    assert step_x == pytest.approx(0.1) and step_y == pytest.approx(0.1)
    # inside the U's base: blocked; elsewhere the field's own values
    assert values[round((12.2 - xmin) / step_x), round(6.0 / step_y)] == np.inf
    finite = np.isfinite(values)
    np.testing.assert_array_equal(values[finite], g.field[finite])
    # at a free node the value is the geodesic distance the planner reads there
    i, j = round((4.0 - xmin) / step_x), round((6.0 - ymin) / step_y)
    assert values[i, j] == pytest.approx(float(g(np.array([xmin + i * step_x,
                                                           ymin + j * step_y]))))


def test_an_unwritable_cache_is_a_typed_warning_and_the_values_are_still_built(tmp_path):
    (tmp_path / "file").write_text("x")  # a file where a folder should be: even root fails
    folder = tmp_path / "file" / "sub"
    with pytest.warns(CacheNotWritten) as caught:
        values, hit = load_or_build(EMPTY, M, LatticeSettings(cache_dir=str(folder)))
    assert not hit and np.isfinite(values).any()
    w = caught[0].message
    assert w.folder == str(folder) and w.reason == "Not a directory"
    assert len(str(w).splitlines()) == 1
    np.testing.assert_array_equal(values, load_or_build(EMPTY, M, LatticeSettings(
        cache_dir=str(tmp_path / "ok")))[0])


def test_a_big_build_says_its_size_estimate_and_progress(monkeypatch, caplog):
    import logging

    from boxpush.distances import lattice as lat

    monkeypatch.setattr(lat, "TALK_NODES", 1)  # every build talks, every heading reports
    monkeypatch.setattr(lat, "PROGRESS_EVERY_S", 0.0)
    arena = load_arena("utrap")
    settings = lat.LatticeSettings(cell_m=0.5, headings=8, turn_bins=1)
    with caplog.at_level(logging.INFO, logger="boxpush.distances.lattice"):
        lat.build_cost_to_go(arena, ModelParams(), settings)
    lines = [r.getMessage() for r in caplog.records if r.name == "boxpush.distances.lattice"]
    nx, ny, nh = lat._grid_shape(arena, settings)
    assert lines[0].startswith(f"lattice of arena utrap: {nx * ny * nh:,} nodes ({nx} x {ny} "
                               f"x {nh} headings), building it (about ")
    assert [int(m.split("heading ")[1].split(" of")[0]) for m in lines[1:]] == list(range(1, nh))


def test_a_big_geodesic_grid_says_its_size_and_estimate(monkeypatch, caplog):
    import logging

    from boxpush.distances import geodesic

    monkeypatch.setattr(geodesic, "TALK_CELLS", 1)
    with caplog.at_level(logging.INFO, logger="boxpush.distances.geodesic"):
        grid = geodesic.GeodesicDistance(load_arena("map1"), ModelParams(), cell_m=0.5)
    nx, ny = grid.shape
    (line,) = [r.getMessage() for r in caplog.records if r.name == "boxpush.distances.geodesic"]
    assert line.startswith(f"geodesic grid of arena map1: {nx * ny:,} cells ({nx} x {ny}), "
                           "building it (about ")
