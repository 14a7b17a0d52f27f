"""Seeded random arenas: a documented distribution of walls, convex obstacles, start and goal.

``generate_arena(seed, GeneratorParams(...))`` draws an arena from the distribution of
docs/tuning.md ("The arena generator") with numpy's ``Generator`` (PCG64) seeded by ``seed``:

1. walls ``[0, width_m] x [0, height_m]``;
2. the start, a node of the check lattice (cell ``CHECK_LATTICE.cell_m``) drawn uniformly
   among those with ``x`` in ``[WALL_MARGIN_M, band * width_m]`` and ``y`` in
   ``[WALL_MARGIN_M, height_m - WALL_MARGIN_M]``, heading 0; the goal likewise with ``x`` in
   ``[(1 - band) * width_m, width_m - WALL_MARGIN_M]``;
3. ``obstacles`` convex polygons, one after another: circumradius ``r`` uniform in
   ``[radius_min_m, radius_max_m]``, ``k`` vertices uniform in ``vertices_min..vertices_max``,
   centre uniform where the circumcircle lies inside the walls, vertex ``i`` at angle
   ``phase + 2 pi (i + u_i) / k`` on the circle (``phase`` uniform in ``[0, 2 pi / k)``,
   ``u_i`` uniform in ``[-JITTER, JITTER]``); an obstacle closer than ``clear_m`` to the
   start or the goal is drawn again (obstacles may overlap one another);
4. the arena is kept if the box and robots fit at the start (``check_start_clearance``), the
   goal passes ``goal_unreachable_reason`` and the coarse pose lattice ``CHECK_LATTICE``
   (``boxpush.distances.lattice``) has a finite cost-to-go at the start pose: a sequence of
   collision-free pushes of the default model's box reaches the goal. Otherwise everything
   is drawn again from the same stream.

Only integer and uniform draws and +, -, *, / on them are used, with sin and cos from
``boxpush.portable_math``: the same seed gives the same arena, bit for bit, on every CPU.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from . import portable_math as pm
from .arena import Arena, ArenaError, arena_from_mapping
from .distances.lattice import LatticeSettings, build_cost_to_go
from .errors import ArgumentError
from .feasibility import check_start_clearance, goal_unreachable_reason
from .geometry import point_in_convex, point_segment_distance
from .params import ModelParams

# the reachability certificate: a coarse lattice (45 degree turns, 0.4 m cells; about 1 s)
CHECK_LATTICE = LatticeSettings(cell_m=0.4, headings=8, turn_bins=1, push_cells=4)
WALL_MARGIN_M = 1.5  # [m] start and goal keep this distance from the walls
JITTER = 0.25  # a vertex's angle moves by at most this fraction of its slot 2 pi / k
MAX_OBSTACLE_DRAWS = 200  # draws of one obstacle before the whole arena is drawn again
MAX_ARENA_DRAWS = 50  # whole arenas drawn before the parameters are refused
GENERATOR_VERSION = 1  # bump when the distribution or its draws change


@dataclass(frozen=True)
class GeneratorParams:
    """The distribution's parameters (the config's ``arena.generator.<field>``), SI units."""

    width_m: float = 20.0  # walls: [0, width_m] x [0, height_m]
    height_m: float = 12.0
    obstacles: int = 6  # convex obstacles
    radius_min_m: float = 0.8  # obstacle circumradius range [m]
    radius_max_m: float = 1.8
    vertices_min: int = 3  # vertices per obstacle, inclusive range
    vertices_max: int = 6
    clear_m: float = 1.5  # [m] every obstacle keeps this distance from the start and the goal
    band: float = 0.25  # start in the left band, goal in the right one (fraction of width)

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.type in ("int", int):
                if isinstance(value, bool) or not isinstance(value, int):
                    raise ArgumentError(f.name, value, "must be an integer")
            elif isinstance(value, bool) or not isinstance(value, int | float) \
                    or not math.isfinite(value):
                raise ArgumentError(f.name, value, "must be a finite number")
        side = 2 * WALL_MARGIN_M + 2 * CHECK_LATTICE.cell_m
        for name in ("width_m", "height_m"):
            if getattr(self, name) < side:
                raise ArgumentError(name, getattr(self, name), f"must be >= {side:g} m (room "
                                    f"for the start and the goal {WALL_MARGIN_M:g} m from "
                                    "the walls)")
        if self.width_m * self.height_m > 10_000:
            raise ArgumentError("width_m", self.width_m, "width_m x height_m must be at most "
                                "10,000 m^2 (the check lattice's size)", refs=())
        if self.obstacles < 0:
            raise ArgumentError("obstacles", self.obstacles, "must be >= 0")
        if not 0 < self.radius_min_m <= self.radius_max_m:
            raise ArgumentError("radius_min_m", self.radius_min_m,
                                "must be > 0 and <= $radius_max_m", refs=("radius_max_m",))
        if 2 * self.radius_max_m > min(self.width_m, self.height_m):
            raise ArgumentError("radius_max_m", self.radius_max_m,
                                "must be at most half of $width_m and of $height_m",
                                refs=("width_m", "height_m"))
        if not 3 <= self.vertices_min <= self.vertices_max:
            raise ArgumentError("vertices_min", self.vertices_min,
                                "must be >= 3 and <= $vertices_max", refs=("vertices_max",))
        if self.vertices_max > 64:
            raise ArgumentError("vertices_max", self.vertices_max, "must be <= 64")
        if self.clear_m < 0:
            raise ArgumentError("clear_m", self.clear_m, "must be >= 0")
        if not 0 < self.band <= 0.5:
            raise ArgumentError("band", self.band, "must be in (0, 0.5]")
        if self.band * self.width_m < WALL_MARGIN_M + CHECK_LATTICE.cell_m:
            raise ArgumentError("band", self.band, f"band x $width_m must be >= "
                                f"{WALL_MARGIN_M + CHECK_LATTICE.cell_m:g} m",
                                refs=("width_m",))

    @classmethod
    def from_mapping(cls, values: dict[str, Any]) -> GeneratorParams:
        """From a plain mapping (a config node); an unknown key is an ArgumentError."""
        from .errors import reject_unknown_keys

        reject_unknown_keys(dict(values), {f.name for f in fields(cls)})
        return cls(**values)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _nodes(length: float) -> np.ndarray:
    """The check lattice's node coordinates along one side, as the lattice computes them."""
    n = max(int(round(length / CHECK_LATTICE.cell_m)) + 1, 2)
    return np.linspace(0.0, length, n)


