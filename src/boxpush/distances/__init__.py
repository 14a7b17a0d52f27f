"""Distance to the goal S: straight-line (eq. 12), geodesic around obstacles, or a pose lattice.

A distance is built once per arena and model; calling it gives S at points (..., 2), or at
poses (..., 3) when it reads the heading (``uses_heading``: the lattice). The geodesic and
lattice distances also give ``cost_map()``, their values on their grid (the recording's heat
map). The lattice's cost-to-go is cached on disk (boxpush.distances.lattice).
"""

from __future__ import annotations

from ..arena import Arena
from ..errors import ArgumentError
from ..params import ModelParams
from .euclidean import EuclideanDistance
from .geodesic import GeodesicDistance
from .lattice import (
    LatticeDistance,
    LatticeSettings,
    lattice_size_check,
    load_or_build,
)

__all__ = [
    "DISTANCES", "Distance", "EuclideanDistance", "GeodesicDistance", "LatticeDistance",
    "LatticeSettings", "lattice_size_check", "load_or_build",
    "make_distance",
]

DISTANCES = ("euclidean", "geodesic", "lattice")

Distance = EuclideanDistance | GeodesicDistance | LatticeDistance


def make_distance(kind: str, arena: Arena, params: ModelParams, cell_m: float = 0.1,
                  lattice: LatticeSettings | None = None) -> Distance:
    """The distance ``kind`` (one of DISTANCES) for an arena; ``lattice`` only for 'lattice'."""
    if kind == "euclidean":
        return EuclideanDistance(arena)
    if kind == "geodesic":
        return GeodesicDistance(arena, params, cell_m=cell_m)
    if kind == "lattice":
        return LatticeDistance(arena, params, lattice)
    raise ArgumentError("kind", kind, f"must be one of {', '.join(DISTANCES)}")
