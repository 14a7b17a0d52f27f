"""The rerun recording: read a written .rrd back and check its entities, timelines and values."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import rerun as rr
from pymoo.algorithms.moo.nsga2 import NSGA2
from rerun.chunk import RrdReader
from shapely.geometry import LineString, Point, Polygon

import boxpush
from boxpush.kinematics import body_points, box_corners, contact_points, to_world
from experiments.viz import recording
from experiments.viz.blueprint import blueprint_holds_play_state
from experiments.viz.recording import write_recording

STATIC = ("/world/arena/walls", "/world/arena/obstacles", "/world/goal", "/world/goal/epsilon",
          "/world/scale", "/run/summary")
PER_STEP = ("/world/box", "/world/box/heading", "/world/robots", "/world/forces",
            "/world/path", "/world/path/steps", "/optim/front", "/optim/chosen")


@pytest.fixture(scope="module", autouse=True)
def strict_rerun():
    # rerun only warns about bad data by default; here it must raise
    was = rr.strict_mode()
    rr.set_strict_mode(True)
    yield
    rr.set_strict_mode(was)


@pytest.fixture(scope="module")
def run() -> tuple[boxpush.Arena, boxpush.Trajectory, boxpush.ModelParams]:
    arena = boxpush.load_arena("map1")
    traj = boxpush.plan(arena, NSGA2(pop_size=20), seed=0,
                        settings=boxpush.PlanSettings(evaluations=300, max_steps=3))
    assert len(traj.steps) == 3 and all(s.history for s in traj.steps)
    return arena, traj, boxpush.ModelParams()


SUMMARY = {"algorithm": "nsga2", "seed": 0, "distance": "euclidean", "budget_evaluations": 300,
           "min_clearance_m": 0.5, "config": {"algorithm": {"name": "nsga2", "pop_size": 20}}}


@pytest.fixture(scope="module")
def rrd(run, tmp_path_factory):
    arena, traj, model = run
    path = tmp_path_factory.mktemp("rec") / "recording.rrd"
    write_recording(path, arena, traj, model, recording_id="map1_nsga2_seed0", summary=SUMMARY)
    return path


@pytest.fixture(scope="module")
def chunks(rrd):
    return RrdReader(rrd).stream().to_chunks()


def rows(chunks, entity: str, timeline: str = "step") -> list[dict]:
    """All temporal rows of an entity that carry ``timeline``, in time order."""
    out = []
    for c in chunks:
        if c.entity_path == entity and not c.is_static and timeline in c.timeline_names:
            d = c.to_record_batch().to_pydict()
            out += [{k: v[i] for k, v in d.items()} for i in range(c.num_rows)]
    return sorted(out, key=lambda r: r[timeline])


def static(chunks, entity: str) -> dict:
    out: dict = {}
    for c in chunks:
        if c.entity_path == entity and c.is_static:
            d = c.to_record_batch().to_pydict()
            out.update({k: v[-1] for k, v in d.items()})
    assert out, entity
    return out


def at(chunks, entity: str, step: int) -> dict:
    found = [r for r in rows(chunks, entity) if r["step"] == step]
    assert len(found) == 1, (entity, step, found)
    return found[0]


def blueprint_of(path) -> dict[str, dict]:
    """The blueprint's entities -> their (merged) component values."""
    reader = RrdReader(path)
    (bp,) = reader.blueprints()
    out: dict[str, dict] = {}
    for c in reader.stream(store=bp).to_chunks():
        d = c.to_record_batch().to_pydict()
        out.setdefault(c.entity_path, {}).update({k: v[-1] for k, v in d.items()})
    return out


def views(bp: dict[str, dict]) -> dict[str, dict]:
    """class identifier -> the view's components (and its properties under their names)."""
    out = {}
    for path, comps in bp.items():
        if path.startswith("/view/") and path.count("/") == 2:
            props = {k: v for p, c in bp.items() if p.startswith(path + "/") for k, v in c.items()}
            out[comps["ViewBlueprint:class_identifier"][0]] = {**comps, **props}
    return out


