"""Straight-line distance to the goal (the paper's eq. 12)."""

from __future__ import annotations

import numpy as np

from ..arena import Arena


class EuclideanDistance:
    """S = |c - goal| (eq. 12)."""

    name = "euclidean"

    def __init__(self, arena: Arena) -> None:
        self.goal = arena.goal_xy

    def __call__(self, xy: np.ndarray) -> np.ndarray:
        """Points (..., 2) -> distances (...)."""
        d = np.asarray(xy, dtype=float) - self.goal
        return np.sqrt(d[..., 0] ** 2 + d[..., 1] ** 2)
