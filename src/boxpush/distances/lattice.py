"""Heading-aware cost-to-go over the box's pose (x, y, heading): a state lattice, Dijkstra, cache.

Nodes are poses on a grid (``cell_m`` in x and y, ``headings`` bins over a full turn) where the
box-and-robots footprint keeps ``min_clearance_m`` (the exact static kernel
``boxpush.clearance.pose_clearance``). Edges are the motions the box can make: a turn by
1..``turn_bins`` heading bins about a pivot at either end of the contact span (optionally
followed by a push of one cell), a turn in place, and straight pushes of 1..``push_cells``
cells. An edge is kept when every pose sampled along it (rounded to a node) is free. Its
cost is the distance between its end nodes (the centre's arc for a turn in place), so the
finite cost-to-go is a path length, never below the straight-line S of the node.
Dijkstra (scipy csgraph) runs backwards from the nodes within ``epsilon_m`` of the goal.

A query at a pose interpolates trilinearly in (x, y, heading). A node with no way on
(blocked, or free but a dead end) enters the interpolation with a penalty value: the
least cost-to-go over heading near it (filled across blocked space by the nearest
reachable value plus the gap, as the geodesic grid does) plus ``dead_end_m``. So a move
that wedges the box at a heading with no way out is far dearer than standing still.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import time
import warnings
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from .. import portable_math as pm
from ..arena import Arena
from ..atomic import atomic_write
from ..clearance import pose_clearance
from ..errors import ArgumentError, CacheNotWritten
from ..geometry import point_segment_distance
from ..kinematics import body_points
from ..params import ModelParams

LATTICE_VERSION = 6  # bump when the construction changes: old cache files are not reused
CACHE_ENV = "BOXPUSH_LATTICE_CACHE"
SAMPLE_M = 0.1  # [m] samples along a primitive: footprint points move at most ~this between them
TURN_ROOM_M = 0.5  # [m] a turn with less clearance than this costs more ...
TURN_K = 3.0  # ... up to (1 + TURN_K) times its length, at no room to spare
SNAP = 0.25  # a primitive's end lies within this many cells of the node it is rounded to
# a build this large says so, with an estimate, and then its progress every PROGRESS_EVERY_S
TALK_NODES = 1_000_000
NODES_PER_S = 100_000  # measured: passage at a 0.07 m cell, 1,059,840 nodes in 10.5 s (2 cores)
PROGRESS_EVERY_S = 10.0

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class LatticeSettings:
    """Resolution and limits of the lattice (the experiments' ``planner.lattice_*`` keys)."""

    cell_m: float = 0.2  # position cell [m] in x and y
    headings: int = 32  # heading bins over a full turn (11.25 deg each)
    turn_bins: int = 2  # turn primitives: 1..turn_bins heading bins, either way
    push_cells: int = 4  # primitives push at most this many cells
    margin_m: float = 0.05  # [m] the lattice's motions keep min_clearance_m + this
    dead_end_m: float = 20.0  # [m] added to S at a node with no collision-free way on
    max_nodes: int = 4_000_000  # memory bound: nodes = nx * ny * headings
    cache_dir: str | None = None  # None: $BOXPUSH_LATTICE_CACHE or ~/.cache/boxpush/lattice

    def key_fields(self) -> dict[str, Any]:
        """The settings that change the lattice's values (the cache key's part)."""
        d = asdict(self)
        del d["max_nodes"], d["cache_dir"]
        return d


def _grid_shape(arena: Arena, settings: LatticeSettings) -> tuple[int, int, int]:
    xmin, ymin, xmax, ymax = arena.bounds
    nx = int(round((xmax - xmin) / settings.cell_m)) + 1
    ny = int(round((ymax - ymin) / settings.cell_m)) + 1
    return max(nx, 2), max(ny, 2), int(settings.headings)


def lattice_size_check(arena: Arena, model: ModelParams, settings: LatticeSettings) -> int:
    """Raise ArgumentError (named by the LatticeSettings field) when the settings are invalid
    or the lattice is over its node limit.

    Cheap (no allocation): callable during config validation. Returns the node count.
    """
    s = settings
    if not (isinstance(s.cell_m, (int, float)) and math.isfinite(s.cell_m) and s.cell_m > 0):
        raise ArgumentError("cell_m", s.cell_m, "must be a number > 0")
    for key, value, lo in (("headings", s.headings, 8), ("turn_bins", s.turn_bins, 1),
                           ("push_cells", s.push_cells, 1), ("max_nodes", s.max_nodes, 1)):
        if isinstance(value, bool) or not isinstance(value, int) or value < lo:
            raise ArgumentError(key, value, f"must be an integer >= {lo}")
    if s.headings % 4:
        raise ArgumentError("headings", s.headings,
                            "must be a multiple of 4 (so that the axis headings are nodes)")
    if s.turn_bins * 2 * math.pi / s.headings > model.alpha_max_rad + 1e-12:
        raise ArgumentError("turn_bins", s.turn_bins,
                            f"turns of {s.turn_bins} x 2 pi / {s.headings} rad exceed "
                            f"model.alpha_max_rad={model.alpha_max_rad}")
    if not (math.isfinite(s.margin_m) and s.margin_m >= 0):
        raise ArgumentError("margin_m", s.margin_m, "must be a number >= 0")
    if not (math.isfinite(s.dead_end_m) and s.dead_end_m > 0):
        raise ArgumentError("dead_end_m", s.dead_end_m, "must be a number > 0")
    nx, ny, nh = _grid_shape(arena, s)
    n = nx * ny * nh
    if n > s.max_nodes:
        raise ArgumentError("cell_m", s.cell_m,
                            f"the lattice of arena {arena.name} would have {n:,} nodes "
                            f"({nx} x {ny} x {nh} headings), over $max_nodes={s.max_nodes:,}; "
                            "use a larger cell or fewer headings", refs=("max_nodes",))
    return n


def cache_key(arena: Arena, model: ModelParams, settings: LatticeSettings) -> str:
    """Hash of everything the lattice's values depend on."""
    blob = json.dumps({"version": LATTICE_VERSION, "arena": arena.geometry(),
                       "model": model.to_dict(), "settings": settings.key_fields()},
                      sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


def cache_dir(settings: LatticeSettings) -> Path:
    """settings.cache_dir, else $BOXPUSH_LATTICE_CACHE, else ~/.cache/boxpush/lattice."""
    if settings.cache_dir:
        return Path(settings.cache_dir)
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "boxpush" / "lattice"


def _near_clearance(arena: Arena, poses: np.ndarray, model: ModelParams, reach: float,
                    need: float) -> np.ndarray:
    """pose_clearance of poses (P, 3), each against only the obstacles within reach of it.

    Exact wherever the result is below ``need``: an obstacle farther than the footprint's
    reach plus ``need`` from the centre cannot come closer than that.
    """
    out = np.empty(len(poses))
    if not len(poses):
        return out
    mc = need
    near = np.zeros((len(arena.obstacles), len(poses)), dtype=bool)
    for o, poly in enumerate(arena.obstacles):
        # a bounding circle first: the exact distance only for the poses it cannot rule out
        centre = poly.mean(axis=0)
        radius = float(np.max(np.hypot(*(poly - centre).T)))
        cand = np.flatnonzero(np.hypot(poses[:, 0] - centre[0], poses[:, 1] - centre[1])
                              < radius + reach + mc + 1e-9)
        d = point_segment_distance(poses[cand, None, :2], poly,
                                   np.roll(poly, -1, axis=0)).min(-1)
        near[o, cand] = d < reach + mc + 1e-9
    if len(arena.obstacles) <= 62:
        codes = (near.T.astype(np.int64) << np.arange(len(arena.obstacles))).sum(axis=1)
    else:
        codes = np.unique(np.packbits(near, axis=0).T, axis=0, return_inverse=True)[1].ravel()
    order = np.argsort(codes, kind="stable")
    starts = np.flatnonzero(np.diff(codes[order], prepend=-1))
    for idx in np.split(order, starts[1:]):
        obs = tuple(arena.obstacles[o] for o in np.nonzero(near[:, idx[0]])[0])
        sub = Arena(name=arena.name, bounds=arena.bounds, obstacles=obs, start=arena.start,
                    goal=arena.goal, source=arena.source)
        for c0 in range(0, len(idx), 20_000):
            cc = idx[c0:c0 + 20_000]
            out[cc] = pose_clearance(sub, poses[cc], model)
    return out


def _node_clearance(arena: Arena, model: ModelParams, xs: np.ndarray, ys: np.ndarray,
                    thetas: np.ndarray, need: float) -> tuple[np.ndarray, np.ndarray]:
    """Footprint clearance at every node (nx, ny, nh), and the centres' clearance (nx, ny).

    Exact (pose_clearance) where the centre is between the box's inner radius and the
    footprint's reach from the nearest obstacle or wall; elsewhere a lower bound: the
    centre's clearance minus the reach far from everything, 0 close to it (blocked).
    """
    body, radii = body_points(model)
    reach = float(np.max(np.hypot(*body.T) + radii))  # every footprint point within this
    inner = min(model.box_length_m, model.box_width_m) / 2  # the box holds this disc
    mc = need
    pts = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1)
    pc = arena.point_clearance(pts)  # (nx, ny)
    clear = np.zeros(pc.shape + (len(thetas),))
    far = pc >= reach + mc + 1e-9  # free at every heading
    clear[far] = (pc[far] - reach)[:, None]
    band = (pc >= inner + mc - 1e-9) & ~far
    bi, bj = np.nonzero(band)
    if not len(bi):
        return clear, pc
    nh = len(thetas)
    poses = np.empty((len(bi), nh, 3))
    poses[..., 0] = xs[bi, None]
    poses[..., 1] = ys[bj, None]
    poses[..., 2] = thetas[None, :]
    clear[bi, bj] = _near_clearance(arena, poses.reshape(-1, 3), model, reach,
                                    need).reshape(len(bi), nh)
    return clear, pc


def _primitives(theta: float, model: ModelParams, settings: LatticeSettings, hx: float,
                hy: float) -> list[tuple[float, float, float]]:
    """Motions (alpha [rad], pivot's lateral offset [m], push d [m]) from heading theta.

    For each turn (none, or 1..turn_bins bins either way about the pivot near E or near F),
    the shortest pushes d (up to push_cells cells, at most two distinct end nodes) whose end
    lies within SNAP of a node: so rounding the end to that node moves the box by at most a
    quarter cell, and the lattice cannot turn the box on the spot by rounding.
    """
    dth = 2 * math.pi / settings.headings
    lat = model.contact_offset_m - model.d1_min_m  # pivot near E (left) or F (right)
    turns = [(0.0, 0.0)] + [(sign * b * dth, side) for b in range(1, settings.turn_bins + 1)
                            for sign in (1.0, -1.0) for side in (lat, -lat)]
    d_max = min(settings.push_cells * settings.cell_m, model.d_max_m)
    prims = []
    for alpha, side in turns:
        seen: set[tuple[int, int]] = set()
        for d in np.arange(0.0, d_max + 1e-9, settings.cell_m / 20):
            if alpha == 0 and d == 0:
                continue
            samples, _ = _motion_samples(theta, (alpha, side, float(d)), model, 1.0)
            ex, ey = samples[-1, 0] / hx, samples[-1, 1] / hy
            end = (int(round(ex)), int(round(ey)))
            if (max(abs(ex - end[0]), abs(ey - end[1])) <= SNAP and end not in seen
                    and (alpha != 0 or end != (0, 0))):
                seen.add(end)
                prims.append((alpha, side, float(d)))
                if len(seen) == 2:
                    break
    return prims


def _motion_samples(theta: float, prim: tuple[float, float, float], model: ModelParams,
                    step_m: float) -> tuple[np.ndarray, float]:
    """Poses (k, 3) relative to the start position along one primitive, and its path length."""
    alpha, lat, d = prim
    hl = model.box_length_m / 2
    c, s = pm.cos1(theta), pm.sin1(theta)
    # pivot relative to the centre, in the world frame
    px, py = -hl * c - lat * s, -hl * s + lat * c
    rho = math.sqrt(px * px + py * py)  # portable (libm's hypot picks a build by CPU)
    n_turn = max(1, math.ceil(rho * abs(alpha) / step_m)) if alpha else 0
    out = [(0.0, 0.0, theta)]
    for f in np.linspace(0, 1, n_turn + 1)[1:]:
        a = alpha * f
        ca, sa = pm.cos1(a), pm.sin1(a)
        out.append((px + ca * -px - sa * -py, py + sa * -px + ca * -py, theta + a))
    x0, y0, th = out[-1]
    n_push = max(1, math.ceil(d / step_m)) if d else 0
    for f in np.linspace(0, 1, n_push + 1)[1:]:
        out.append((x0 + f * d * pm.cos1(th), y0 + f * d * pm.sin1(th), th))
    return np.array(out), rho * abs(alpha) + d


def _shifted(free: np.ndarray, di: int, dj: int) -> np.ndarray:
    """out[i, j] = free[i + di, j + dj], False outside the grid; free is (nx, ny)."""
    nx, ny = free.shape
    out = np.zeros_like(free)
    if abs(di) >= nx or abs(dj) >= ny:
        return out
    out[max(0, -di):nx - max(0, di), max(0, -dj):ny - max(0, dj)] = \
        free[max(0, di):nx - max(0, -di), max(0, dj):ny - max(0, -dj)]
    return out


def build_cost_to_go(arena: Arena, model: ModelParams,
                     settings: LatticeSettings) -> np.ndarray:
    """Cost-to-go [m] at every node (nx, ny, nh); inf where blocked or with no way to the goal."""
    lattice_size_check(arena, model, settings)
    nx, ny, nh = _grid_shape(arena, settings)
    xmin, ymin, xmax, ymax = arena.bounds
    xs, ys = np.linspace(xmin, xmax, nx), np.linspace(ymin, ymax, ny)
    hx, hy = xs[1] - xs[0], ys[1] - ys[0]
    dth = 2 * math.pi / nh
    thetas = dth * np.arange(nh)
    # the lattice keeps a margin over the hard constraint: a pose the box can leave only by
    # one exact, marginal move counts as a dead end (an optimiser would rarely find it)
    mc = model.min_clearance_m + settings.margin_m
    clear, pc = _node_clearance(arena, model, xs, ys, thetas, mc)
    free = clear >= mc
    body, radii = body_points(model)
    reach = float(np.max(np.hypot(*body.T) + radii))
    n = nx * ny * nh
    node = np.arange(n, dtype=np.int64).reshape(nx, ny, nh)
    frm, to, wts = [], [], []  # the box can move from node frm to node to
    started = last = time.monotonic()
    if n >= TALK_NODES:
        log.info("lattice of arena %s: %s nodes (%d x %d x %d headings), building it "
                 "(about %.0f s; cached afterwards)", arena.name, f"{n:,}", nx, ny, nh,
                 n / NODES_PER_S)
    for k in range(nh):
        if k and n >= TALK_NODES and time.monotonic() - last >= PROGRESS_EVERY_S:
            last = time.monotonic()
            per = (last - started) / k
            log.info("lattice of arena %s: heading %d of %d after %.0f s, about %.0f s left",
                     arena.name, k, nh, last - started, per * (nh - k))
        for prim in _primitives(float(thetas[k]), model, settings, hx, hy):
            samples, length = _motion_samples(float(thetas[k]), prim, model, SAMPLE_M)
            x, y, th = samples[-1]
            end = (int(round(x / hx)), int(round(y / hy)),
                   int(round((th - thetas[k]) / dth + k)) % nh)
            # each sample's nearest node and how far any footprint point is from its place
            # there (a bound: |shift| + reach |turn|): the node's clearance minus that bound
            # certifies the sample without computing it
            si_ = np.rint(samples[:, 0] / hx).astype(int)
            sj_ = np.rint(samples[:, 1] / hy).astype(int)
            sk_ = np.rint((samples[:, 2] - thetas[k]) / dth).astype(int) + k
            shift = (np.hypot(samples[:, 0] - si_ * hx, samples[:, 1] - sj_ * hy)
                     + reach * np.abs(samples[:, 2] - thetas[k] - (sk_ - k) * dth))
            sk_ %= nh
            ok = free[:, :, k] & _shifted(free[:, :, end[2]], end[0], end[1])
            # far from everything every sample is free: only the others are checked
            extent = float(np.max(np.hypot(samples[:, 0], samples[:, 1])
                                  + reach * np.abs(samples[:, 2] - thetas[k])))
            ei, ej = np.nonzero(ok & (pc < 2 * reach + extent + mc))
            room = np.full(len(ei), np.inf)  # lower bound of each near edge's clearance
            if len(ei):
                good = np.ones(len(ei), dtype=bool)
                pend_e, pend_s = [], []
                for q in range(len(samples)):
                    ii, jj = ei + si_[q], ej + sj_[q]
                    inside = (ii >= 0) & (ii < nx) & (jj >= 0) & (jj < ny)
                    c = np.where(inside, clear[np.clip(ii, 0, nx - 1), np.clip(jj, 0, ny - 1),
                                               sk_[q]], -1.0)
                    unsure = good & inside & (c < mc + shift[q])
                    good &= inside
                    room = np.minimum(room, np.where(unsure, np.inf, c - shift[q]))
                    idx = np.nonzero(unsure)[0]
                    pend_e.append(idx)
                    pend_s.append(np.full(len(idx), q))
                pe, ps = np.concatenate(pend_e), np.concatenate(pend_s)
                if len(pe):
                    # the exact kernel at the samples the bound cannot certify; neighbouring
                    # nodes' motions share many sample poses: each is computed once
                    poses = samples[ps].copy()
                    poses[:, 0] += xs[ei[pe]]
                    poses[:, 1] += ys[ej[pe]]
                    keys = np.round(poses * 1e6).astype(np.int64)
                    uniq, inv = np.unique(keys, axis=0, return_inverse=True)
                    first = np.zeros(len(uniq), dtype=np.intp)
                    first[inv.ravel()[::-1]] = np.arange(len(inv))[::-1]
                    exact = _near_clearance(arena, poses[first], model, reach,
                                            mc)[inv.ravel()]
                    good[pe[exact < mc]] = False
                    np.minimum.at(room, pe, exact)
                ok[ei[~good], ej[~good]] = False
            # the centre's path, never less than the nodes' distance (so S >= straight line)
            ex, ey = end[0] * hx, end[1] * hy
            base = max(length, math.sqrt(ex * ex + ey * ey), 1e-6)  # not libm's hypot
            cost = np.full(ok.shape, base)
            if prim[0] != 0 and len(ei):
                # a turn with little room is one an optimiser rarely finds (alpha and the
                # pivot must both be just right): dearer, so the box turns where it can
                cost[ei, ej] *= 1 + TURN_K * np.clip((TURN_ROOM_M - room) / TURN_ROOM_M, 0, 1)
            si, sj = np.nonzero(ok)
            frm.append(node[si, sj, k])
            to.append(node[si + end[0], sj + end[1], end[2]])
            wts.append(cost[si, sj])
    # a super-source (index n) linked to the free nodes within epsilon of the goal
    gx, gy = arena.goal
    dx, dy = xs[:, None] - gx, ys[None, :] - gy
    dist = np.sqrt(dx * dx + dy * dy)
    radius = model.epsilon_m
    if not np.any((dist <= radius)[..., None] & free):
        radius = model.epsilon_m + 0.75 * math.sqrt(hx * hx + hy * hy)
    gi, gj, gk = np.nonzero((dist <= radius)[..., None] & free)
    frm.append(node[gi, gj, gk])
    to.append(np.full(len(gi), n, dtype=np.int64))
    wts.append(np.maximum(dist[gi, gj], 1e-9))
    f = np.concatenate(frm).astype(np.int32)
    t = np.concatenate(to).astype(np.int32)
    w = np.concatenate(wts)
    # Dijkstra from the super-source over the reversed edges gives the cost to go
    graph = csr_matrix((w, (t, f)), shape=(n + 1, n + 1))
    value = dijkstra(graph, directed=True, indices=n)[:n]
    return value.reshape(nx, ny, nh)


def _save_npy(path: Path, values: np.ndarray) -> None:
    with open(path, "wb") as fh:  # a file object: np.save would append .npy to a name
        np.save(fh, values, allow_pickle=False)


def load_or_build(arena: Arena, model: ModelParams, settings: LatticeSettings
                  ) -> tuple[np.ndarray, bool]:
    """The cost-to-go from the disk cache, or built and stored; returns (values, was_hit).

    The file is written to a temporary name in the cache folder and moved into place with
    os.replace, so parallel jobs never read a half-written file (the last writer wins, and
    every writer writes the same values).
    """
    lattice_size_check(arena, model, settings)
    folder = cache_dir(settings)
    path = folder / f"lattice-{cache_key(arena, model, settings)}.npy"
    if path.is_file():
        try:
            values = np.load(path, allow_pickle=False)
            if values.shape == _grid_shape(arena, settings):
                return values, True
        except (OSError, ValueError):
            pass  # a corrupt file is rebuilt and replaced
    values = build_cost_to_go(arena, model, settings)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        # a unique tmp name: parallel jobs may build the same lattice at once
        atomic_write(path, lambda tmp: _save_npy(tmp, values), unique=True)
    except OSError as err:
        # an unwritable cache costs a rebuild next time, never the run: said, not raised
        warnings.warn(CacheNotWritten(str(folder), err.strerror or str(err)), stacklevel=2)
    return values, False


class LatticeDistance:
    """S at a pose (x, y, heading): the lattice's cost-to-go, interpolated (see module doc)."""

    name = "lattice"
    uses_heading = True

    def __init__(self, arena: Arena, params: ModelParams,
                 settings: LatticeSettings | None = None) -> None:
        self.settings = settings or LatticeSettings()
        self.raw, self.cache_hit = load_or_build(arena, params, self.settings)
        nx, ny, nh = self.raw.shape
        xmin, ymin, xmax, ymax = arena.bounds
        self.bounds = (float(xmin), float(ymin), float(xmax), float(ymax))
        self.origin = np.array([xmin, ymin], dtype=float)
        self.cell = np.array([(xmax - xmin) / (nx - 1), (ymax - ymin) / (ny - 1)])
        self.dth = 2 * math.pi / nh
        best = self.raw.min(axis=2)  # (nx, ny)
        known = np.isfinite(best)
        self.reachable = bool(known.any())
        if self.reachable:
            gap, (ni, nj) = ndimage.distance_transform_edt(~known, sampling=tuple(self.cell),
                                                           return_indices=True)
            fill = np.where(known, best, best[ni, nj] + gap)
        else:
            fill = np.zeros_like(best)
        penalty = (fill + self.settings.dead_end_m)[..., None]
        self.values = np.where(np.isfinite(self.raw), self.raw, penalty)
        self.shape = (nx, ny, nh)

    def node_value(self, pose: np.ndarray) -> float:
        """The raw cost-to-go at the node nearest a pose (inf: blocked or no way on)."""
        i, j = np.round((np.asarray(pose[:2], dtype=float) - self.origin) / self.cell)
        k = int(round(float(pose[2]) / self.dth)) % self.shape[2]
        i = int(np.clip(i, 0, self.shape[0] - 1))
        j = int(np.clip(j, 0, self.shape[1] - 1))
        return float(self.raw[i, j, k])

    def __call__(self, pose: np.ndarray) -> np.ndarray:
        """Poses (..., 3) -> S (...), trilinear in x, y and (periodic) heading."""
        pose = np.asarray(pose, dtype=float)
        nx, ny, nh = self.shape
        gx = np.clip((pose[..., 0] - self.origin[0]) / self.cell[0], 0, nx - 1 - 1e-9)
        gy = np.clip((pose[..., 1] - self.origin[1]) / self.cell[1], 0, ny - 1 - 1e-9)
        gt = pose[..., 2] / self.dth
        i, j, t = np.floor(gx).astype(np.intp), np.floor(gy).astype(np.intp), np.floor(gt)
        fx, fy, ft = gx - i, gy - j, gt - t
        k0 = t.astype(np.intp) % nh
        k1 = (k0 + 1) % nh
        v = self.values
        out = 0.0
        for di, wx in ((0, 1 - fx), (1, fx)):
            for dj, wy in ((0, 1 - fy), (1, fy)):
                w = wx * wy
                out = out + w * ((1 - ft) * v[i + di, j + dj, k0] + ft * v[i + di, j + dj, k1])
        return out

    def cost_map(self) -> tuple[np.ndarray, tuple[float, float, float, float]]:
        """(values (nx, ny) [m], (xmin, ymin, xmax, ymax)): least cost-to-go over heading,
        inf where no heading has a way to the goal."""
        return self.raw.min(axis=2), self.bounds