def hv2d(F: np.ndarray, ref: np.ndarray) -> float:
    """The dominated area by hand: sort by f1, sum the rectangles up to the reference."""
    P = np.array([p for p in np.asarray(F, dtype=float) if p[0] < ref[0] and p[1] < ref[1]])
    if not len(P):
        return 0.0
    P = P[np.lexsort((P[:, 1], P[:, 0]))]
    area, best = 0.0, ref[1]
    for i, (f1, f2) in enumerate(P):
        nxt = P[i + 1, 0] if i + 1 < len(P) else ref[0]
        best = min(best, f2)
        area += (nxt - f1) * (ref[1] - best)
    return area


def test_file_holds_one_boxpush_recording_and_a_blueprint(rrd):
    reader = RrdReader(rrd)
    (rec,) = reader.recordings()
    assert (rec.application_id, rec.recording_id) == ("boxpush", "map1_nsga2_seed0")
    (bp,) = reader.blueprints()
    assert bp.application_id == "boxpush"


def test_blueprint_has_the_four_views_and_opens_paused_on_evaluations(run, rrd):
    arena, traj, _ = run
    bp = blueprint_of(rrd)
    v = views(bp)
    assert sorted(v) == ["2D", "3D", "TextDocument", "TimeSeries"]
    assert v["3D"]["ViewBlueprint:space_origin"] == ["world"]
    assert v["TimeSeries"]["ViewBlueprint:space_origin"] == ["optim/progress"]
    assert v["TextDocument"]["ViewBlueprint:space_origin"] == ["run"]
    panel = bp["/time_panel"]
    assert panel["TimePanelBlueprint:timeline"] == ["evaluations"]
    if blueprint_holds_play_state():
        assert panel["TimePanelBlueprint:play_state"] == [1]  # PlayState.Paused, not "Live"
    else:  # rerun >= 0.45: no play state in a blueprint (the viewer's default applies)
        assert "TimePanelBlueprint:play_state" not in panel


def test_arena_view_is_a_fixed_top_down_camera_over_the_arena_with_a_metre_grid(run, rrd):
    arena, _, _ = run
    v = views(blueprint_of(rrd))["3D"]
    xmin, ymin, xmax, ymax = arena.bounds
    centre = [(xmin + xmax) / 2, (ymin + ymax) / 2]
    (pos,) = v["EyeControls3D:position"]
    (target,) = v["EyeControls3D:look_target"]
    assert np.allclose(target, centre + [0.0]) and np.allclose(pos[:2], centre)
    assert pos[2] > 0.5 * max(xmax - xmin, ymax - ymin)  # high enough to see it all
    assert np.allclose(v["EyeControls3D:eye_up"][0], [0, 1, 0])  # +y up on screen
    assert v["LineGrid3D:spacing"] == [1.0] and v["LineGrid3D:visible"] == [True]
    assert np.allclose(v["LineGrid3D:plane"][0], [0, 0, 1, 0])  # the plane z = 0


def test_progress_view_shows_the_whole_run_on_a_fixed_unit_axis(run, rrd):
    _, traj, _ = run
    v = views(blueprint_of(rrd))["TimeSeries"]
    (ranges,) = v["VisibleTimeRanges:ranges"]
    assert ranges["timeline"] == "evaluations"
    assert ranges["range"] == {"start": None, "end": None}  # infinite both ways
    assert v["TimeAxis:view_range"][0] == {"start": 0, "end": traj.evaluations}
    assert np.allclose(v["ScalarAxis:range"][0], [0.0, 1.1])


def test_expected_entities_exist(chunks):
    paths = {c.entity_path for c in chunks}
    expected = set(STATIC) | set(PER_STEP) | {"/world/pivot", "/optim/reference",
                                              "/optim/axes/ticks", "/optim/progress/front",
                                              "/optim/progress/step_start", "/optim/key"}
    assert expected <= paths, expected - paths
    assert "/world/cost_to_go" not in paths  # no cost map given


def test_scenery_is_static_and_steps_are_not(chunks):
    for entity in STATIC:
        cs = [c for c in chunks if c.entity_path == entity]
        assert cs and all(c.is_static and not c.timeline_names for c in cs), entity
    for entity in PER_STEP:
        cs = [c for c in chunks if c.entity_path == entity]
        assert cs and not any(c.is_static for c in cs), entity


