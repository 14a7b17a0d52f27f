"""One step of the box-pushing plan as a vectorised two-objective pymoo Problem (eqs. 9-20)."""

from __future__ import annotations

from typing import Any

import numpy as np
from pymoo.core.problem import Problem

from . import portable_math as pm
from .arena import Arena
from .clearance import StepSweep
from .distances import Distance, EuclideanDistance
from .kinematics import step_poses
from .params import ModelParams
from .trajectory import COMPONENT_NAMES


class StepProblem(Problem):
    """Choose (alpha, d1, f_rot, f_trans, d) for the next move from ``pose``.

    Objectives (both minimised, SI units):
      f1 = t1 + t2 + t3 [s],  t1 = sqrt(2 |alpha| J_I / T), T = 2 f_rot d1,
           J_I = J_c + m |c - I|^2,  t2 = sqrt(2 m d / (2 f_trans)),  t3 = k_time sqrt(S)
      f2 = E1 + E2 + E3 + E4 [J],  E1 = T |alpha|,  E2 = 2 f_trans d,  E3 = k_energy S,
           E4 = k_penalty 2^(-clearance / 1 m)  (clearance of the next pose, in metres)
    Constraint (feasible when <= 0): G = min_clearance_m - swept clearance of the motion.
    """

    def __init__(self, arena: Arena, pose: np.ndarray, model: ModelParams | None = None,
                 distance: Distance | None = None,
                 **kwargs: Any) -> None:
        self.arena = arena
        self.model = model or ModelParams()
        self.pose = np.asarray(pose, dtype=float)
        self.distance = distance or EuclideanDistance(arena)
        # the lattice reads the heading too; the others only the centre
        self._pose_s = bool(getattr(self.distance, "uses_heading", False))
        self.sweep = StepSweep(arena, self.pose, self.model)
        super().__init__(n_var=5, n_obj=2, n_ieq_constr=1, xl=np.array(self.model.xl),
                         xu=np.array(self.model.xu), vtype=float, **kwargs)

    def components(self, X: np.ndarray) -> dict[str, np.ndarray]:
        """Every objective component for decisions X (n, 5) -> dict of (n,) arrays.

        Keys: COMPONENT_NAMES plus 'swept_clearance', 'pivot' (n, 2), 'mid_pose' (n, 3)
        and 'next_pose' (n, 3).
        """
        m = self.model
        X = np.atleast_2d(np.asarray(X, dtype=float))
        alpha, d1, f_rot, f_trans, d = X.T
        pivot, mid, end = step_poses(self.pose, X, m)
        abs_alpha = np.abs(alpha)
        torque = 2.0 * f_rot * d1  # eq. (10): both robots share the torque
        # parallel axis: |c - I|^2 = (L/2)^2 + (contact_offset - d1)^2 in the body frame
        j_pivot = m.inertia_centre + m.mass_kg * ((m.box_length_m / 2) ** 2
                                                  + (m.contact_offset_m - d1) ** 2)
        t1 = np.sqrt(2.0 * abs_alpha * j_pivot / torque)
        t2 = np.sqrt(2.0 * m.mass_kg * d / (2.0 * f_trans))
        s = self.distance(end if self._pose_s else end[:, :2])
        t3 = m.k_time * np.sqrt(s)
        e1 = torque * abs_alpha
        e2 = 2.0 * f_trans * d
        e3 = m.k_energy * s
        swept, final = self.sweep.evaluate(pivot, alpha, mid, end)
        # the exponent is capped so an absurd move (d_max_m=1e6 into a wall) stays finite;
        # no clearance of a real arena comes near -64 m, so ordinary values are unchanged
        e4 = m.k_penalty * pm.exp2(np.minimum(-final, 64.0))
        values = {"t1": t1, "t2": t2, "t3": t3, "f1": t1 + t2 + t3, "e1": e1, "e2": e2,
                  "e3": e3, "e4": e4, "f2": e1 + e2 + e3 + e4, "clearance": final,
                  "distance_to_goal": s}
        assert tuple(values) == COMPONENT_NAMES
        values.update(swept_clearance=swept, pivot=pivot, mid_pose=mid, next_pose=end)
        return values

    def _evaluate(self, X: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        c = self.components(X)
        out["F"] = np.column_stack([c["f1"], c["f2"]])
        out["G"] = (self.model.min_clearance_m - c["swept_clearance"])[:, None]

    def null_move(self) -> np.ndarray:
        """Objectives (2,) of standing still (alpha = 0, d = 0): the hypervolume reference."""
        x = np.array([[0.0, self.model.contact_offset_m, self.model.f_rot_max_n,
                       self.model.f_trans_max_n, 0.0]])
        c = self.components(x)
        return np.array([c["f1"][0], c["f2"][0]])
