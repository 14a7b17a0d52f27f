"""Arenas: rectangular walls, convex obstacles, a start pose and a goal, loaded from YAML."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .geometry import (
    convex_polygon_is_ccw_convex,
    point_in_convex,
    point_segment_distance,
    wall_distance,
)


class ArenaError(ValueError):
    """An arena file or mapping is malformed (the message names the source and the problem)."""


@dataclass(frozen=True)
class Arena:
    """Walls ``bounds`` = (xmin, ymin, xmax, ymax) [m]; obstacles are CCW convex (k, 2) arrays."""

    name: str
    bounds: tuple[float, float, float, float]
    obstacles: tuple[np.ndarray, ...]
    start: tuple[float, float, float]  # x [m], y [m], heading [rad]
    goal: tuple[float, float]
    source: str = "<mapping>"

    @property
    def start_pose(self) -> np.ndarray:
        return np.array(self.start, dtype=float)

    @property
    def goal_xy(self) -> np.ndarray:
        return np.array(self.goal, dtype=float)

    def geometry(self) -> dict[str, Any]:
        """Plain-JSON geometry (the ``arena_geometry`` object of summary.json)."""
        return {
            "bounds": [float(v) for v in self.bounds],
            "obstacles": [[[float(x), float(y)] for x, y in o] for o in self.obstacles],
            "start": [float(v) for v in self.start],
            "goal": [float(v) for v in self.goal],
        }

    def edges(self) -> tuple[np.ndarray, np.ndarray]:
        """All obstacle edges as start points (M, 2) and end points (M, 2)."""
        if not self.obstacles:
            return np.zeros((0, 2)), np.zeros((0, 2))
        a = np.vstack(self.obstacles)
        b = np.vstack([np.roll(o, -1, axis=0) for o in self.obstacles])
        return a, b

    def point_clearance(self, p: np.ndarray) -> np.ndarray:
        """Signed distance of points (..., 2) to the nearest wall or obstacle (< 0 inside one)."""
        p = np.asarray(p, dtype=float)
        d = wall_distance(p[..., 0], p[..., 1], self.bounds)
        for o in self.obstacles:
            do = point_segment_distance(p[..., None, :], o, np.roll(o, -1, axis=0)).min(-1)
            d = np.minimum(d, np.where(point_in_convex(p, o), -do, do))
        return d


def _fail(source: str, msg: str) -> ArenaError:
    return ArenaError(f"arena {source}: {msg}")


def _floats(value: Any, n: int, source: str, key: str) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise _fail(source, f"{key}={value!r}: must be a list of {n} numbers") from None
    if len(out) != n or not all(np.isfinite(out)):
        raise _fail(source, f"{key}={list(value)!r}: must be a list of {n} finite numbers")
    return out


def arena_from_mapping(data: Mapping[str, Any], source: str = "<mapping>",
                       name: str | None = None) -> Arena:
    """Build and validate an Arena from a mapping with keys name, bounds, obstacles, start, goal.

    Geometry only; whether the box fits at the start is checked by ``validate_footprint``.
    """
    if not isinstance(data, Mapping):
        raise _fail(source, f"must be a mapping, got {type(data).__name__}")
    allowed = {"name", "bounds", "obstacles", "start", "goal", "description"}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise _fail(source, f"unknown key {unknown[0]!r} (allowed: {', '.join(sorted(allowed))})")
    for key in ("bounds", "start", "goal"):
        if key not in data:
            raise _fail(source, f"missing key {key!r}")
    bounds = _floats(data["bounds"], 4, source, "bounds")
    xmin, ymin, xmax, ymax = bounds
    if not (xmax > xmin and ymax > ymin):
        raise _fail(source, f"bounds={list(bounds)!r}: need xmin < xmax and ymin < ymax "
                            "(positive size)")
    start = _floats(data["start"], 3, source, "start")
    goal = _floats(data["goal"], 2, source, "goal")
    obstacles = []
    for i, raw in enumerate(data.get("obstacles") or []):
        try:
            poly = np.array(raw, dtype=float)
        except (TypeError, ValueError):
            raise _fail(source, f"obstacles[{i}]: must be a list of [x, y] vertices") from None
        if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3 or not np.all(np.isfinite(poly)):
            raise _fail(source, f"obstacles[{i}]: must be a list of at least 3 [x, y] vertices")
        if not convex_polygon_is_ccw_convex(poly):
            if convex_polygon_is_ccw_convex(poly[::-1]):
                poly = poly[::-1].copy()  # accept clockwise input, store counter-clockwise
            else:
                raise _fail(source, f"obstacles[{i}]: not a strictly convex polygon "
                                    "(vertices must go round the boundary, no repeated or "
                                    "collinear points)")
        if (poly[:, 0].min() < xmin or poly[:, 0].max() > xmax or poly[:, 1].min() < ymin
                or poly[:, 1].max() > ymax):
            raise _fail(source, f"obstacles[{i}]: lies outside the walls {list(bounds)!r}")
        obstacles.append(poly)
    arena = Arena(name=str(name or data.get("name") or Path(source).stem), bounds=bounds,
                  obstacles=tuple(obstacles), start=start, goal=goal, source=source)
    for key, value in (("start", start), ("goal", goal)):
        xy = value[:2]
        c = float(arena.point_clearance(np.array(xy)))
        if c <= 0:
            where = "outside the walls" if not (xmin < xy[0] < xmax and ymin < xy[1] < ymax) \
                else "inside an obstacle"
            raise _fail(source, f"{key}={list(value)!r} is {where}")
    return arena


def arena_search_path() -> list[Path]:
    """Folders searched for ``<name>.yaml``: $BOXPUSH_ARENA_DIR, ./conf/arena, the repo's."""
    dirs = []
    if os.environ.get("BOXPUSH_ARENA_DIR"):
        dirs.append(Path(os.environ["BOXPUSH_ARENA_DIR"]))
    dirs.append(Path.cwd() / "conf" / "arena")
    dirs.append(Path(__file__).resolve().parents[2] / "conf" / "arena")
    return dirs


def available_arenas() -> list[str]:
    names = set()
    for d in arena_search_path():
        if d.is_dir():
            names.update(p.stem for p in d.glob("*.yaml"))
    return sorted(names)


def load_arena(name_or_path: str | os.PathLike[str]) -> Arena:
    """Load an arena by name (a YAML file in conf/arena/) or from a YAML file path."""
    path = Path(name_or_path)
    if not path.suffix:
        for d in arena_search_path():
            if (d / f"{path.name}.yaml").is_file():
                path = d / f"{path.name}.yaml"
                break
        else:
            raise ArenaError(f"arena {str(name_or_path)!r}: unknown (available: "
                             f"{', '.join(available_arenas()) or 'none'})")
    if not path.is_file():
        raise ArenaError(f"arena {str(path)!r}: no such file")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ArenaError(f"arena {path}: not valid YAML ({first})") from None
    return arena_from_mapping(data, source=str(path), name=path.stem)
