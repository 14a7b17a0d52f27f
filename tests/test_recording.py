"""The rerun recording: read a written .rrd back and check its entities, timelines and values."""

from __future__ import annotations

import math

import numpy as np
import pytest
import rerun as rr
from pymoo.algorithms.moo.nsga2 import NSGA2
from rerun.chunk import RrdReader

import boxpush
from boxpush.kinematics import body_points, box_corners, contact_points, to_world
from experiments import recording
from experiments.recording import FORCE_SCALE_M_PER_N, write_recording

STATIC = ("/world/arena/walls", "/world/arena/obstacles", "/world/goal", "/world/goal/epsilon")
PER_STEP = ("/world/box", "/world/robots", "/world/forces", "/world/path", "/optim/front",
            "/optim/chosen")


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
    traj = boxpush.plan(arena, NSGA2(pop_size=20), seed=0, evaluations=300, max_steps=3)
    assert len(traj.steps) == 3 and all(s.history for s in traj.steps)
    return arena, traj, boxpush.ModelParams()


@pytest.fixture(scope="module")
def rrd(run, tmp_path_factory):
    arena, traj, model = run
    path = tmp_path_factory.mktemp("rec") / "recording.rrd"
    write_recording(path, arena, traj, model, recording_id="map1_nsga2_seed0")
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


def at(chunks, entity: str, step: int) -> dict:
    found = [r for r in rows(chunks, entity) if r["step"] == step]
    assert len(found) == 1, (entity, step, found)
    return found[0]


def test_file_holds_one_boxpush_recording_and_a_blueprint(rrd):
    reader = RrdReader(rrd)
    (rec,) = reader.recordings()
    assert (rec.application_id, rec.recording_id) == ("boxpush", "map1_nsga2_seed0")
    (bp,) = reader.blueprints()
    assert bp.application_id == "boxpush"
    kinds, origins, timeline = [], [], None
    for c in reader.stream(store=bp).to_chunks():
        d = c.to_record_batch().to_pydict()
        kinds += [v[0] for v in d.get("ViewBlueprint:class_identifier", [])]
        origins += [v[0] for v in d.get("ViewBlueprint:space_origin", [])]
        timeline = d.get("TimePanelBlueprint:timeline", [[timeline]])[0][0]
    assert sorted(kinds) == ["2D", "2D", "TimeSeries"]
    assert "optim/progress" in origins
    assert timeline == "step"


def test_expected_entities_exist(chunks):
    paths = {c.entity_path for c in chunks}
    expected = set(STATIC) | set(PER_STEP) | {"/world/pivot", "/optim/reference",
                                              "/optim/axes/ticks", "/optim/progress/front",
                                              "/optim/progress/hypervolume"}
    assert expected <= paths, expected - paths


def test_scenery_is_static_and_steps_are_not(chunks):
    for entity in STATIC:
        cs = [c for c in chunks if c.entity_path == entity]
        assert cs and all(c.is_static and not c.timeline_names for c in cs), entity
    for entity in PER_STEP:
        cs = [c for c in chunks if c.entity_path == entity]
        assert cs and not any(c.is_static for c in cs), entity


def test_walls_and_obstacles_are_closed_polygons(run, chunks):
    arena, _, _ = run
    (walls,) = [c for c in chunks if c.entity_path == "/world/arena/walls"]
    (strip,) = walls.to_record_batch().to_pydict()["LineStrips2D:strips"][0]
    xmin, ymin, xmax, ymax = arena.bounds
    assert np.allclose(strip, [[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax],
                               [xmin, ymin]])
    (obst,) = [c for c in chunks if c.entity_path == "/world/arena/obstacles"]
    strips = obst.to_record_batch().to_pydict()["LineStrips2D:strips"][0]
    assert len(strips) == len(arena.obstacles)
    for s, o in zip(strips, arena.obstacles, strict=True):
        assert np.allclose(s[:-1], o) and np.allclose(s[-1], o[0])


def test_step_timeline_has_every_step_and_the_final_pose(run, chunks):
    _, traj, model = run
    n = len(traj.steps)
    box = rows(chunks, "/world/box")
    assert [r["step"] for r in box] == list(range(1, n + 2))
    # the pose BEFORE step k is shown at step k; the final pose at n + 1
    poses = list(traj.path())
    for r, pose in zip(box, poses, strict=True):
        assert np.allclose(r["LineStrips2D:strips"][0][:4], box_corners(pose, model))
    robots = rows(chunks, "/world/robots")
    assert np.allclose(robots[0]["Points2D:positions"],
                       to_world(poses[0], body_points(model)[0][4:6]))
    assert np.allclose(robots[0]["Points2D:radii"], model.robot_radius_m)
    path = rows(chunks, "/world/path")
    assert [len(r["LineStrips2D:strips"][0]) for r in path] == list(range(1, n + 2))
    assert np.allclose(path[-1]["LineStrips2D:strips"][0], traj.path()[:, :2])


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


