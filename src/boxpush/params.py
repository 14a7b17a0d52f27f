"""Model constants and decision-variable bounds of the box-pushing step problem (SI units)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

from .errors import ArgumentError, reject_unknown_keys

# Every constant is at most this in magnitude: products of the largest ones (energy of a
# 1e9 N push over 1e9 m) stay far inside float64, so no evaluation overflows.
MAX_MAGNITUDE = 1e9


class ParameterError(ArgumentError):
    """A model constant or bound is out of its allowed range, named by its field
    (``mass_kg``); the experiments layer gives it as ``model.<field>``."""


@dataclass(frozen=True)
class ModelParams:
    """Every constant of eqs. (1)-(20) and the bounds of the five decision variables.

    Geometry: the box is L (along its heading) by W; the robots R1 (left) and R2 (right)
    touch the rear edge at +/- ``contact_offset_m`` from its centre and are discs of
    ``robot_radius_m`` centred ``robot_radius_m`` behind their contact points.
    """

    box_length_m: float = 1.2  # L, along the heading
    box_width_m: float = 0.8  # W, the rear edge EF
    mass_kg: float = 40.0  # m
    contact_offset_m: float = 0.25  # each contact point's distance from the centre of EF
    robot_radius_m: float = 0.15  # robots are discs behind their contact points
    k_time: float = 20.0  # t3 = k_time * sqrt(S) [s / sqrt(m)]
    k_energy: float = 400.0  # E3 = k_energy * S [J / m]
    k_penalty: float = 500.0  # E4 = k_penalty * 2^(-clearance / 1 m) [J]
    epsilon_m: float = 0.3  # goal reached when the centre is within epsilon of the goal
    min_clearance_m: float = 0.05  # hard constraint: swept clearance >= this
    # decision-variable bounds
    alpha_max_rad: float = math.pi / 3  # turn alpha in [-alpha_max, alpha_max]
    d1_min_m: float = 0.05  # pivot keeps this distance from both contact points
    f_rot_min_n: float = 5.0
    f_rot_max_n: float = 100.0
    f_trans_min_n: float = 5.0
    f_trans_max_n: float = 100.0
    d_min_m: float = 0.0
    d_max_m: float = 2.0

    def __post_init__(self) -> None:
        # min_clearance_m > 0: a move that only touches an obstacle must stay infeasible
        positive = ("box_length_m", "box_width_m", "mass_kg", "contact_offset_m",
                    "robot_radius_m", "epsilon_m", "min_clearance_m", "alpha_max_rad",
                    "d1_min_m", "f_rot_min_n", "f_rot_max_n", "f_trans_min_n",
                    "f_trans_max_n", "d_max_m")
        non_negative = ("k_time", "k_energy", "k_penalty", "d_min_m")
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ParameterError(f.name, v, "must be a finite number")
            if abs(v) > MAX_MAGNITUDE:
                raise ParameterError(f.name, v,
                                     f"must be at most {MAX_MAGNITUDE:g} in magnitude (larger "
                                     "values overflow the objectives)")
        for name in positive:
            if getattr(self, name) <= 0:
                raise ParameterError(name, getattr(self, name), "must be > 0")
        for name in non_negative:
            if getattr(self, name) < 0:
                raise ParameterError(name, getattr(self, name), "must be >= 0")
        for lo, hi in (("f_rot_min_n", "f_rot_max_n"), ("f_trans_min_n", "f_trans_max_n"),
                       ("d_min_m", "d_max_m")):
            if getattr(self, lo) > getattr(self, hi):
                raise ParameterError(
                    lo, getattr(self, lo),
                    f"lower bound must not exceed upper bound ${hi}={getattr(self, hi)!r}",
                    refs=(hi,))
        if self.alpha_max_rad > math.pi / 2:
            raise ParameterError("alpha_max_rad", self.alpha_max_rad,
                                 "must be in (0, pi/2]")
        if self.contact_offset_m >= self.box_width_m / 2:
            raise ParameterError(
                "contact_offset_m", self.contact_offset_m,
                f"must be < box_width_m/2 = {self.box_width_m / 2!r} (contacts lie on the "
                "rear edge)")
        if 2 * self.d1_min_m >= 2 * self.contact_offset_m:
            raise ParameterError(
                "d1_min_m", self.d1_min_m,
                f"must be < contact_offset_m = {self.contact_offset_m!r} (the pivot lies "
                "strictly between the contacts)")

    @property
    def contact_span_m(self) -> float:
        """|EF| between the two contact points."""
        return 2.0 * self.contact_offset_m

    @property
    def inertia_centre(self) -> float:
        """J_c = m (L^2 + W^2) / 12 [kg m^2]."""
        return self.mass_kg * (self.box_length_m**2 + self.box_width_m**2) / 12.0

    @property
    def xl(self) -> list[float]:
        """Lower bounds of (alpha, d1, f_rot, f_trans, d)."""
        return [-self.alpha_max_rad, self.d1_min_m, self.f_rot_min_n, self.f_trans_min_n,
                self.d_min_m]

    @property
    def xu(self) -> list[float]:
        """Upper bounds of (alpha, d1, f_rot, f_trans, d)."""
        return [self.alpha_max_rad, self.contact_span_m - self.d1_min_m, self.f_rot_max_n,
                self.f_trans_max_n, self.d_max_m]

    def to_dict(self) -> dict[str, float]:
        return asdict(self)

    @classmethod
    def from_mapping(cls, values: dict[str, Any]) -> ModelParams:
        """Build from a mapping, rejecting unknown keys with a clear message."""
        reject_unknown_keys(values, {f.name for f in fields(cls)}, ParameterError)
        return cls(**{k: float(v) if isinstance(v, int) and not isinstance(v, bool) else v
                      for k, v in values.items()})


DECISION_NAMES: tuple[str, ...] = ("alpha", "d1", "f_rot", "f_trans", "d")