def test_true_coordinates_with_z_up_no_mirror(chunks):
    # the 3-D view needs no y flip: hover reads the arena's own (positive) coordinates
    for entity in ("/", "/world"):
        # rerun's ViewDir codes: 3 = right, 5 = forward, 1 = up (x right, y forward, z up)
        assert static(chunks, entity)["ViewCoordinates:xyz"] == [[3, 5, 1]]
    assert not any(c.entity_path == "/world" and "Transform3D:scale" in c.to_record_batch()
                   .schema.names for c in chunks)


def test_walls_and_obstacles_are_closed_polygons_in_the_plane(run, chunks):
    arena, _, _ = run
    (strip,) = static(chunks, "/world/arena/walls")["LineStrips3D:strips"]
    xmin, ymin, xmax, ymax = arena.bounds
    assert np.allclose(strip, [[xmin, ymin, 0], [xmax, ymin, 0], [xmax, ymax, 0],
                               [xmin, ymax, 0], [xmin, ymin, 0]])
    strips = static(chunks, "/world/arena/obstacles")["LineStrips3D:strips"]
    assert len(strips) == len(arena.obstacles)
    for s, o in zip(strips, arena.obstacles, strict=True):
        s = np.array(s)
        assert np.allclose(s[:-1, :2], o) and np.allclose(s[-1, :2], o[0])
        assert np.allclose(s[:, 2], 0.0)


def test_scale_labels_sit_outside_the_walls_every_5_m(run, chunks):
    arena, _, _ = run  # map1: 20 x 12 m
    d = static(chunks, "/world/scale")
    assert d["Points3D:labels"] == ["x=0", "x=5", "x=10", "x=15", "x=20", "y=0", "y=5", "y=10"]
    pts = np.array(d["Points3D:positions"])
    assert np.allclose(pts[:5, 0], [0, 5, 10, 15, 20]) and (pts[:5, 1] < 0).all()
    assert np.allclose(pts[5:, 1], [0, 5, 10]) and (pts[5:, 0] < 0).all()


def test_no_label_is_drawn_on_the_scenery_or_the_box(chunks):
    # piles of labels were unreadable: names live in the hover text only
    for entity in ("/world/arena/obstacles", "/world/goal", "/world/goal/epsilon"):
        assert static(chunks, entity)[entity_kind(entity) + ":show_labels"] == [False] or \
            static(chunks, entity)[entity_kind(entity) + ":show_labels"] is False
    for entity, kind in (("/world/box", "LineStrips3D"), ("/world/robots", "Points3D"),
                         ("/world/forces", "Arrows3D"), ("/world/pivot", "Points3D"),
                         ("/optim/chosen", "Points2D"), ("/optim/reference", "Points2D")):
        for r in rows(chunks, entity):
            if f"{kind}:show_labels" in r and r[f"{kind}:show_labels"] is not None:
                assert not np.any(r[f"{kind}:show_labels"]), entity
    goal = static(chunks, "/world/goal/epsilon")
    assert "epsilon = 0.3 m" in goal["LineStrips3D:labels"][0]  # still there, on hover


def entity_kind(entity: str) -> str:
    return "Points3D" if entity == "/world/goal" else "LineStrips3D"


def test_step_timeline_has_every_step_and_the_final_pose(run, chunks):
    _, traj, model = run
    n = len(traj.steps)
    box = rows(chunks, "/world/box")
    assert [r["step"] for r in box] == list(range(1, n + 2))
    # the pose BEFORE step k is shown at step k; the final pose at n + 1
    poses = list(traj.path())
    for r, pose in zip(box, poses, strict=True):
        corners = np.array(r["LineStrips3D:strips"][0])[:4, :2]
        assert np.allclose(corners, box_corners(pose, model))
        # the footprint is the box's rectangle, by shapely
        assert Polygon(corners).area == pytest.approx(model.box_length_m * model.box_width_m)
    robots = rows(chunks, "/world/robots")
    assert np.allclose(np.array(robots[0]["Points3D:positions"])[:, :2],
                       to_world(poses[0], body_points(model)[0][4:6]))
    assert np.allclose(robots[0]["Points3D:radii"], model.robot_radius_m)
    path = rows(chunks, "/world/path")
    assert [len(r["LineStrips3D:strips"][0]) for r in path] == list(range(1, n + 2))
    assert np.allclose(np.array(path[-1]["LineStrips3D:strips"][0])[:, :2], traj.path()[:, :2])