def test_force_arrows_follow_the_contract(run, chunks):
    _, traj, model = run
    for s in traj.steps:
        alpha, d1, f_rot, f_trans, d = s.decision
        r = at(chunks, "/world/forces", s.index + 1)
        origins = np.array(r["Arrows2D:origins"])
        vectors = np.array(r["Arrows2D:vectors"])
        assert len(vectors) == 4  # a turn and a translation at every step of this run
        heading = np.array([math.cos(s.pose[2]), math.sin(s.pose[2])])
        e, f = contact_points(s.pose, model)
        assert np.allclose(origins[:2], [e, f])
        mags = np.linalg.norm(vectors, axis=1) / FORCE_SCALE_M_PER_N
        d2 = 2 * model.contact_offset_m - d1
        assert np.allclose(mags, [f_rot, f_rot * d1 / d2, f_trans, f_trans])
        # alpha > 0: R1 pulls (against the heading), R2 pushes; opposite for alpha < 0
        assert np.sign(vectors[0] @ heading) == -np.sign(alpha)
        assert np.sign(vectors[1] @ heading) == np.sign(alpha)
        new_heading = np.array([math.cos(s.pose[2] + alpha), math.sin(s.pose[2] + alpha)])
        assert np.allclose(vectors[2:] @ new_heading, f_trans * FORCE_SCALE_M_PER_N)


def test_nothing_is_pushed_at_the_final_pose(run, chunks):
    _, traj, _ = run
    final = len(traj.steps) + 1
    for entity in ("/world/forces", "/world/pivot"):
        last = rows(chunks, entity)[-1]
        assert last["step"] == final and "Clear:is_recursive" in last, entity
    # the last step's front stays on view at the end, where the viewer opens
    for entity in ("/optim/front", "/optim/chosen"):
        assert all("Clear:is_recursive" not in r for r in rows(chunks, entity)), entity


def test_progress_hypervolume_per_iteration_on_a_cumulative_evaluations_timeline(run, chunks):
    _, traj, _ = run
    hv = rows(chunks, "/optim/progress/hypervolume", "evaluations")
    per_iter = [r for r in hv if "step" not in r]
    per_step = [r for r in hv if "step" in r]
    assert len(per_iter) == sum(len(s.history) for s in traj.steps)
    assert [r["step"] for r in per_step] == [s.index + 1 for s in traj.steps]
    assert np.allclose([r["Scalars:scalars"][0] for r in per_step],
                       [s.hypervolume for s in traj.steps])
    offset, expect_t, expect_hv = 0, [], []
    for s in traj.steps:
        expect_t += [offset + n for n, _ in s.history]
        expect_hv += [boxpush.hypervolume_2d(F, s.reference_point) for _, F in s.history]
        offset += s.evaluations
    assert [r["evaluations"] for r in per_iter] == expect_t
    assert np.allclose([r["Scalars:scalars"][0] for r in per_iter], expect_hv)
    assert per_step[-1]["evaluations"] == traj.evaluations
    fronts = rows(chunks, "/optim/progress/front", "evaluations")
    assert [len(r["Points2D:positions"]) for r in fronts] == [
        len(F) for s in traj.steps for _, F in s.history]


def test_step_data_sits_at_the_start_of_its_evaluations(run, chunks):
    _, traj, _ = run
    starts = np.cumsum([0] + [s.evaluations for s in traj.steps])
    assert [r["evaluations"] for r in rows(chunks, "/world/box")] == list(starts)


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
    assert {"/world/arena/walls", "/world/goal"} <= {c.entity_path for c in chunks}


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


def test_arena_and_front_parents_flip_y_up(chunks):
    # rerun's 2-D view draws +y down; a static mirror on the parents shows the map y-up
    for entity in ("/world", "/optim"):
        (c,) = [c for c in chunks if c.entity_path == entity]
        assert c.is_static
        assert np.allclose(c.to_record_batch().to_pydict()["Transform3D:scale"][0], [1, -1, 1])
