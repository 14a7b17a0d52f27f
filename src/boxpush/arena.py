"""Arenas: rectangular walls, convex obstacles, a start pose and a goal, loaded from YAML."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .errors import InputError, Typed
from .geometry import (
    convex_polygon_is_ccw_convex,
    point_in_convex,
    point_segment_distance,
    wall_distance,
)


class ArenaError(InputError):
    """An arena file or mapping is malformed (fields: key ``arena.<...>``, value, rule, source)."""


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


def _fail(source: str, key: str, value: Any, rule: str) -> ArenaError:
    return ArenaError(f"arena.{key}" if key else "arena", value, rule, source)


def _plain(value: Any) -> Any:
    """A YAML/config value as plain lists and numbers, for echoing in a message."""
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)) or (hasattr(value, "__iter__")
                                            and not isinstance(value, (str, bytes))):
        try:
            return [_plain(v) for v in value]
        except TypeError:
            return value
    return value


def _floats(value: Any, n: int, source: str, key: str) -> tuple[float, ...]:
    try:
        out = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise _fail(source, key, _plain(value), f"must be a list of {n} numbers") from None
    if len(out) != n:
        raise _fail(source, key, _plain(value), f"must be a list of {n} numbers")
    if not all(np.isfinite(out)):
        raise _fail(source, key, _plain(value), f"must be {n} finite numbers (not finite: "
                    f"{', '.join(repr(v) for v in out if not np.isfinite(v))})")
    return out


REQUIRED_KEYS = ("bounds", "start", "goal")
ALLOWED_KEYS = ("bounds", "description", "goal", "name", "obstacles", "start")


def arena_from_mapping(data: Mapping[str, Any] | None, source: str = "<mapping>",
                       name: str | None = None, *, check_free: bool = True) -> Arena:
    """Build and validate an Arena from a mapping with keys name, bounds, obstacles, start, goal.

    Geometry only; whether the box fits at the start is checked by
    ``boxpush.feasibility.check_start_clearance``. ``check_free=False`` checks the form only
    (keys, numbers, polygons), not that start and goal lie in free space. Raises ArenaError.
    """
    label = Typed(name or Path(source).stem)
    if data is None:
        raise _fail(source, "", label, "the arena file is empty (an arena needs "
                    f"{', '.join(REQUIRED_KEYS)}; see conf/arena/map1.yaml)")
    if not isinstance(data, Mapping):
        raise _fail(source, "", label, f"the arena file holds a {type(data).__name__}, not a "
                    f"mapping of {', '.join(ALLOWED_KEYS)}")
    unknown = sorted(str(k) for k in data if k not in ALLOWED_KEYS)
    if unknown:
        raise _fail(source, unknown[0], _plain(data[unknown[0]]),
                    f"unknown key (allowed: {', '.join(ALLOWED_KEYS)})")
    for key in REQUIRED_KEYS:
        if data.get(key) is None:
            raise _fail(source, key, None, "missing (an arena needs "
                        f"{', '.join(REQUIRED_KEYS)})")
    bounds = _floats(data["bounds"], 4, source, "bounds")
    xmin, ymin, xmax, ymax = bounds
    if not (xmax > xmin and ymax > ymin):
        raise _fail(source, "bounds", list(bounds), "need xmin < xmax and ymin < ymax "
                    "(positive size)")
    start = _floats(data["start"], 3, source, "start")
    goal = _floats(data["goal"], 2, source, "goal")
    obstacles = []
    raw_obstacles = data.get("obstacles") or []
    if not isinstance(raw_obstacles, (list, tuple)) and not hasattr(raw_obstacles, "__len__"):
        raise _fail(source, "obstacles", _plain(raw_obstacles),
                    "must be a list of polygons ([[x, y], ...])")
    limit = max_obstacles()
    if len(raw_obstacles) > limit:
        raise _fail(source, "obstacles", Typed(f"<{len(raw_obstacles):,} obstacles>"),
                    f"more than {limit:,} obstacles (${MAX_OBSTACLES_ENV} raises the limit; "
                    "a run's cost grows with the obstacle edges)")
    most_vertices = max_vertices()
    for i, raw in enumerate(raw_obstacles):
        key = f"obstacles[{i}]"
        if hasattr(raw, "__len__") and len(raw) > most_vertices:
            raise _fail(source, key, Typed(f"<{len(raw):,} vertices>"),
                        f"more than {most_vertices:,} vertices (${MAX_VERTICES_ENV} raises "
                        "the limit)")
        try:
            poly = np.array(_plain(raw), dtype=float)
        except (TypeError, ValueError):
            raise _fail(source, key, _plain(raw), "must be a list of [x, y] vertices") from None
        if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3:
            raise _fail(source, key, _plain(raw), "must be a list of at least 3 [x, y] vertices")
        if not np.all(np.isfinite(poly)):
            bad = int(np.flatnonzero(~np.isfinite(poly).all(axis=1))[0])
            raise _fail(source, key, _plain(raw), f"vertex {bad} {poly[bad].tolist()!r} is not "
                        "finite")
        if not convex_polygon_is_ccw_convex(poly):
            if convex_polygon_is_ccw_convex(poly[::-1]):
                poly = poly[::-1].copy()  # accept clockwise input, store counter-clockwise
            else:
                raise _fail(source, key, poly.tolist(), "not a strictly convex polygon "
                            "(vertices must go round the boundary, no repeated or collinear "
                            "points)")
        if (poly[:, 0].min() < xmin or poly[:, 0].max() > xmax or poly[:, 1].min() < ymin
                or poly[:, 1].max() > ymax):
            raise _fail(source, key, poly.tolist(), f"lies outside the walls {list(bounds)!r}")
        obstacles.append(poly)
    arena = Arena(name=str(name or data.get("name") or Path(source).stem), bounds=bounds,
                  obstacles=tuple(obstacles), start=start, goal=goal, source=source)
    for key, value in (("start", start), ("goal", goal)) if check_free else ():
        xy = value[:2]
        c = float(arena.point_clearance(np.array(xy)))
        if c <= 0:
            where = "outside the walls" if not (xmin < xy[0] < xmax and ymin < xy[1] < ymax) \
                else "inside an obstacle"
            raise _fail(source, key, list(value), f"{where} (must be in free space inside the "
                        "walls)")
    return arena


ARENA_DIR_ENV = "BOXPUSH_ARENA_DIR"


def env_config_roots() -> list[Path]:
    """The config roots named by $BOXPUSH_ARENA_DIR (``os.pathsep``-separated), in order.

    Each entry is a folder that holds ``arena/NAME.yaml`` (a Hydra config root, as
    ``hydra.searchpath=[file://DIR]`` takes it) or is itself named ``arena``; its root is then
    its parent. The command line and ``load_arena`` read the variable through this one
    function, so an arena found by one is found by the other. Raises ArenaError otherwise.
    """
    out = []
    for part in os.environ.get(ARENA_DIR_ENV, "").split(os.pathsep):
        if not part:
            continue
        d = Path(part).expanduser().absolute()
        if (d / "arena").is_dir():
            out.append(d)
        elif d.name == "arena" and d.is_dir():
            out.append(d.parent)
        else:
            raise ArenaError(ARENA_DIR_ENV, Typed(part),
                             "must be a folder named arena or one that holds an arena/ "
                             "folder (arena files go in DIR/arena/NAME.yaml)")
    return out


def user_arena_dirs() -> list[Path]:
    """The arena folders of $BOXPUSH_ARENA_DIR (see ``env_config_roots``)."""
    return [root / "arena" for root in env_config_roots()]


def arena_search_path() -> list[Path]:
    """Folders searched for ``<name>.yaml``: $BOXPUSH_ARENA_DIR's, ./conf/arena, the repo's."""
    dirs = user_arena_dirs()
    dirs.append(Path.cwd() / "conf" / "arena")
    dirs.append(Path(__file__).resolve().parents[2] / "conf" / "arena")
    return dirs


def available_arenas() -> list[str]:
    names = set()
    for d in arena_search_path():
        if d.is_dir():
            names.update(p.stem for p in d.glob("*.yaml"))
    return sorted(names)


MAX_FILE_BYTES_ENV = "BOXPUSH_MAX_ARENA_BYTES"
MAX_FILE_BYTES = 1_000_000  # the shipped arenas are under 2 kB; $BOXPUSH_MAX_ARENA_BYTES raises it


# Each candidate's clearance is measured against every obstacle edge, so a run's cost grows
# with them; the shipped arenas have at most 30 obstacles of at most 6 vertices.
MAX_OBSTACLES_ENV = "BOXPUSH_MAX_ARENA_OBSTACLES"
MAX_OBSTACLES = 2_000
MAX_VERTICES_ENV = "BOXPUSH_MAX_OBSTACLE_VERTICES"
MAX_VERTICES = 256


def _env_limit(name: str, default: int, unit: str) -> int:
    raw = os.environ.get(name, "")
    if not raw:
        return default
    if not raw.isdigit() or int(raw) < 1:
        raise ArenaError(name, Typed(raw), f"must be a positive integer ({unit})")
    return int(raw)


def max_file_bytes() -> int:
    """The largest arena file read: $BOXPUSH_MAX_ARENA_BYTES, else MAX_FILE_BYTES."""
    return _env_limit(MAX_FILE_BYTES_ENV, MAX_FILE_BYTES, "bytes")


def max_obstacles() -> int:
    """The most obstacles an arena may have: $BOXPUSH_MAX_ARENA_OBSTACLES, else MAX_OBSTACLES."""
    return _env_limit(MAX_OBSTACLES_ENV, MAX_OBSTACLES, "obstacles")


def max_vertices() -> int:
    """The most vertices an obstacle may have: $BOXPUSH_MAX_OBSTACLE_VERTICES, else
    MAX_VERTICES."""
    return _env_limit(MAX_VERTICES_ENV, MAX_VERTICES, "vertices")


def read_arena_file(path: Path) -> Any:
    """The parsed YAML of an arena file; ArenaError naming the file if it cannot be read.

    Refused before parsing: a file over max_file_bytes(), and YAML anchors or aliases (a
    few hundred bytes of nested aliases expand to gigabytes: "billion laughs").
    """
    name = Typed(Path(path).stem)
    try:
        size = Path(path).stat().st_size
        limit = max_file_bytes()
        if size > limit:
            raise ArenaError("arena", name, f"the file has {size:,} bytes, over the limit of "
                             f"{limit:,} (${MAX_FILE_BYTES_ENV} raises it)", str(path))
        text = Path(path).read_text(encoding="utf-8")
        for token in yaml.scan(text):
            if isinstance(token, (yaml.AnchorToken, yaml.AliasToken)):
                raise ArenaError("arena", name, "uses YAML anchors or aliases (& or *), which "
                                 "arena files may not (an alias can expand without bound)",
                                 str(path))
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ArenaError("arena", Typed(Path(path).stem), f"not valid YAML ({first})",
                         str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ArenaError("arena", Typed(Path(path).stem), f"cannot be read ({exc})",
                         str(path)) from None


def load_arena(name_or_path: str | os.PathLike[str]) -> Arena:
    """Load an arena by name (a YAML file in the search path) or from a YAML file path."""
    path = Path(name_or_path)
    if not path.suffix:
        for d in arena_search_path():
            if (d / f"{path.name}.yaml").is_file():
                path = d / f"{path.name}.yaml"
                break
        else:
            raise ArenaError("arena", Typed(str(name_or_path)), "unknown (available: "
                             f"{', '.join(available_arenas()) or 'none'})")
    if not path.is_file():
        raise ArenaError("arena", Typed(str(path)), "no such file")
    data = read_arena_file(path)
    if isinstance(data, Mapping) and "generator" in data:  # conf/arena/generated.yaml's form
        raise ArenaError("arena", Typed(path.stem), "a generated arena's config (its geometry is "
                         "resolved by the experiments' config): in Python use "
                         "boxpush.arena_generator.generate_arena(seed, GeneratorParams(...))",
                         str(path))
    return arena_from_mapping(data, source=str(path), name=path.stem)