def test_heading_marker_points_along_the_heading_from_the_centre(run, chunks):
    _, traj, model = run
    for r, pose in zip(rows(chunks, "/world/box/heading"), traj.path(), strict=True):
        (o,), (v,) = r["Arrows3D:origins"], r["Arrows3D:vectors"]
        assert np.allclose(o[:2], pose[:2])
        assert math.atan2(v[1], v[0]) == pytest.approx(math.remainder(pose[2], 2 * math.pi),
                                                       abs=1e-6)
        assert 0 < math.hypot(v[0], v[1]) <= model.box_length_m / 2  # inside the box


def test_step_numbers_mark_the_poses_so_far(run, chunks):
    _, traj, _ = run
    marks = rows(chunks, "/world/path/steps")
    n = len(traj.steps)
    assert [r["Points3D:labels"] for r in marks] == (
        [[str(i) for i in range(1, k + 1)] for k in range(1, n + 1)]
        + [[str(i) for i in range(1, n + 1)]])  # the final pose is not numbered
    assert np.allclose(np.array(marks[-1]["Points3D:positions"])[:, :2], traj.path()[:n, :2])


def test_front_of_step_one_has_every_member_and_marks_the_chosen(run, chunks):
    _, traj, _ = run
    s = traj.steps[0]
    front = at(chunks, "/optim/front", 1)
    assert len(front["Points2D:positions"]) == len(s.front_F)
    assert np.allclose(front["f1_s"], s.front_F[:, 0])
    assert np.allclose(front["f2_J"], s.front_F[:, 1])
    xy = np.array(front["Points2D:positions"])
    assert xy.min() >= -1e-9 and xy.max() <= 1 + 1e-9  # scaled into the step's frame
    # the scaling keeps the order of both objectives
    assert np.array_equal(np.argsort(xy[:, 0], kind="stable"),
                          np.argsort(s.front_F[:, 0], kind="stable"))
    chosen = at(chunks, "/optim/chosen", 1)
    assert np.allclose(chosen["Points2D:positions"][0], xy[s.chosen])
    assert f"{s.front_F[s.chosen, 0]:.2f} s" in chosen["Points2D:labels"][0]
    assert chosen["Points2D:radii"][0] > front["Points2D:radii"][0]


def test_front_key_names_every_colour_once_without_overlap(chunks):
    key = static(chunks, "/optim/key")
    assert key["Points2D:labels"] == ["final front", "chosen", "null move (ref)",
                                      "front at cursor"]
    pts = np.array(key["Points2D:positions"])
    assert (pts[:, 0] > 1.0).all()  # right of the unit frame, clear of the points
    assert np.diff(pts[:, 1]).max() < -0.1  # one per row


def expected_arrows(step, model, arena):
    """Hand-worked arrows: (origin, vector [m]) per the contract and the recording's scale."""
    alpha, d1, f_rot, f_trans, d = step.decision
    full = 0.04 * max(arena.bounds[2] - arena.bounds[0], arena.bounds[3] - arena.bounds[1])

    def length(f):
        return full * min(f / 100.0, 1.0)  # 100 N = the largest force bound

    out = []
    if abs(alpha) >= 0.01:
        h = np.array([math.cos(step.pose[2]), math.sin(step.pose[2])])
        e, f = contact_points(step.pose, model)
        f2 = f_rot * d1 / (2 * model.contact_offset_m - d1)
        sgn = np.sign(alpha)
        out += [(e, -sgn * length(f_rot) * h), (f, sgn * length(f2) * h)]
    if d > 0:
        th = step.pose[2] + alpha
        out += [(None, length(f_trans) * np.array([math.cos(th), math.sin(th)]))] * 2
    return out


