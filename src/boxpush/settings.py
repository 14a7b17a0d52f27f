"""The planner's settings (boxpush.plan): the step budget, limits, distance and decision rule."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from .decision import DECISIONS
from .distances import DISTANCES, Distance, LatticeSettings
from .errors import ArgumentError

MAX_STEPS = 100_000  # a run's step limit at the most (its per-step seeds are drawn at once)


@dataclass(frozen=True)
class PlanSettings:
    """How ``boxpush.plan`` runs (defaults: the paper's setup, also conf/config.yaml's).

    Attributes:
        evaluations: Problem evaluations per step (the step budget).
        max_steps: The run ends ``max_steps`` after this many steps.
        distance: One of boxpush.distances.DISTANCES, or a distance object already built
            for the arena and model (boxpush.distances.make_distance).
        geodesic_cell_m: Grid cell of the geodesic distance [m] (read by 'geodesic').
        geodesic_max_cells: A larger geodesic grid is refused before it is built.
        lattice: The lattice's settings (read by 'lattice'; None: the defaults).
        progress_tol_m: A step that brings the distance to goal below the least so far by
            less than this [m] stalls ...
        stall_patience: ... and this many stalled steps in a row end the run ``stuck``.
        resample_evaluations: Of each step's budget, kept back to resample the final front
            before the decision (boxpush.resampling); the optimiser runs on the rest.
        decision: The decision rule (boxpush.decision.DECISIONS): "front", the paper's least
            sum of objectives min-max normalised over the front found (``choose``), or
            "fixed", the least sum of objectives divided by a scale that does not depend on
            the front (``choose_fixed``).
        decision_scale: The fixed rule's divisors (time [s], energy [J]); None: the
            objectives of the step's null move (no turn, no push). Read by "fixed" only.

    A bad value raises ``boxpush.errors.ArgumentError`` naming the field.
    """

    evaluations: int = 10_000
    max_steps: int = 30
    distance: str | Distance = "euclidean"
    geodesic_cell_m: float = 0.1
    geodesic_max_cells: int = 4_000_000
    lattice: LatticeSettings | None = None
    progress_tol_m: float = 1e-3
    stall_patience: int = 3
    resample_evaluations: int = 0
    decision: str = "front"
    decision_scale: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        for name in ("evaluations", "max_steps", "stall_patience", "geodesic_max_cells"):
            value = getattr(self, name)
            if not _integer(value) or value < 1:
                raise ArgumentError(name, value, "must be a positive integer")
        if self.max_steps > MAX_STEPS:
            raise ArgumentError("max_steps", self.max_steps, f"must be at most {MAX_STEPS:,}")
        if isinstance(self.distance, str) and self.distance not in DISTANCES:
            raise ArgumentError("distance", self.distance,
                                f"must be one of {', '.join(DISTANCES)}")
        for name, strict in (("geodesic_cell_m", True), ("progress_tol_m", False)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real) \
                    or not (math.isfinite(value) and (value > 0 if strict else value >= 0)):
                raise ArgumentError(name, value, f"must be {'>' if strict else '>='} 0")
        r = self.resample_evaluations
        if not _integer(r) or not 0 <= r < self.evaluations:
            raise ArgumentError("resample_evaluations", r,
                                f"must be an integer in [0, $evaluations={self.evaluations})",
                                refs=("evaluations",))
        if self.decision not in DECISIONS:
            raise ArgumentError("decision", self.decision,
                                f"must be one of {', '.join(DECISIONS)}")
        scale = self.decision_scale
        if scale is not None and not (
                isinstance(scale, (tuple, list)) and len(scale) == 2
                and all(isinstance(v, numbers.Real) and not isinstance(v, bool)
                        and math.isfinite(v) and v > 0 for v in scale)):
            shown = list(scale) if isinstance(scale, tuple) else scale
            raise ArgumentError("decision_scale", shown,
                                "must be null or two positive numbers [time s, energy J]")


def _integer(value: object) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)
