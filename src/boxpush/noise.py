"""Noisy sensing and acting (the paper's future work): perceived pose, noisy values, true motion.

The robots see the box's pose with Gaussian error and measure clearance with Gaussian
error; every objective evaluation may be perturbed; the executed turn and push deviate
from the commanded ones. The truth moves by the true physics from the true pose; a motion
that would bring the footprint into contact with a wall or obstacle stops just before the
first contact (``CONTACT_GAP_M``), which counts as a collision.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from . import portable_math as pm
from .errors import ArgumentError, reject_unknown_keys
from .problem import StepProblem

# A motion stops this far before the first contact: the box never overlaps an obstacle,
# and the next step starts from a pose with some room to move away.
CONTACT_GAP_M = 1e-3
_BISECT = 40  # halvings of the motion parameter when locating the first contact


@dataclass(frozen=True)
class NoiseParams:
    """Standard deviations of the noise (all zero: the paper's noise-free model)."""

    pose_xy_m: float = 0.0  # perceived box centre, per axis [m]
    pose_heading_rad: float = 0.0  # perceived heading [rad]
    clearance_m: float = 0.0  # measured clearance, per evaluation [m]
    objective_rel: float = 0.0  # each objective value times (1 + N(0, this)), per evaluation
    alpha_rel: float = 0.0  # executed turn = commanded * (1 + N(0, this))
    d_rel: float = 0.0  # executed push = commanded * (1 + N(0, this)), at least 0
    margin_k: float = 0.0  # planning margin: min_clearance_m + margin_k * clearance_m
    max_collisions: int = 1  # the run ends "collided" after this many contacts

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "max_collisions":
                if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                    raise ArgumentError("max_collisions", v, "must be a positive integer")
            elif isinstance(v, bool) or not isinstance(v, (int, float)) \
                    or not math.isfinite(v) or v < 0:
                raise ArgumentError(f.name, v, "must be a finite number >= 0")
            elif v > 10:
                raise ArgumentError(f.name, v, "must be at most 10")

    @property
    def enabled(self) -> bool:
        """Whether any noise is drawn (margin_k and max_collisions alone change nothing)."""
        return any(getattr(self, n) > 0 for n in ("pose_xy_m", "pose_heading_rad",
                                                  "clearance_m", "objective_rel",
                                                  "alpha_rel", "d_rel"))

    def planning_clearance(self, min_clearance_m: float) -> float:
        """The clearance the planner demands: grows with the sensing noise."""
        return min_clearance_m + self.margin_k * self.clearance_m

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_mapping(cls, values: dict[str, Any]) -> NoiseParams:
        reject_unknown_keys(values, {f.name for f in fields(cls)})
        return cls(**values)


def noise_rng(seed: int) -> np.random.Generator:
    """The run's noise stream: its own child of the run seed, apart from the optimiser seeds."""
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(7,)))


def perceive(pose: np.ndarray, noise: NoiseParams, rng: np.random.Generator) -> np.ndarray:
    """The pose (3,) the robots believe, drawn around the true one."""
    e = pm.standard_normal(rng, 3)
    return np.asarray(pose, dtype=float) + e * [noise.pose_xy_m, noise.pose_xy_m,
                                                noise.pose_heading_rad]


def act(decision: np.ndarray, noise: NoiseParams, rng: np.random.Generator) -> np.ndarray:
    """The executed decision (5,): the turn and push deviate from the commanded ones."""
    x = np.array(decision, dtype=float)
    e = pm.standard_normal(rng, 2)
    x[0] = x[0] * (1.0 + noise.alpha_rel * e[0])
    x[4] = max(0.0, x[4] * (1.0 + noise.d_rel * e[1]))
    return x


class NoisyStepProblem(StepProblem):
    """StepProblem whose clearance readings and objective values are noisy per evaluation.

    The clearance noise enters both the penalty E4 and the constraint; the planner's
    clearance demand is ``noise.planning_clearance(min_clearance_m)``. Draws come from
    ``rng``, in evaluation order, so a seeded optimiser gives the same run every time.
    """

    def __init__(self, *args: Any, noise: NoiseParams, rng: np.random.Generator,
                 **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.noise, self.rng = noise, rng

    def _evaluate(self, X: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        c = self.components(X)
        n = len(c["f1"])
        m, nz = self.model, self.noise
        dc = nz.clearance_m * pm.standard_normal(self.rng, n)
        e4 = m.k_penalty * pm.exp2(np.minimum(-(c["clearance"] + dc), 64.0))
        f1 = c["f1"]
        f2 = c["f2"] - c["e4"] + e4
        if nz.objective_rel > 0:
            f1 = f1 * (1.0 + nz.objective_rel * pm.standard_normal(self.rng, n))
            f2 = f2 * (1.0 + nz.objective_rel * pm.standard_normal(self.rng, n))
        out["F"] = np.column_stack([f1, f2])
        need = nz.planning_clearance(m.min_clearance_m)
        out["G"] = (need - (c["swept_clearance"] + dc))[:, None]


@dataclass(frozen=True)
class Execution:
    """What the true motion did."""

    decision: np.ndarray  # (5,) the motion really made (truncated at a contact)
    components: dict[str, float]  # true t1..f2, clearance, distance_to_goal of that motion
    next_pose: np.ndarray  # (3,)
    pivot: np.ndarray  # (2,)
    swept_clearance: float  # true minimum clearance over the motion [m]
    contact: bool  # the executed motion would have touched a wall or obstacle


def _partial(x: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Decisions (k, 5) of the motion up to parameter s (k,): turn for s <= 1, then push."""
    out = np.repeat(x[None, :], len(s), axis=0)
    out[:, 0] = x[0] * np.clip(s, 0.0, 1.0)
    out[:, 4] = x[4] * np.clip(s - 1.0, 0.0, 1.0)
    return out


def execute(truth: StepProblem, executed: np.ndarray) -> Execution:
    """Move from ``truth.pose`` by ``executed`` (5,) against the true arena.

    If the swept clearance of the whole motion is below ``CONTACT_GAP_M``, the motion is cut
    at the largest parameter (turn first, then push) whose swept clearance is still at least
    that gap: the first contact, found by bisection on the exact swept-clearance kernel.
    """
    x = np.asarray(executed, dtype=float)
    full = truth.components(x[None, :])
    swept = float(full["swept_clearance"][0])
    contact = swept < CONTACT_GAP_M
    if contact:
        lo, hi = 0.0, 2.0  # s = 0: no motion (clearance >= gap, checked by the caller's pose)
        for _ in range(_BISECT):
            mid = 0.5 * (lo + hi)
            c = truth.components(_partial(x, np.array([mid])))
            if float(c["swept_clearance"][0]) >= CONTACT_GAP_M:
                lo = mid
            else:
                hi = mid
        x = _partial(x, np.array([lo]))[0]
        full = truth.components(x[None, :])
    comps = {k: float(full[k][0]) for k in ("t1", "t2", "t3", "f1", "e1", "e2", "e3", "e4",
                                              "f2", "clearance", "distance_to_goal")}
    return Execution(decision=x, components=comps, next_pose=full["next_pose"][0].copy(),
                     pivot=full["pivot"][0].copy(),
                     swept_clearance=float(full["swept_clearance"][0]), contact=contact)