def _draw_node(rng: np.random.Generator, xs: np.ndarray, ys: np.ndarray, x_lo: float,
               x_hi: float, margin: float) -> tuple[float, float]:
    """A node drawn uniformly among those with x in [x_lo, x_hi], y at least margin from
    the walls."""
    ix = np.flatnonzero((xs >= x_lo) & (xs <= x_hi))
    iy = np.flatnonzero((ys >= margin) & (ys <= ys[-1] - margin))
    return float(xs[ix[rng.integers(len(ix))]]), float(ys[iy[rng.integers(len(iy))]])


def _polygon_distance(p: np.ndarray, poly: np.ndarray) -> float:
    """Distance from a point to a CCW convex polygon (0 inside it)."""
    if point_in_convex(p, poly):
        return 0.0
    return float(point_segment_distance(p[None, :], poly, np.roll(poly, -1, axis=0)).min())


def _draw_obstacle(rng: np.random.Generator, params: GeneratorParams) -> np.ndarray:
    """One convex polygon (k, 2), counter-clockwise, its circumcircle inside the walls."""
    r = rng.uniform(params.radius_min_m, params.radius_max_m)
    k = int(rng.integers(params.vertices_min, params.vertices_max + 1))
    cx = rng.uniform(r, params.width_m - r)
    cy = rng.uniform(r, params.height_m - r)
    slot = 2.0 * math.pi / k
    phase = rng.uniform(0.0, slot)
    u = rng.uniform(-JITTER, JITTER, size=k)
    angles = phase + slot * (np.arange(k) + u)
    return np.stack([cx + r * pm.cos(angles), cy + r * pm.sin(angles)], axis=1)


def _draw_candidate(rng: np.random.Generator, params: GeneratorParams,
                    name: str, source: str) -> Arena | None:
    """One draw of steps 1-3; None when an obstacle cannot keep clear of start and goal."""
    w, h = float(params.width_m), float(params.height_m)
    xs, ys = _nodes(w), _nodes(h)
    start = _draw_node(rng, xs, ys, WALL_MARGIN_M, params.band * w, WALL_MARGIN_M)
    goal = _draw_node(rng, xs, ys, (1.0 - params.band) * w, w - WALL_MARGIN_M, WALL_MARGIN_M)
    points = np.array([start, goal])
    obstacles = []
    for _ in range(params.obstacles):
        for _ in range(MAX_OBSTACLE_DRAWS):
            poly = _draw_obstacle(rng, params)
            inside = (poly[:, 0].min() >= 0 and poly[:, 1].min() >= 0
                      and poly[:, 0].max() <= w and poly[:, 1].max() <= h)
            if inside and all(_polygon_distance(p, poly) >= params.clear_m for p in points):
                obstacles.append(poly)
                break
        else:
            return None
    mapping = {"name": name, "bounds": [0.0, 0.0, w, h], "start": [*start, 0.0],
               "goal": list(goal), "obstacles": [o.tolist() for o in obstacles]}
    try:
        return arena_from_mapping(mapping, source=source, name=name)
    except ArenaError:  # a polygon that rounding made not strictly convex: drawn again
        return None


def certified_reachable(arena: Arena, model: ModelParams) -> bool:
    """Whether the box fits at the start and the check lattice reaches the goal from it."""
    try:
        check_start_clearance(arena, model)
    except ArenaError:
        return False
    if goal_unreachable_reason(arena, model) is not None:
        return False
    values = build_cost_to_go(arena, model, CHECK_LATTICE)
    xs, ys = _nodes(arena.bounds[2]), _nodes(arena.bounds[3])
    i = int(np.flatnonzero(xs == arena.start[0])[0])
    j = int(np.flatnonzero(ys == arena.start[1])[0])
    return bool(np.isfinite(values[i, j, 0]))


def generate_arena(seed: int, params: GeneratorParams | None = None, *,
                   name: str = "generated") -> Arena:
    """The arena of ``seed`` under ``params`` (the module docstring's distribution).

    Raises ArgumentError (named by the GeneratorParams field) for bad parameters or when
    MAX_ARENA_DRAWS draws give no valid arena (too many or too large obstacles).
    """
    params = params or GeneratorParams()
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ArgumentError("seed", seed, "must be a non-negative integer")
    rng = np.random.default_rng(seed)
    model = ModelParams()
    source = f"generated arena, seed {seed}"
    for _ in range(MAX_ARENA_DRAWS):
        arena = _draw_candidate(rng, params, name, source)
        if arena is not None and certified_reachable(arena, model):
            return arena
    raise ArgumentError("obstacles", params.obstacles,
                        f"no arena with a reachable goal in {MAX_ARENA_DRAWS} draws of seed "
                        f"{seed}: use fewer or smaller obstacles (radius_max_m="
                        f"{params.radius_max_m:g}) or a larger arena")
