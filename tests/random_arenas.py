"""Random convex obstacles for the geometry tests: triangles, some of them thin slivers."""

from __future__ import annotations

import numpy as np


def random_triangles(rng: np.random.Generator, count: int, lo: list[float], hi: list[float],
                     size: float, sliver: float) -> list[list[list[float]]]:
    """``count`` CCW triangles centred uniformly in the box lo..hi, of radius 0.1..size; the
    middle vertex's radius is scaled by a factor in sliver..1 (small: a thin sliver)."""
    obstacles = []
    for _ in range(count):
        c = rng.uniform(lo, hi)
        ang = np.sort(rng.uniform(0, 2 * np.pi, 3))
        r = rng.uniform(0.1, size) * np.array([1.0, rng.uniform(sliver, 1.0), 1.0])
        obstacles.append((c + np.column_stack([r * np.cos(ang), r * np.sin(ang)])).tolist())
    return obstacles
