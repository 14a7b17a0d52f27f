"""Records of a planned run: one StepRecord per optimise-choose-move step, and the Trajectory."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# Column order of StepRecord.components (all SI: s, J, m).
COMPONENT_NAMES: tuple[str, ...] = (
    "t1", "t2", "t3", "f1", "e1", "e2", "e3", "e4", "f2", "clearance", "distance_to_goal",
)

STATUSES: tuple[str, ...] = ("reached", "max_steps", "stuck", "collided")


@dataclass(frozen=True)
class NoisyStep:
    """What noise did to a step (boxpush.noise): only recorded when noise is on.

    The StepRecord's pose, next_pose, pivot and components are the truth (the executed
    motion from the true pose); ``decision`` is what was commanded.
    """

    perceived_pose: np.ndarray  # (3,) the pose the robots planned from
    executed: np.ndarray  # (5,) the motion really made (deviated, cut at a contact)
    f_perceived: np.ndarray  # (2,) (f1, f2) of the chosen solution as the optimiser saw it
    contact: bool  # the motion would have touched a wall or obstacle and was stopped
    swept_clearance: float  # true least clearance over the executed motion [m]
    resampled: int = 0  # evaluations spent resampling the front before the decision


@dataclass
class StepRecord:
    """One step: the pose before and after, the chosen decision and the optimiser's front.

    Poses are (x, y, heading) in m, m, rad. ``decision`` is (alpha, d1, f_rot, f_trans, d).
    ``front_F`` (k, 2) holds (f1, f2) of the final front, ``front_X`` (k, 5) its decisions,
    ``chosen`` the index of the chosen solution in the front. ``history`` holds, per
    optimiser iteration, the (n_eval so far, front F) pairs, for the progress timeline.
    """

    index: int
    pose: np.ndarray  # (3,)
    next_pose: np.ndarray  # (3,)
    decision: np.ndarray  # (5,)
    pivot: np.ndarray  # (2,) pivot I in world coordinates, before the turn
    components: dict[str, float]  # COMPONENT_NAMES -> value
    front_F: np.ndarray  # (k, 2)
    front_X: np.ndarray  # (k, 5)
    chosen: int
    evaluations: int
    hypervolume: float  # of front_F w.r.t. reference_point (s*J)
    reference_point: np.ndarray  # (2,) objectives of the null move (alpha = 0, d = 0)
    history: list[tuple[int, np.ndarray]] = field(default_factory=list)
    noisy: NoisyStep | None = None


@dataclass
class Trajectory:
    """A whole run: steps in order, the final status, and totals."""

    arena_name: str
    seed: int
    steps: list[StepRecord]
    status: str  # one of STATUSES
    final_pose: np.ndarray  # (3,)
    message: str = ""  # why the run ended, in words

    @property
    def evaluations(self) -> int:
        return int(sum(s.evaluations for s in self.steps))

    def total(self, name: str) -> float:
        """Sum of one component over the steps (e.g. 'f2' for the paper's total energy)."""
        return float(sum(s.components[name] for s in self.steps))

    def totals(self) -> dict[str, float]:
        """The run's totals as summary.json names them: the paper's (sums of the chosen f2
        and f1) and the physical ones (what the robots spend: E1 + E2, t1 + t2)."""
        return {"total_energy_J": self.total("f2"), "total_time_s": self.total("f1"),
                "physical_energy_J": self.total("e1") + self.total("e2"),
                "physical_time_s": self.total("t1") + self.total("t2")}

    @property
    def collisions(self) -> int:
        """Steps whose executed motion was stopped at a contact (0 without noise)."""
        return sum(1 for s in self.steps if s.noisy is not None and s.noisy.contact)

    @property
    def min_clearance(self) -> float:
        return float(min((s.components["clearance"] for s in self.steps), default=float("nan")))

    def path(self) -> np.ndarray:
        """(n_steps + 1, 3) poses from the start to the final pose."""
        if not self.steps:
            return self.final_pose[None, :].copy()
        return np.vstack([s.pose for s in self.steps] + [self.steps[-1].next_pose])
