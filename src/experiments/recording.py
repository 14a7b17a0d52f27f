"""The rerun recording of one run: arena, box, robots, forces, path, Pareto fronts, progress."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

import boxpush
from boxpush.kinematics import body_points, box_corners, contact_points, step_poses, to_world

# Timelines. ``step`` = step.index + 1 shows the pose BEFORE step k at k, the final pose at
# len(steps) + 1. ``evaluations`` counts problem evaluations since the start of the run
# (cumulative over steps, so scrubbing it walks through the whole run in order).
STEP_TIMELINE = "step"
EVAL_TIMELINE = "evaluations"

# Force arrows are drawn FORCE_SCALE_M_PER_N metres long per newton (100 N -> 1 m).
FORCE_SCALE_M_PER_N = 0.01

# rerun's 2-D view draws +y downwards (image convention, rerun issue #1387); this transform,
# logged on the parents of the arena and the front, shows +y upwards. Logged positions
# stay in true coordinates (the viewer's hover readout shows the mirrored y).
_Y_UP = rr.Transform3D(scale=[1.0, -1.0, 1.0])

_GREY = (120, 120, 120)
_OBSTACLE = (150, 60, 40)
_GOAL = (30, 160, 60)
_BOX = (40, 90, 200)
_ROBOT = (240, 150, 20)
_PUSH_TURN = (200, 40, 160)
_PUSH_TRANS = (20, 170, 190)
_PATH = (200, 170, 0)
_FRONT = (60, 110, 220)
_CHOSEN = (230, 30, 30)
_PROGRESS = (250, 160, 60)

# What the arena view draws for a step; cleared at the final pose (nothing is pushed there).
# The front view keeps the last step's front, so a recording opened at its end (where the
# viewer starts) shows a front rather than an empty frame.
_PER_STEP = ("world/forces", "world/pivot")


def _closed(poly: np.ndarray) -> np.ndarray:
    poly = np.asarray(poly, dtype=float)
    return np.vstack([poly, poly[:1]])


def _circle(centre: np.ndarray, radius: float, n: int = 64) -> np.ndarray:
    t = np.linspace(0.0, 2.0 * math.pi, n + 1)
    return np.column_stack([centre[0] + radius * np.cos(t), centre[1] + radius * np.sin(t)])


def _set_times(rec: rr.RecordingStream, sequence: int, evaluations: int) -> None:
    rec.reset_time()
    rec.set_time(STEP_TIMELINE, sequence=int(sequence))
    rec.set_time(EVAL_TIMELINE, sequence=int(evaluations))


def blueprint() -> rrb.Blueprint:
    """Arena view on the left; the step's Pareto front above the hypervolume plot on the right."""
    arena_view = rrb.Spatial2DView(origin="/", contents=["world/**"], name="arena (m)")
    front_view = rrb.Spatial2DView(
        origin="/", contents=["optim/axes/**", "optim/front", "optim/chosen", "optim/reference",
                              "optim/progress/front"],
        name="Pareto front: time f1 (s) vs energy f2 (J), scaled to the step's frame",
        visual_bounds=rrb.VisualBounds2D(x_range=[-0.3, 1.15], y_range=[-1.15, 0.25]))
    progress_view = rrb.TimeSeriesView(origin="optim/progress",
                                       contents=["optim/progress/hypervolume"],
                                       name="hypervolume (s·J)")
    return rrb.Blueprint(
        rrb.Horizontal(arena_view, rrb.Vertical(front_view, progress_view, row_shares=[3, 2]),
                       column_shares=[3, 2]),
        rrb.TimePanel(timeline=STEP_TIMELINE),
        collapse_panels=False,
    )


def log_arena(rec: rr.RecordingStream, arena: boxpush.Arena,
              model: boxpush.ModelParams | None = None) -> None:
    """Log the walls, obstacles and goal (with its epsilon circle) once, as static data."""
    model = model or boxpush.ModelParams()
    xmin, ymin, xmax, ymax = arena.bounds
    rec.log("world", _Y_UP, static=True)
    walls = np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]])
    rec.log("world/arena/walls", rr.LineStrips2D([_closed(walls)], colors=_GREY, radii=0.04,
                                                 draw_order=1.0), static=True)
    if arena.obstacles:
        rec.log("world/arena/obstacles", rr.LineStrips2D(
            [_closed(o) for o in arena.obstacles], colors=_OBSTACLE, radii=0.05,
            labels=[f"obstacle {i + 1}" for i in range(len(arena.obstacles))],
            draw_order=2.0), static=True)
    goal = arena.goal_xy
    rec.log("world/goal", rr.Points2D([goal], colors=_GOAL, radii=0.08, labels=["goal"],
                                      draw_order=3.0), static=True)
    rec.log("world/goal/epsilon", rr.LineStrips2D(
        [_circle(goal, model.epsilon_m)], colors=_GOAL, radii=0.02,
        labels=[f"epsilon = {model.epsilon_m:g} m"], draw_order=3.0), static=True)