def test_force_arrows_are_proportional_and_capped_with_newtons_on_hover(run, chunks):
    arena, traj, model = run
    assert recording.ARROW_FULL_SCALE == 0.04 and recording.MIN_TURN_RAD == 0.01
    for s in traj.steps:
        r = at(chunks, "/world/forces", s.index + 1)
        origins = np.array(r["Arrows3D:origins"])[:, :2]
        vectors = np.array(r["Arrows3D:vectors"])[:, :2]
        expect = expected_arrows(s, model, arena)
        assert len(vectors) == len(expect)
        for (o, v), got_o, got_v in zip(expect, origins, vectors, strict=True):
            assert np.allclose(got_v, v)
            if o is not None:
                assert np.allclose(got_o, o)
        alpha, d1, f_rot, f_trans, _ = s.decision
        labels = r["Arrows3D:labels"]
        if abs(alpha) >= 0.01:
            f2 = f_rot * d1 / (2 * model.contact_offset_m - d1)
            assert labels[0] == f"R1 turn {f_rot:.1f} N"
            assert labels[1].startswith(f"R2 turn {f2:.1f} N")
            assert ("capped" in labels[1]) == (f2 > 100.0)
            assert np.allclose(r["force_N"][:2], [f_rot, f2])
        assert labels[-1] == f"R2 push {f_trans:.1f} N"
        # no arrow longer than the full scale, whatever the force
        assert np.linalg.norm(vectors, axis=1).max() <= 0.04 * 20.0 + 1e-9


def test_a_turn_too_small_to_see_gets_no_turn_arrows(run, tmp_path):
    arena, traj, model = run
    s = traj.steps[0]
    tiny = dataclasses.replace(s, decision=np.array([-2e-6, *s.decision[1:]]))
    t = dataclasses.replace(traj, steps=[tiny])
    path = tmp_path / "tiny.rrd"
    write_recording(path, arena, t, model, recording_id="tiny")
    r = at(RrdReader(path).stream().to_chunks(), "/world/forces", 1)
    assert [lab.split()[1] for lab in r["Arrows3D:labels"]] == ["push", "push"]


def test_nothing_is_pushed_at_the_final_pose(run, chunks):
    _, traj, _ = run
    final = len(traj.steps) + 1
    for entity in ("/world/forces", "/world/pivot"):
        last = rows(chunks, entity)[-1]
        assert last["step"] == final and "Clear:is_recursive" in last, entity
    # the last step's front stays on view at the end
    for entity in ("/optim/front", "/optim/chosen"):
        assert all("Clear:is_recursive" not in r for r in rows(chunks, entity)), entity


def test_progress_is_per_step_hypervolume_over_the_final_fronts(run, chunks):
    _, traj, _ = run
    offset = 0
    for s in traj.steps:
        entity = f"/optim/progress/hv/step_{s.index + 1:03d}"
        got = rows(chunks, entity, "evaluations")
        assert all("step" not in r for r in got)  # only on evaluations
        assert [r["evaluations"] for r in got] == [offset + n for n, _ in s.history]
        final = hv2d(s.front_F, s.reference_point)
        assert final == pytest.approx(s.hypervolume, rel=1e-9)
        assert np.allclose([r["Scalars:scalars"][0] for r in got],
                           [hv2d(F, s.reference_point) / final for _, F in s.history])
        # one series per step: nothing joins this step's line to the next one's
        assert all(offset <= r["evaluations"] <= offset + s.evaluations for r in got)
        style = static(chunks, entity)
        assert style["SeriesLines:names"] == [f"step {s.index + 1}"]
        offset += s.evaluations
    # consecutive steps alternate colours; step starts are marked at their first evaluation
    colours = [static(chunks, f"/optim/progress/hv/step_{k:03d}")["SeriesLines:colors"]
               for k in (1, 2)]
    assert colours[0] != colours[1]
    starts = rows(chunks, "/optim/progress/step_start", "evaluations")
    assert [r["evaluations"] for r in starts] == list(
        np.cumsum([0] + [s.evaluations for s in traj.steps[:-1]]))
    fronts = rows(chunks, "/optim/progress/front", "evaluations")
    assert [len(r["Points2D:positions"]) for r in fronts] == [
        len(F) for s in traj.steps for _, F in s.history]


def test_step_data_sits_at_the_start_of_its_evaluations(run, chunks):
    _, traj, _ = run
    starts = np.cumsum([0] + [s.evaluations for s in traj.steps])
    assert [r["evaluations"] for r in rows(chunks, "/world/box")] == list(starts)


