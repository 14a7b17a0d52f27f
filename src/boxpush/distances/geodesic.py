"""Geodesic distance to the goal: shortest paths through free space on a grid, interpolated."""

from __future__ import annotations

import logging

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from ..arena import Arena
from ..errors import ArgumentError
from ..feasibility import room_on_grid
from ..params import ModelParams

log = logging.getLogger(__name__)

TALK_CELLS = 1_000_000  # a geodesic grid this large says it is being built, with an estimate
# measured: arena large at a 0.03 m cell, 2,671,335 cells in 3.2 s (2 cores, beside tests);
# the grid is capped by the planner's geodesic_max_cells (4,000,000): one line is enough
CELLS_PER_S = 800_000


class GeodesicDistance:
    """Shortest-path length to the goal through free space, on a grid, interpolated.

    Grid nodes every ``cell_m`` are free where the arena's clearance is at least
    ``inflate_m`` (default: half the box width, so corridors the box cannot enter are
    closed). Dijkstra on the 8-connected free nodes from the node nearest the goal gives the
    path length; blocked nodes take the value of their nearest free node plus the distance
    to it, so S stays finite and continuous near obstacles. Queries are bilinear. Computed
    once per arena (a few hundred ms for a 20 m x 12 m arena at 0.1 m).
    """

    name = "geodesic"

    def __init__(self, arena: Arena, params: ModelParams, cell_m: float = 0.1,
                 inflate_m: float | None = None) -> None:
        if not cell_m > 0:
            raise ArgumentError("cell_m", cell_m, "must be > 0")
        self.goal = arena.goal_xy
        inflate = params.box_width_m / 2 if inflate_m is None else inflate_m
        xmin, ymin, xmax, ymax = arena.bounds
        nx = int(np.ceil((xmax - xmin) / cell_m)) + 1
        ny = int(np.ceil((ymax - ymin) / cell_m)) + 1
        self.origin = np.array([xmin, ymin])
        self.cell = float(cell_m)
        gx = xmin + cell_m * np.arange(nx)
        gy = ymin + cell_m * np.arange(ny)
        pts = np.stack(np.meshgrid(gx, gy, indexing="ij"), axis=-1)  # (nx, ny, 2)
        if nx * ny >= TALK_CELLS:
            log.info("geodesic grid of arena %s: %s cells (%d x %d), building it (about "
                     "%.0f s)", arena.name, f"{nx * ny:,}", nx, ny, nx * ny / CELLS_PER_S)
        free = room_on_grid(arena, gx, gy, inflate)  # = point_clearance(pts) >= inflate
        goal_ij = np.round((self.goal - self.origin) / cell_m).astype(int)
        goal_ij = np.clip(goal_ij, 0, [nx - 1, ny - 1])
        free[tuple(goal_ij)] = True  # the goal itself is always a source
        idx = -np.ones((nx, ny), dtype=np.int64)
        idx[free] = np.arange(int(free.sum()))
        rows, cols, wts = [], [], []
        for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
            i0 = slice(max(0, -di), nx - max(0, di))
            j0 = slice(max(0, -dj), ny - max(0, dj))
            i1 = slice(max(0, di), nx - max(0, -di))
            j1 = slice(max(0, dj), ny - max(0, -dj))
            both = free[i0, j0] & free[i1, j1]
            rows.append(idx[i0, j0][both])
            cols.append(idx[i1, j1][both])
            wts.append(np.full(int(both.sum()), cell_m * np.sqrt(di * di + dj * dj)))
        r, c, w = np.concatenate(rows), np.concatenate(cols), np.concatenate(wts)
        n = int(free.sum())
        graph = coo_matrix((np.concatenate([w, w]), (np.concatenate([r, c]),
                                                     np.concatenate([c, r]))), shape=(n, n))
        dist_free = dijkstra(graph.tocsr(), indices=int(idx[tuple(goal_ij)]))
        field = np.full((nx, ny), np.inf)
        gx, gy = pts[tuple(goal_ij)] - self.goal
        field[free] = dist_free + np.sqrt(gx * gx + gy * gy)  # not libm's hypot: portable
        known = np.isfinite(field)
        # unreachable or blocked nodes: nearest reachable node's value plus the gap to it
        gap, (ni, nj) = ndimage.distance_transform_edt(~known, sampling=cell_m,
                                                       return_indices=True)
        self.field = np.where(known, field, field[ni, nj] + gap)
        self.known = known
        self.reachable = bool(np.isfinite(self.field).all())
        self.shape = (nx, ny)

    def __call__(self, xy: np.ndarray) -> np.ndarray:
        """Points (..., 2) -> geodesic distances (...), bilinear between grid nodes."""
        g = (np.asarray(xy, dtype=float) - self.origin) / self.cell
        nx, ny = self.shape
        gx = np.clip(g[..., 0], 0, nx - 1 - 1e-9)
        gy = np.clip(g[..., 1], 0, ny - 1 - 1e-9)
        i, j = np.floor(gx).astype(int), np.floor(gy).astype(int)
        fx, fy = gx - i, gy - j
        f = self.field
        return ((1 - fx) * (1 - fy) * f[i, j] + fx * (1 - fy) * f[i + 1, j]
                + (1 - fx) * fy * f[i, j + 1] + fx * fy * f[i + 1, j + 1])

    def cost_map(self) -> tuple[np.ndarray, tuple[float, float, float, float]]:
        """(values (nx, ny) [m], (xmin, ymin, xmax, ymax)) at the grid nodes, inf where
        blocked or unreachable (the recording's heat map)."""
        nx, ny = self.shape
        xmin, ymin = (float(v) for v in self.origin)
        extent = (xmin, ymin, xmin + self.cell * (nx - 1), ymin + self.cell * (ny - 1))
        return np.where(self.known, self.field, np.inf), extent
