"""The recording's run panel: the run's status, totals and settings, and the legend, as Markdown."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import boxpush

LEGEND = """\
**Arena** (top-down, metres, y up; grid 1 m): grey walls, red obstacles, green goal and
its epsilon circle; blue box with its heading arrow, orange robot discs R1 (left) and R2;
yellow path with step numbers; magenta turning forces, cyan pushes (arrow length
proportional to force, capped; newtons on hover); magenta dot the pivot. Colours under
the arena: cost-to-go to the goal [m] (dark = near), where given.

**Pareto front** (scaled to the step's unit square): blue the step's final front, red
the chosen solution, grey the null move (the hypervolume reference), orange the front at
the cursor while the step runs. Hover a point for its f1 [s] and f2 [J].

**Progress**: per step, the hypervolume of the current front over that of the step's
final front (same reference point), so 1 = the final front; steps alternate blue and
orange, triangles mark each step's start."""


def trajectory_fields(trajectory: boxpush.Trajectory) -> dict[str, Any]:
    """The fields the totals panel shows that a trajectory knows (summary.json has them too)."""
    return {"arena": trajectory.arena_name, "seed": trajectory.seed,
            "status": trajectory.status, "message": trajectory.message,
            "steps": len(trajectory.steps), **trajectory.totals(),
            "evaluations": trajectory.evaluations}


def summary_markdown(summary: Mapping[str, Any]) -> str:
    """The totals panel: status, steps, totals, the algorithm and its settings, the seed."""
    def num(key: str, fmt: str, scale: float = 1.0) -> str:
        v = summary.get(key)
        return "n/a" if v is None else format(float(v) * scale, fmt)

    config = summary.get("config") or {}
    alg = dict(config.get("algorithm") or {})
    name = summary.get("algorithm") or alg.get("name") or "?"
    settings = ", ".join(f"{k}={v}" for k, v in alg.items() if k not in ("name", "_target_"))
    planner = config.get("planner") or {}
    lines = [
        f"## {summary.get('arena', '?')} · {name} · seed {summary.get('seed', '?')}",
        "",
        "| | |",
        "|---|---|",
        f"| status | **{summary.get('status', '?')}** ({summary.get('message') or '-'}) |",
        f"| steps | {summary.get('steps', '?')} |",
        f"| total energy (sum of f2) | {num('total_energy_J', '.3f', 1e-3)} kJ |",
        f"| total time (sum of f1) | {num('total_time_s', '.2f')} s |",
        f"| physical energy (E1+E2) | {num('physical_energy_J', '.3f', 1e-3)} kJ |",
        f"| physical time (t1+t2) | {num('physical_time_s', '.2f')} s |",
        f"| min clearance | {num('min_clearance_m', '.3f')} m |",
        f"| evaluations | {summary.get('evaluations', '?')} "
        f"({summary.get('budget_evaluations', '?')} per step) |",
        f"| algorithm | {name}{(': ' + settings) if settings else ''} |",
        f"| distance to goal | {summary.get('distance') or planner.get('distance') or '?'} |",
        f"| seed | {summary.get('seed', '?')} |",
        "",
        "### Legend",
        "",
        LEGEND,
        "",
    ]
    return "\n".join(lines)