def test_totals_panel_shows_status_totals_algorithm_settings_and_seed(run, chunks):
    _, traj, _ = run
    doc = static(chunks, "/run/summary")
    text = doc["TextDocument:text"][0] if isinstance(doc["TextDocument:text"], list) \
        else doc["TextDocument:text"]
    assert doc["TextDocument:media_type"] in ("text/markdown", ["text/markdown"])
    assert "map1 · nsga2 · seed 0" in text
    assert f"**{traj.status}**" in text
    assert f"| steps | {len(traj.steps)} |" in text
    energy = sum(s.components["f2"] for s in traj.steps) / 1000
    time = sum(s.components["f1"] for s in traj.steps)
    phys = sum(s.components["e1"] + s.components["e2"] for s in traj.steps) / 1000
    assert f"{energy:.3f} kJ" in text and f"{time:.2f} s" in text and f"{phys:.3f} kJ" in text
    assert "nsga2: pop_size=20" in text
    assert "| seed | 0 |" in text and "(300 per step)" in text
    assert "### Legend" in text


def test_totals_panel_without_a_summary_uses_the_trajectory(run, tmp_path):
    arena, traj, model = run
    path = tmp_path / "r.rrd"
    write_recording(path, arena, traj, model, recording_id="x")
    text = static(RrdReader(path).stream().to_chunks(), "/run/summary")["TextDocument:text"]
    text = text[0] if isinstance(text, list) else text
    assert f"| steps | {len(traj.steps)} |" in text and f"**{traj.status}**" in text


def test_cost_map_of_a_geodesic_distance_is_drawn_under_the_arena(run, tmp_path):
    arena, traj, model = run
    geo = boxpush.GeodesicDistance(arena, model, cell_m=0.25)
    values, extent = geo.cost_map()
    nx, ny = values.shape
    xmin, ymin, xmax, ymax = extent
    assert (xmin, ymin) == arena.bounds[:2]
    assert xmax == pytest.approx(xmin + 0.25 * (nx - 1)) and xmax >= arena.bounds[2]
    # independent check of the field: nodes that see the goal in a straight line (shapely,
    # obstacles inflated by the half box width) lie between the straight distance and the
    # 8-connected grid's worst case (x 1.0824) plus a cell
    inflated = [Polygon(o).buffer(model.box_width_m / 2) for o in arena.obstacles]
    goal = Point(arena.goal_xy)
    rng = np.random.default_rng(0)
    checked = 0
    for i, j in zip(rng.integers(0, nx, 200), rng.integers(0, ny, 200), strict=True):
        p = (xmin + 0.25 * i, ymin + 0.25 * j)
        if not (arena.bounds[0] + 0.4 <= p[0] <= arena.bounds[2] - 0.4
                and arena.bounds[1] + 0.4 <= p[1] <= arena.bounds[3] - 0.4):
            continue
        if any(LineString([p, goal.coords[0]]).intersects(o) for o in inflated):
            continue
        straight = goal.distance(Point(p))
        assert straight - 0.25 <= values[i, j] <= 1.0824 * straight + 0.25, (p, values[i, j])
        checked += 1
    assert checked > 20

    path = tmp_path / "geo.rrd"
    write_recording(path, arena, traj, model, recording_id="geo", cost_map=(values, extent))
    mesh = static(RrdReader(path).stream().to_chunks(), "/world/cost_to_go")
    verts = np.array(mesh["Mesh3D:vertex_positions"])
    assert len(verts) == nx * ny  # under HEAT_MAX_NODES per axis: every node
    assert np.allclose(verts[:, :2].min(axis=0), [xmin, ymin])
    assert np.allclose(verts[:, :2].max(axis=0), [xmax, ymax])
    assert (verts[:, 2] < 0).all()  # under the scenery
    tris = np.array(mesh["Mesh3D:triangle_indices"])
    assert len(tris) > 0
    # no drawn triangle has a corner inside an obstacle (shapely)
    used = np.unique(tris)
    polys = [Polygon(o) for o in arena.obstacles]
    assert not any(p.contains(Point(verts[k, :2])) for k in used[::7] for p in polys)
    # the node nearest the goal gets the colour of the smallest value
    from matplotlib import colormaps
    k = int(np.argmin(np.hypot(*(verts[:, :2] - arena.goal_xy).T)))
    colour = np.array(mesh["Mesh3D:vertex_colors"][k]).astype(np.uint32)
    rgba = [(colour >> s) & 255 for s in (24, 16, 8)]
    shown = values[np.isfinite(values)].max()  # upper end of the colour scale (all finite)
    expect = np.array(colormaps["viridis"](values.ravel()[k] / shown)[:3]) * 255
    assert np.allclose(rgba, expect, atol=3)