def _front_frame(step: boxpush.StepRecord) -> tuple[np.ndarray, np.ndarray]:
    """(lo, span) that maps the step's front and its reference point into [0, 1]^2.

    Time and energy differ by ~100x in scale, so raw (f1, f2) would be a vertical line in
    rerun's equal-aspect 2-D view; tick labels and the per-point values give the real units.
    """
    F = np.asarray(step.front_F, dtype=float).reshape(-1, 2)
    ref = np.asarray(step.reference_point, dtype=float)
    lo = F.min(axis=0) if len(F) else ref - 1.0
    hi = np.maximum(F.max(axis=0), ref) if len(F) else ref
    span = np.where(hi > lo, hi - lo, 1.0)
    return lo, span


def _forces(step: boxpush.StepRecord, model: boxpush.ModelParams
            ) -> tuple[np.ndarray, np.ndarray, list[str], list[tuple[int, int, int]]]:
    """Force arrows (origins, vectors in m, labels, colours) per docs/contracts.md."""
    alpha, d1, f_rot, f_trans, d = (float(v) for v in step.decision)
    origins, vectors, labels, colors = [], [], [], []
    if alpha != 0.0:  # no turn, no turning forces
        e, f = contact_points(step.pose, model)
        h = np.array([math.cos(step.pose[2]), math.sin(step.pose[2])])
        sign = 1.0 if alpha > 0 else -1.0  # alpha > 0: R1 pulls (-heading), R2 pushes
        f_r2 = f_rot * d1 / (model.contact_span_m - d1)
        for name, at, mag, direction in (("R1", e, f_rot, -sign), ("R2", f, f_r2, sign)):
            origins.append(at)
            vectors.append(direction * mag * FORCE_SCALE_M_PER_N * h)
            labels.append(f"{name} turn {mag:.1f} N")
            colors.append(_PUSH_TURN)
    if d != 0.0:  # both push along the new heading, at the contacts after the turn
        mid = step_poses(step.pose, step.decision[None, :], model)[1][0]
        e, f = contact_points(mid, model)
        h = np.array([math.cos(mid[2]), math.sin(mid[2])])
        for name, at in (("R1", e), ("R2", f)):
            origins.append(at)
            vectors.append(f_trans * FORCE_SCALE_M_PER_N * h)
            labels.append(f"{name} push {f_trans:.1f} N")
            colors.append(_PUSH_TRANS)
    return (np.asarray(origins, dtype=float).reshape(-1, 2),
            np.asarray(vectors, dtype=float).reshape(-1, 2), labels, colors)


def _log_footprint(rec: rr.RecordingStream, pose: np.ndarray, model: boxpush.ModelParams,
                   label: str) -> None:
    rec.log("world/box", rr.LineStrips2D([_closed(box_corners(pose, model))], colors=_BOX,
                                         radii=0.03, labels=[label], draw_order=5.0))
    centres = to_world(pose, body_points(model)[0][4:6])
    rec.log("world/robots", rr.Points2D(centres, radii=model.robot_radius_m, colors=_ROBOT,
                                        labels=["R1", "R2"], draw_order=4.0))


def _log_path(rec: rr.RecordingStream, path_so_far: np.ndarray) -> None:
    pts = np.asarray(path_so_far, dtype=float).reshape(len(path_so_far), -1)[:, :2]
    rec.log("world/path", rr.LineStrips2D([pts], colors=_PATH, radii=0.025, draw_order=3.5))


def log_step(rec: rr.RecordingStream, step: boxpush.StepRecord, model: boxpush.ModelParams,
             path_so_far: np.ndarray, *, evaluations_offset: int = 0) -> None:
    """Log step k at step = k + 1: the box, robots and forces before the move, the path so
    far (centres up to and including ``step.pose``), and the step's front with the chosen
    solution. ``evaluations_offset`` = evaluations spent by the earlier steps.
    """
    _set_times(rec, step.index + 1, evaluations_offset)
    _log_footprint(rec, step.pose, model, f"step {step.index + 1}")
    _log_path(rec, path_so_far)
    origins, vectors, labels, colors = _forces(step, model)
    rec.log("world/forces", rr.Arrows2D(origins=origins, vectors=vectors, labels=labels,
                                        colors=colors, radii=0.03, draw_order=6.0))
    rec.log("world/pivot", rr.Points2D([step.pivot], radii=0.05, colors=_PUSH_TURN,
                                       labels=["pivot"], draw_order=6.0))

    F = np.asarray(step.front_F, dtype=float).reshape(-1, 2)
    lo, span = _front_frame(step)
    hi = lo + span
    rec.log("optim/front", rr.Points2D((F - lo) / span, colors=_FRONT, radii=0.015),
            rr.AnyValues(f1_s=F[:, 0], f2_J=F[:, 1]))
    c = F[step.chosen]
    rec.log("optim/chosen", rr.Points2D([(c - lo) / span], colors=_CHOSEN, radii=0.035,
                                        labels=[f"chosen: {c[0]:.2f} s, {c[1]:.0f} J"],
                                        draw_order=10.0))
    ref = np.asarray(step.reference_point, dtype=float)
    rec.log("optim/reference", rr.Points2D(
        [(ref - lo) / span], colors=_GREY, radii=0.02,
        labels=[f"null move (HV ref): {ref[0]:.2f} s, {ref[1]:.0f} J"]))
    rec.log("optim/axes/ticks", rr.Points2D(
        [[0.0, -0.07], [1.0, -0.07], [-0.02, 0.0], [-0.02, 1.0], [0.5, -0.15], [-0.15, 0.5]],
        radii=0.002, colors=_GREY, show_labels=True,
        labels=[f"{lo[0]:.2f} s", f"{hi[0]:.2f} s", f"{lo[1]:.0f} J", f"{hi[1]:.0f} J",
                "time f1 (s)", "energy f2 (J)"]))


