"""The recording's layout in the viewer (rerun blueprint): its views, timelines and time panel.

Entity paths by scene role: ``world/...`` (the arena, box, robots, forces, path),
``optim/...`` (the step's Pareto front and the optimiser's progress) and ``run`` (totals and
legend); ``experiments.viz.recording`` logs them, ``experiments.viz.view`` lays several runs
side by side with ``run_views(prefix=...)``.
"""

from __future__ import annotations

import functools
import inspect

import rerun as rr
import rerun.blueprint as rrb

# Timelines. ``step`` = step.index + 1 shows the pose BEFORE step k at k, the final pose at
# len(steps) + 1. ``evaluations`` counts problem evaluations since the start of the run
# (cumulative over steps, so scrubbing it walks through the whole run in order). Every
# per-step entity is logged on both; the optimiser's per-iteration progress only on
# ``evaluations``, which is therefore the timeline the viewer opens on.
STEP_TIMELINE = "step"


EVAL_TIMELINE = "evaluations"


def _entity(prefix: str, path: str) -> str:
    return f"{prefix.rstrip('/')}/{path}" if prefix.strip("/") else path


def eye(bounds: tuple[float, float, float, float]) -> rrb.EyeControls3D:
    """A camera straight above the arena's centre, +y up on screen, the whole arena in view.

    Everything lies in (or a few cm above) the plane z = 0, which is perpendicular to the
    view direction, so the perspective camera shows it undistorted, like a 2-D map.
    """
    xmin, ymin, xmax, ymax = bounds
    cx, cy = (xmin + xmax) / 2, (ymin + ymax) / 2
    height = 0.8 * max(xmax - xmin, 1.7 * (ymax - ymin))
    return rrb.EyeControls3D(position=(cx, cy, height), look_target=(cx, cy, 0.0),
                             eye_up=(0.0, 1.0, 0.0), kind=rrb.Eye3DKind.Orbital)


def run_views(bounds: tuple[float, float, float, float], evaluations: int, *,
              prefix: str = "", title: str = "") -> dict[str, rrb.View]:
    """The four views of one run, on the entities under ``prefix`` (``""``: the root).

    ``arena``: a top-down 3-D view (true coordinates, y up, a 1 m grid; the camera is fixed
    by the blueprint); ``front``: the step's Pareto front; ``progress``: the normalised
    hypervolume over the whole run on ``evaluations``; ``summary``: the totals and legend.
    """
    tag = f"{title}: " if title else ""
    whole_run = rrb.VisibleTimeRange(EVAL_TIMELINE, start=rrb.TimeRangeBoundary.infinite(),
                                     end=rrb.TimeRangeBoundary.infinite())
    world = _entity(prefix, "world")
    optim = _entity(prefix, "optim")
    return {
        "arena": rrb.Spatial3DView(
            origin=world, contents="$origin/**", name=f"{tag}arena (m), top-down",
            eye_controls=eye(bounds),
            line_grid=rrb.LineGrid3D(visible=True, spacing=1.0, plane=rr.components.Plane3D.XY,
                                     stroke_width=1.0, color=(90, 90, 90, 120)),
            background=(20, 20, 24)),
        "front": rrb.Spatial2DView(
            origin=_entity(prefix, ""), name=f"{tag}Pareto front (per-step scale)",
            contents=[f"{optim}/axes/**", f"{optim}/front", f"{optim}/chosen",
                      f"{optim}/reference", f"{optim}/progress/front", f"{optim}/key/**"],
            visual_bounds=rrb.VisualBounds2D(x_range=[-0.4, 1.7], y_range=[-1.08, 0.34])),
        "progress": rrb.TimeSeriesView(
            origin=f"{optim}/progress", contents=["$origin/hv/**", "$origin/step_start"],
            name=f"{tag}hypervolume / final (per step)",
            axis_y=rrb.ScalarAxis(range=(0.0, 1.1), zoom_lock=False),
            axis_x=rrb.TimeAxis(view_range=rr.TimeRange(start=rrb.TimeRangeBoundary.absolute(0),
                                                         end=rrb.TimeRangeBoundary.absolute(
                                                             max(int(evaluations), 1)))),
            plot_legend=rrb.PlotLegend(visible=False), time_ranges=whole_run),
        "summary": rrb.TextDocumentView(origin=_entity(prefix, "run"), name=f"{tag}run"),
    }


def blueprint(bounds: tuple[float, float, float, float] = (0.0, 0.0, 20.0, 12.0),
              evaluations: int = 0, *, play_state: str = "paused") -> rrb.Blueprint:
    """Arena on the left; the front, the progress plot and the run's totals on the right."""
    v = run_views(bounds, evaluations)
    return rrb.Blueprint(
        rrb.Horizontal(v["arena"], rrb.Vertical(v["front"], v["progress"], v["summary"],
                                                row_shares=[5, 3, 4]),
                       column_shares=[3, 2]),
        time_panel(play_state),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
    )


@functools.cache
def blueprint_holds_play_state() -> bool:
    """Whether this rerun keeps the play state in the blueprint's time panel.

    rerun 0.38-0.44 do (``TimePanel(play_state=...)``; 0.38 is this project's floor). 0.45
    dropped it from the blueprint: the play state is the viewer's own there, set only on a
    running viewer over its control API (:mod:`experiments.viz.viewer_control`), so a file
    opens playing.
    """
    return "play_state" in inspect.signature(rrb.TimePanel.__init__).parameters


def time_panel(play_state: str = "paused") -> rrb.TimePanel:
    """On ``evaluations`` (the progress plot's axis), paused: a file is reviewed, not played.

    (``"following"`` puts the cursor at the end of the data; the screenshots use it.) Where
    the installed rerun has no play state in its blueprint, ``play_state`` is not written
    (see :func:`blueprint_holds_play_state`).
    """
    if blueprint_holds_play_state():
        return rrb.TimePanel(timeline=EVAL_TIMELINE, play_state=play_state, state="expanded")
    return rrb.TimePanel(timeline=EVAL_TIMELINE, state="expanded")