def test_cost_map_blocked_nodes_stay_uncoloured(run, tmp_path):
    arena, traj, model = run
    values = np.arange(12.0).reshape(4, 3)
    values[1, 1] = np.inf  # blocked
    path = tmp_path / "inf.rrd"
    write_recording(path, arena, traj, model, recording_id="inf",
                    cost_map=(values, (1.0, 1.0, 4.0, 3.0)))
    mesh = static(RrdReader(path).stream().to_chunks(), "/world/cost_to_go")
    verts = np.array(mesh["Mesh3D:vertex_positions"])
    assert np.allclose(verts[4, :2], [2.0, 2.0])  # node (1, 1): x = 1 + 1 * 3/3, y = 1 + 1 * 2/2
    tris = np.array(mesh["Mesh3D:triangle_indices"])
    assert 4 not in tris
    # 3 x 2 cells, 2 triangles each; the blocked node touches 6 of the 12
    assert len(tris) == 6
    with pytest.raises(ValueError, match="cost_map values"):
        write_recording(tmp_path / "bad.rrd", arena, traj, model, recording_id="bad",
                        cost_map=(np.zeros(5), (0.0, 0.0, 1.0, 1.0)))
    assert not (tmp_path / "bad.rrd").exists()


def test_a_failure_leaves_no_file(run, tmp_path, monkeypatch):
    arena, traj, model = run

    def boom(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(recording, "log_progress", boom)
    path = tmp_path / "recording.rrd.tmp"
    with pytest.raises(RuntimeError, match="boom"):
        write_recording(path, arena, traj, model, recording_id="x")
    assert not path.exists()


def test_zero_step_trajectory_still_writes_the_arena_and_start_pose(run, tmp_path):
    arena, _, model = run
    traj = boxpush.Trajectory(arena_name=arena.name, seed=0, steps=[], status="reached",
                              final_pose=arena.start_pose)
    path = tmp_path / "r.rrd"
    write_recording(path, arena, traj, model, recording_id="empty")
    chunks = RrdReader(path).stream().to_chunks()
    assert [r["step"] for r in rows(chunks, "/world/box")] == [1]
    assert {"/world/arena/walls", "/world/goal", "/run/summary"} <= {c.entity_path
                                                                     for c in chunks}


def test_file_is_complete_on_return_even_while_the_stream_lives_on(run, tmp_path, monkeypatch):
    # the caller renames the file right away, so it must not rely on garbage collection
    arena, traj, model = run
    alive = []

    class KeptStream(recording.rr.RecordingStream):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            alive.append(self)

    monkeypatch.setattr(recording.rr, "RecordingStream", KeptStream)
    path = tmp_path / "r.rrd"
    write_recording(path, arena, traj, model, recording_id="kept")
    assert alive
    store = RrdReader(path).store()  # needs the footer written at close
    assert "/world/box" in store.summary()


def test_front_parent_flips_y_up(chunks):
    # rerun's 2-D view draws +y down; a static mirror on the front's parent shows it y-up
    assert np.allclose(static(chunks, "/optim")["Transform3D:scale"], [1, -1, 1])


def test_the_app_passes_the_summary_and_the_geodesic_cost_map(tmp_path, compose_cfg):
    from experiments.run.app import run as app_run

    cfg = compose_cfg("budget.evaluations=100", "algorithm.pop_size=20", "planner.max_steps=1",
                      "algorithm=nsga2", "planner.distance=geodesic",
                      "planner.geodesic_cell_m=0.25")
    summary = app_run(cfg, output_dir=tmp_path, choices=dict(cfg.hydra.runtime.choices))
    chunks = RrdReader(tmp_path / "recording.rrd").stream().to_chunks()
    text = static(chunks, "/run/summary")["TextDocument:text"]
    text = text[0] if isinstance(text, list) else text
    assert "map1 · nsga2 · seed 0" in text and "pop_size=20" in text
    assert "| distance to goal | geodesic |" in text
    assert f"{summary['total_energy_J'] / 1000:.3f} kJ" in text
    mesh = static(chunks, "/world/cost_to_go")
    # map1 is 20 x 12 m: 81 x 49 nodes at 0.25 m
    assert len(mesh["Mesh3D:vertex_positions"]) == 81 * 49
