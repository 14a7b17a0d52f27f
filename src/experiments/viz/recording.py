"""The rerun recording of one run: arena, box, robots, forces, path, Pareto fronts, progress."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr

import boxpush
from boxpush.decision import hypervolume_progress
from boxpush.kinematics import (
    body_points,
    box_corners,
    contact_points,
    r2_turn_force,
    step_poses,
    to_world,
)

from .blueprint import EVAL_TIMELINE, STEP_TIMELINE, blueprint
from .run_panel import summary_markdown, trajectory_fields

# Force arrows: a force of max(f_rot_max_n, f_trans_max_n) (the largest force bound) is drawn
# ARROW_FULL_SCALE x the arena's larger side long; longer forces (R2's turning force reaches
# f_rot * d1 / d2, up to ~9x the bound) are capped at that length. Newtons are in the hover.
ARROW_FULL_SCALE = 0.04
# Turns smaller than this get no turning-force arrows (a 1.2 m box turned by 0.01 rad moves
# its corners by under 1 cm: nothing to see).
MIN_TURN_RAD = 0.01
# Heat maps are drawn on at most this many nodes per axis (every k-th node).
HEAT_MAX_NODES = 240

_GREY = (120, 120, 120)
_SCALE = (225, 225, 225)  # the tick labels' text: rerun draws it in the point's colour on grey
_OBSTACLE = (190, 80, 55)
_GOAL = (30, 170, 70)
_BOX = (70, 130, 240)
_ROBOT = (240, 150, 20)
_PUSH_TURN = (220, 60, 200)
_PUSH_TRANS = (20, 190, 210)
_PATH = (230, 200, 30)
_GHOST = (150, 150, 255)  # the perceived box of a noisy run
_FRONT = (60, 110, 220)
_CHOSEN = (230, 30, 30)
_PROGRESS = (250, 160, 60)
_STEP_COLOURS = ((80, 140, 255), (255, 170, 60))  # alternate per step in the progress plot

# Height of the layers above the arena plane (z = 0), so the 3-D view draws them in order.
_Z_HEAT, _Z_SCENE, _Z_PATH, _Z_BOX, _Z_FORCE = -0.02, 0.0, 0.01, 0.02, 0.03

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


def _z(xy: np.ndarray, z: float) -> np.ndarray:
    """(..., 2) plane points -> (..., 3) at height z."""
    xy = np.asarray(xy, dtype=float)
    return np.concatenate([xy, np.full(xy.shape[:-1] + (1,), z)], axis=-1)


def _set_times(rec: rr.RecordingStream, sequence: int, evaluations: int) -> None:
    rec.reset_time()
    rec.set_time(STEP_TIMELINE, sequence=int(sequence))
    rec.set_time(EVAL_TIMELINE, sequence=int(evaluations))












# ----------------------------------------------------------------------------- scenery


def log_arena(rec: rr.RecordingStream, arena: boxpush.Arena,
              model: boxpush.ModelParams | None = None) -> None:
    """Log the walls, obstacles, goal (with its epsilon circle) and metre scale, static."""
    model = model or boxpush.ModelParams()
    xmin, ymin, xmax, ymax = arena.bounds
    rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    walls = np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]])
    rec.log("world/arena/walls", rr.LineStrips3D([_z(_closed(walls), _Z_SCENE)], colors=_GREY,
                                                 radii=0.05), static=True)
    if arena.obstacles:
        rec.log("world/arena/obstacles", rr.LineStrips3D(
            [_z(_closed(o), _Z_SCENE) for o in arena.obstacles], colors=_OBSTACLE, radii=0.05,
            labels=[f"obstacle {i + 1}" for i in range(len(arena.obstacles))],
            show_labels=False), static=True)
    goal = arena.goal_xy
    rec.log("world/goal", rr.Points3D([_z(goal, _Z_SCENE)], colors=_GOAL, radii=0.1,
                                      labels=[f"goal ({goal[0]:g}, {goal[1]:g})"],
                                      show_labels=False), static=True)
    rec.log("world/goal/epsilon", rr.LineStrips3D(
        [_z(_circle(goal, model.epsilon_m), _Z_SCENE)], colors=_GOAL, radii=0.025,
        labels=[f"goal reached within epsilon = {model.epsilon_m:g} m"], show_labels=False),
        static=True)
    # scale: a tick label every 5 m (or 10 m on large arenas) just outside the walls
    step = 5.0 if max(xmax - xmin, ymax - ymin) <= 40 else 10.0
    xs = np.arange(math.ceil(xmin / step) * step, xmax + 1e-9, step)
    ys = np.arange(math.ceil(ymin / step) * step, ymax + 1e-9, step)
    off = 0.03 * max(xmax - xmin, ymax - ymin)
    ticks = [(x, ymin - off) for x in xs] + [(xmin - off, y) for y in ys]
    rec.log("world/scale", rr.Points3D(
        _z(np.array(ticks, dtype=float), _Z_SCENE), radii=0.02, colors=_SCALE,
        labels=[f"x={x:g}" for x in xs] + [f"y={y:g}" for y in ys], show_labels=True),
        static=True)


def log_cost_map(rec: rr.RecordingStream,
                 cost_map: tuple[np.ndarray, tuple[float, float, float, float]],
                 arena: boxpush.Arena | None = None) -> None:
    """The cost-to-go [m] at grid nodes as a coloured mesh under the arena (static).

    ``cost_map`` = (values (nx, ny), (xmin, ymin, xmax, ymax)), node (i, j) at
    x = xmin + i (xmax - xmin) / (nx - 1), y = ymin + j (ymax - ymin) / (ny - 1); ``inf``
    (or nan) marks blocked nodes, which are left uncoloured: a triangle is drawn only where
    its three nodes are finite. With ``arena``, nodes inside an obstacle or outside the
    walls are left uncoloured too (a cost map may fill them, as the geodesic one does).
    Colours: matplotlib's viridis over [0, largest drawn value].
    """
    from matplotlib import colormaps

    values, (xmin, ymin, xmax, ymax) = cost_map
    values = np.asarray(values, dtype=float)
    if values.ndim != 2 or min(values.shape) < 2:
        raise ValueError(f"cost_map values: must be a 2-D array of at least 2 x 2 nodes, "
                         f"got shape {values.shape}")
    nx, ny = values.shape
    si = max(1, math.ceil(nx / HEAT_MAX_NODES))
    sj = max(1, math.ceil(ny / HEAT_MAX_NODES))
    ii = np.unique(np.r_[np.arange(0, nx, si), nx - 1])
    jj = np.unique(np.r_[np.arange(0, ny, sj), ny - 1])
    v = values[np.ix_(ii, jj)]
    gx = xmin + ii * (xmax - xmin) / (nx - 1)
    gy = ymin + jj * (ymax - ymin) / (ny - 1)
    X, Y = np.meshgrid(gx, gy, indexing="ij")
    finite = np.isfinite(v)
    if arena is not None:
        finite &= arena.point_clearance(np.stack([X, Y], axis=-1)) > 0
    top = float(v[finite].max()) if finite.any() else 1.0
    colours = colormaps["viridis"](np.where(finite, v, 0.0) / (top if top > 0 else 1.0))
    rgba = (colours * 255).round().astype(np.uint8).reshape(-1, 4)
    rgba[:, 3] = 150
    mx, my = v.shape
    node = np.arange(mx * my).reshape(mx, my)
    a, b = node[:-1, :-1].ravel(), node[1:, :-1].ravel()
    c, d = node[1:, 1:].ravel(), node[:-1, 1:].ravel()
    ok = finite.ravel()
    tris = np.vstack([np.column_stack([a, b, c])[ok[a] & ok[b] & ok[c]],
                      np.column_stack([a, c, d])[ok[a] & ok[c] & ok[d]]]).astype(np.uint32)
    rec.log("world/cost_to_go", rr.Mesh3D(
        vertex_positions=np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, _Z_HEAT)]),
        vertex_colors=rgba, triangle_indices=tris),
        rr.AnyValues(cost_to_go_max_m=top, blocked_nodes=int((~np.isfinite(values)).sum()),
                     nodes=int(values.size)), static=True)


# ----------------------------------------------------------------------------- per step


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


def arrow_length(force_n: np.ndarray | float, arena: boxpush.Arena,
                 model: boxpush.ModelParams) -> np.ndarray:
    """Drawn arrow length [m] of a force [N]: proportional to it, capped at full scale."""
    xmin, ymin, xmax, ymax = arena.bounds
    full = ARROW_FULL_SCALE * max(xmax - xmin, ymax - ymin)
    ref = max(model.f_rot_max_n, model.f_trans_max_n)
    return full * np.minimum(np.abs(np.asarray(force_n, dtype=float)) / ref, 1.0)


def forces(step: boxpush.StepRecord, model: boxpush.ModelParams
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str], list[tuple[int, int, int]]]:
    """Force arrows per docs/contracts.md: (origins, unit directions, newtons, labels, colours).

    Turning forces only for |alpha| >= MIN_TURN_RAD; pushes only for d > 0.
    """
    alpha, d1, f_rot, f_trans, d = (float(v) for v in step.decision)
    origins, dirs, newtons, labels, colors = [], [], [], [], []
    if abs(alpha) >= MIN_TURN_RAD:
        e, f = contact_points(step.pose, model)
        h = np.array([math.cos(step.pose[2]), math.sin(step.pose[2])])
        sign = 1.0 if alpha > 0 else -1.0  # alpha > 0: R1 pulls (-heading), R2 pushes
        f_r2 = r2_turn_force(f_rot, d1, model)
        for name, at, mag, direction in (("R1", e, f_rot, -sign), ("R2", f, f_r2, sign)):
            origins.append(at)
            dirs.append(direction * h)
            newtons.append(mag)
            labels.append(f"{name} turn {mag:.1f} N")
            colors.append(_PUSH_TURN)
    if d > 0.0:  # both push along the new heading, at the contacts after the turn
        mid = step_poses(step.pose, step.decision[None, :], model)[1][0]
        e, f = contact_points(mid, model)
        h = np.array([math.cos(mid[2]), math.sin(mid[2])])
        for name, at in (("R1", e), ("R2", f)):
            origins.append(at)
            dirs.append(h)
            newtons.append(f_trans)
            labels.append(f"{name} push {f_trans:.1f} N")
            colors.append(_PUSH_TRANS)
    ref = max(model.f_rot_max_n, model.f_trans_max_n)
    labels = [lab + (f" (arrow capped at {ref:g} N)" if n > ref else "")
              for lab, n in zip(labels, newtons, strict=True)]
    return (np.asarray(origins, dtype=float).reshape(-1, 2),
            np.asarray(dirs, dtype=float).reshape(-1, 2),
            np.asarray(newtons, dtype=float), labels, colors)


def _log_footprint(rec: rr.RecordingStream, pose: np.ndarray, model: boxpush.ModelParams,
                   label: str) -> None:
    rec.log("world/box", rr.LineStrips3D([_z(_closed(box_corners(pose, model)), _Z_BOX)],
                                         colors=_BOX, radii=0.035, labels=[label],
                                         show_labels=False))
    h = np.array([math.cos(pose[2]), math.sin(pose[2])])
    rec.log("world/box/heading", rr.Arrows3D(
        origins=[_z(pose[:2], _Z_BOX)], vectors=[_z(0.45 * model.box_length_m * h, 0.0)],
        colors=_BOX, radii=0.03, labels=[f"heading {math.degrees(pose[2]):.1f} deg"],
        show_labels=False))
    centres = to_world(pose, body_points(model)[0][4:6])
    rec.log("world/robots", rr.Points3D(_z(centres, _Z_BOX), radii=model.robot_radius_m,
                                        colors=_ROBOT, labels=["R1", "R2"], show_labels=False))


def _log_perceived(rec: rr.RecordingStream, step: boxpush.StepRecord,
                   model: boxpush.ModelParams) -> None:
    """A noisy step: the perceived box as a thin ghost outline, and a mark at a contact."""
    n = step.noisy
    assert n is not None
    seen = n.perceived_pose
    rec.log("world/perceived_box", rr.LineStrips3D(
        [_z(_closed(box_corners(seen, model)), _Z_BOX)], colors=_GHOST, radii=0.015,
        labels=[f"perceived box ({seen[0]:.2f}, {seen[1]:.2f}) m, "
                f"{math.degrees(seen[2]):.1f} deg"], show_labels=False))
    if n.contact:
        rec.log("world/contacts", rr.Points3D(
            [_z(step.next_pose[:2], _Z_FORCE)], radii=0.12, colors=_CHOSEN,
            labels=[f"step {step.index + 1}: contact, motion stopped "
                    f"(swept clearance {n.swept_clearance:.3f} m)"], show_labels=False))
    else:
        rec.log("world/contacts", rr.Clear(recursive=False))


def _log_path(rec: rr.RecordingStream, path_so_far: np.ndarray, final: bool = False) -> None:
    pts = np.asarray(path_so_far, dtype=float).reshape(len(path_so_far), -1)[:, :2]
    rec.log("world/path", rr.LineStrips3D([_z(pts, _Z_PATH)], colors=_PATH, radii=0.03))
    # pose k (before step k) is marked k; the final pose is not numbered
    marks = pts[:-1] if final else pts
    rec.log("world/path/steps", rr.Points3D(
        _z(marks, _Z_PATH).reshape(-1, 3), radii=0.06, colors=_PATH,
        labels=[str(i + 1) for i in range(len(marks))], show_labels=True))


def log_step(rec: rr.RecordingStream, step: boxpush.StepRecord, model: boxpush.ModelParams,
             path_so_far: np.ndarray, *, arena: boxpush.Arena,
             evaluations_offset: int = 0) -> None:
    """Log step k at step = k + 1: the box, robots and forces before the move, the path so
    far (centres up to and including ``step.pose``), and the step's front with the chosen
    solution. ``evaluations_offset`` = evaluations spent by the earlier steps.
    """
    _set_times(rec, step.index + 1, evaluations_offset)
    x, y, th = (float(v) for v in step.pose)
    _log_footprint(rec, step.pose, model, f"step {step.index + 1}: box at ({x:.2f}, {y:.2f}) "
                                          f"m, {math.degrees(th):.1f} deg")
    _log_path(rec, path_so_far)
    if step.noisy is not None:  # boxpush.noise: where the robots believed the box was
        _log_perceived(rec, step, model)
    origins, dirs, newtons, labels, colors = forces(step, model)
    vectors = dirs * arrow_length(newtons, arena, model)[:, None]
    rec.log("world/forces", rr.Arrows3D(origins=_z(origins, _Z_FORCE).reshape(-1, 3),
                                        vectors=_z(vectors, 0.0).reshape(-1, 3),
                                        labels=labels, colors=colors, radii=0.035,
                                        show_labels=False),
            rr.AnyValues(force_N=newtons))
    rec.log("world/pivot", rr.Points3D([_z(step.pivot, _Z_FORCE)], radii=0.06,
                                       colors=_PUSH_TURN, show_labels=False,
                                       labels=[f"pivot I ({step.pivot[0]:.2f}, "
                                               f"{step.pivot[1]:.2f}) m"]))

    F = np.asarray(step.front_F, dtype=float).reshape(-1, 2)
    lo, span = _front_frame(step)
    hi = lo + span
    rec.log("optim/front", rr.Points2D((F - lo) / span, colors=_FRONT, radii=0.015),
            rr.AnyValues(f1_s=F[:, 0], f2_J=F[:, 1], hypervolume_sJ=step.hypervolume))
    c = F[step.chosen]
    rec.log("optim/chosen", rr.Points2D([(c - lo) / span], colors=_CHOSEN, radii=0.03,
                                        labels=[f"chosen: {c[0]:.2f} s, {c[1]:.0f} J"],
                                        show_labels=False, draw_order=10.0))
    ref = np.asarray(step.reference_point, dtype=float)
    rec.log("optim/reference", rr.Points2D(
        [(ref - lo) / span], colors=_GREY, radii=0.025, show_labels=False,
        labels=[f"null move (HV ref): {ref[0]:.2f} s, {ref[1]:.0f} J"]))
    rec.log("optim/axes/ticks", rr.Points2D(
        [[0.0, -0.09], [1.0, -0.09], [-0.2, 0.02], [-0.2, 1.0], [0.5, -0.2], [-0.2, 0.5]],
        radii=0.002, colors=_GREY, show_labels=True,
        labels=[f"{lo[0]:.2f} s", f"{hi[0]:.2f} s", f"{lo[1]:.0f} J", f"{hi[1]:.0f} J",
                "time f1 (s)", "energy f2 (J)"]))


def log_progress(rec: rr.RecordingStream, step: boxpush.StepRecord, *,
                 evaluations_offset: int = 0) -> None:
    """Log the optimiser's progress within a step on the ``evaluations`` timeline.

    Per iteration: the normalised hypervolume (``optim/progress/hv/step_KKK``, one series
    per step, so lines never join across steps) and the front itself
    (``optim/progress/front``, in the step's scaled frame); a marker at the step's start.
    """
    k = step.index + 1
    entity = f"optim/progress/hv/step_{k:03d}"
    rec.log(entity, rr.SeriesLines(names=f"step {k}", colors=_STEP_COLOURS[k % 2], widths=2.0),
            static=True)
    n_eval, hv = hypervolume_progress(step)
    if len(n_eval):
        evals = rr.TimeColumn(EVAL_TIMELINE, sequence=n_eval + evaluations_offset)
        rec.send_columns(entity, indexes=[evals], columns=rr.Scalars.columns(scalars=hv))
    if step.history:
        fronts = [np.asarray(F, dtype=float).reshape(-1, 2) for _, F in step.history]
        lo, span = _front_frame(step)
        evals = rr.TimeColumn(EVAL_TIMELINE, sequence=np.array(
            [n for n, _ in step.history], dtype=np.int64) + evaluations_offset)
        rec.send_columns("optim/progress/front", indexes=[evals],
                         columns=rr.Points2D.columns(positions=(np.vstack(fronts) - lo) / span
                                                     ).partition([len(F) for F in fronts]))
    _set_times(rec, k, evaluations_offset)
    rec.log("optim/progress/step_start", rr.Scalars(0.0))


def _log_styles(rec: rr.RecordingStream) -> None:
    # rerun's 2-D view draws +y downwards (image convention); this mirror on the front's
    # parent shows larger energy upwards. The front's coordinates are scaled, not physical.
    rec.log("optim", rr.Transform3D(scale=[1.0, -1.0, 1.0]), static=True)
    rec.log("optim/axes/frame", rr.LineStrips2D(
        [[[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]]], colors=_GREY, radii=0.004), static=True)
    rec.log("optim/progress/front", rr.Points2D.from_fields(colors=_PROGRESS, radii=0.008),
            static=True)
    rec.log("optim/progress/step_start", rr.SeriesPoints(
        names="step start", colors=_GREY, markers="up", marker_sizes=5.0), static=True)
    # a key above the frame, one short label per colour, spaced so they never overlap
    keys = [("final front", _FRONT), ("chosen", _CHOSEN), ("null move (ref)", _GREY),
            ("front at cursor", _PROGRESS)]
    rec.log("optim/key", rr.Points2D(
        [[1.12, 0.95 - 0.17 * i] for i in range(len(keys))],
        colors=[c for _, c in keys], radii=0.018, labels=[k for k, _ in keys],
        show_labels=True), static=True)






# ----------------------------------------------------------------------------- the file


def write_recording(path: str | os.PathLike, arena: boxpush.Arena,
                    trajectory: boxpush.Trajectory, model: boxpush.ModelParams, *,
                    recording_id: str, summary: Mapping[str, Any] | None = None,
                    cost_map: tuple[np.ndarray, tuple[float, float, float, float]] | None = None,
                    title: str | None = None) -> None:
    """Write the whole run as one .rrd file at ``path``, with the blueprint embedded.

    ``summary`` is summary.json's dict (the totals panel; without it the panel shows what
    the trajectory holds). ``cost_map`` = (values (nx, ny) [m], (xmin, ymin, xmax, ymax)),
    drawn as a static heat map under the arena. The file is complete (flushed, footer
    written, closed) on return; on an exception the partial file is removed and re-raised.
    """
    path = Path(path)
    rec = rr.RecordingStream(application_id="boxpush", recording_id=recording_id)
    try:
        rr.set_log_time_enabled(False, recording=rec)  # no wall-clock timeline in the file
        memory = rec.memory_recording()  # written by write_rrd, see there
        # Active as well as default, so the file opens in this layout even when the viewer
        # remembers another layout for the "boxpush" application.
        rec.send_blueprint(blueprint(arena.bounds, trajectory.evaluations),
                           make_active=True, make_default=True)
        rec.send_recording_name(title or recording_id)
        log_arena(rec, arena, model)
        if cost_map is not None:
            log_cost_map(rec, cost_map, arena)
        _log_styles(rec)
        rec.log("run/summary", rr.TextDocument(
            summary_markdown({**trajectory_fields(trajectory), **dict(summary or {})}),
            media_type=rr.MediaType.MARKDOWN), static=True)
        offset = 0
        poses = trajectory.path()
        for k, step in enumerate(trajectory.steps):
            log_step(rec, step, model, poses[:k + 1], arena=arena, evaluations_offset=offset)
            log_progress(rec, step, evaluations_offset=offset)
            offset += step.evaluations
        # The final pose, one step past the last, with nothing being pushed.
        _set_times(rec, len(trajectory.steps) + 1, offset)
        _log_footprint(rec, trajectory.final_pose, model,
                       f"final pose ({trajectory.status})")
        _log_path(rec, poses, final=True)
        for entity in _PER_STEP:
            rec.log(entity, rr.Clear(recursive=False))
        write_rrd(rec, memory, path)
    finally:
        rec.disconnect()


def write_rrd(rec: rr.RecordingStream, memory: Any, path: Path) -> None:
    """Write what ``rec`` logged into its memory sink (``rec.memory_recording()``) as the
    .rrd file ``path``; on an exception no file is left.

    Not rerun's file sink (``rec.save``): on a full disk its writer thread dies, logs the
    error instead of raising it, and the next flush or disconnect waits forever (measured
    with rerun 0.46 on a full tmpfs). Written here, a full disk is an OSError like any
    other file's. A recording is a few MB, so holding it in memory costs little.
    """
    rec.flush()
    data = memory.drain_as_bytes()
    try:
        with open(path, "wb") as fh:
            fh.write(data)
    except BaseException:
        Path(path).unlink(missing_ok=True)
        raise