def log_progress(rec: rr.RecordingStream, step: boxpush.StepRecord, *,
                 evaluations_offset: int = 0) -> None:
    """Log the optimiser's progress within a step on the ``evaluations`` timeline.

    Per iteration: the hypervolume of the current front w.r.t. the step's reference point
    (``optim/progress/hypervolume``) and the front itself (``optim/progress/front``, in the
    step's scaled frame). The step's final hypervolume is also logged at step = k + 1.
    """
    ref = np.asarray(step.reference_point, dtype=float)
    end = evaluations_offset + step.evaluations
    if step.history:
        n_eval = np.array([n for n, _ in step.history], dtype=np.int64) + evaluations_offset
        fronts = [np.asarray(F, dtype=float).reshape(-1, 2) for _, F in step.history]
        hv = np.array([boxpush.hypervolume_2d(F, ref) for F in fronts])
        evals = rr.TimeColumn(EVAL_TIMELINE, sequence=n_eval)
        rec.send_columns("optim/progress/hypervolume", indexes=[evals],
                         columns=rr.Scalars.columns(scalars=hv))
        lo, span = _front_frame(step)
        pts = np.vstack(fronts) if fronts else np.zeros((0, 2))
        rec.send_columns("optim/progress/front", indexes=[evals],
                         columns=rr.Points2D.columns(positions=(pts - lo) / span).partition(
                             [len(F) for F in fronts]))
    _set_times(rec, step.index + 1, end)  # the step's result, on both timelines
    rec.log("optim/progress/hypervolume", rr.Scalars(step.hypervolume))


def _log_styles(rec: rr.RecordingStream) -> None:
    rec.log("optim", _Y_UP, static=True)
    rec.log("optim/axes/frame", rr.LineStrips2D(
        [[[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]]], colors=_GREY, radii=0.004), static=True)
    rec.log("optim/progress/front", rr.Points2D.from_fields(colors=_PROGRESS, radii=0.008),
            static=True)
    rec.log("optim/progress/hypervolume",
            rr.SeriesLines(names="hypervolume (s·J)", colors=_FRONT), static=True)


def write_recording(path: str | os.PathLike, arena: boxpush.Arena,
                    trajectory: boxpush.Trajectory, model: boxpush.ModelParams, *,
                    recording_id: str, title: str = "boxpush") -> None:
    """Write the whole run as one .rrd file at ``path``, with the blueprint embedded.

    The file is complete (flushed, footer written, closed) on return; on an exception the
    partial file is removed and the exception re-raised.
    """
    path = Path(path)
    rec = rr.RecordingStream(application_id="boxpush", recording_id=recording_id)
    try:
        rr.set_log_time_enabled(False, recording=rec)  # no wall-clock timeline in the file
        rec.save(path)
        # Active as well as default, so the file opens in this layout even when the viewer
        # remembers another layout for the "boxpush" application.
        rec.send_blueprint(blueprint(), make_active=True, make_default=True)
        rec.send_recording_name(title)
        log_arena(rec, arena, model)
        _log_styles(rec)
        offset = 0
        poses = trajectory.path()
        for k, step in enumerate(trajectory.steps):
            log_step(rec, step, model, poses[:k + 1], evaluations_offset=offset)
            log_progress(rec, step, evaluations_offset=offset)
            offset += step.evaluations
        # The final pose, one step past the last, with nothing being pushed.
        _set_times(rec, len(trajectory.steps) + 1, offset)
        _log_footprint(rec, trajectory.final_pose, model,
                       f"final pose ({trajectory.status})")
        _log_path(rec, poses)
        for entity in _PER_STEP:
            rec.log(entity, rr.Clear(recursive=False))
        rec.flush()
    except BaseException:
        rec.disconnect()
        path.unlink(missing_ok=True)
        raise
    rec.disconnect()  # drops the file sink: writes the footer and closes the file
