"""boxpush: two robots push a box step by step, each step a two-objective problem."""

from .arena import Arena, ArenaError, arena_from_mapping, available_arenas, load_arena
from .clearance import pose_clearance
from .decision import choose, hypervolume_2d
from .distances import EuclideanDistance, GeodesicDistance, make_distance
from .params import DECISION_NAMES, ModelParams, ParameterError
from .planner import plan
from .problem import StepProblem
from .settings import PlanSettings
from .trajectory import COMPONENT_NAMES, STATUSES, StepRecord, Trajectory

__all__ = [
    "COMPONENT_NAMES", "DECISION_NAMES", "STATUSES", "Arena", "ArenaError",
    "EuclideanDistance", "GeodesicDistance", "ModelParams", "ParameterError", "PlanSettings",
    "StepProblem", "StepRecord", "Trajectory", "arena_from_mapping", "available_arenas",
    "choose", "hypervolume_2d", "load_arena", "make_distance", "plan", "pose_clearance",
]
