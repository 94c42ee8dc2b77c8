"""From the operator's estimated swivel angle to the slave's shoulder-yaw target.

PaperMapping   the paper's: the estimate one-to-one onto shoulder yaw,
               q_yaw* = q_yaw_ref + sign * (psi - psi_ref), the sign chosen so
               that the slave's elbow swings the same way as the operator's;
SwivelMapping  the slave's own swivel made equal to the operator's: the yaw of
               the slave's inverse kinematics for (hand target, psi), with psi
               pulled back towards the current swivel until every joint of that
               solution is within its limits.
"""

from __future__ import annotations

import numpy as np

from telesar.models import ARM_XML
from telesar.teleop.swivel import ArmGeometry, solve_ik

YAW = "shoulder_yaw"


def slave_geometry() -> ArmGeometry:
    return ArmGeometry.from_mjcf(ARM_XML)


class PaperMapping:
    name = "paper"

    def __init__(self, geometry: ArmGeometry, q_ref: np.ndarray, psi_ref: float = 0.0) -> None:
        self.yaw = geometry.hand.joint_names.index(YAW)
        # Self-motion with the hand still: the null space of J at q_ref.
        null = np.linalg.svd(geometry.hand.jacobian(q_ref))[2][-1]
        self.sign = float(np.sign((geometry.swivel_gradient(q_ref) @ null) / null[self.yaw]))
        self.q_ref, self.psi_ref = float(q_ref[self.yaw]), psi_ref

    def __call__(self, psi: float, X_target: np.ndarray, q: np.ndarray) -> float:
        """Shoulder-yaw target [rad] for the operator's swivel psi [rad]."""
        return self.q_ref + self.sign * (psi - self.psi_ref)


class SwivelMapping:
    name = "swivel"
    LIMIT_MARGIN = 0.05  # [rad] kept from every joint limit by the chosen solution

    def __init__(self, geometry: ArmGeometry) -> None:
        self.geometry = geometry
        self.yaw = geometry.hand.joint_names.index(YAW)
        self.lower = geometry.hand.lower_limits + self.LIMIT_MARGIN
        self.upper = geometry.hand.upper_limits - self.LIMIT_MARGIN
        self.clamped = False  # the last call had to pull psi back
        self._q = None

    def _feasible(self, q: np.ndarray) -> bool:
        return bool(np.all(q >= self.lower) and np.all(q <= self.upper))

    def __call__(self, psi: float, X_target: np.ndarray, q: np.ndarray) -> float:
        """Shoulder-yaw target [rad] putting the slave's swivel at psi with the hand at X_target.

        q (dof,): the slave's measured joints (start of the search, assumed feasible).
        """
        start = q if self._q is None else self._q
        solution, ok = solve_ik(self.geometry, X_target, psi, start)
        self.clamped = not (ok and self._feasible(solution))
        if self.clamped:
            # Bisect psi between the slave's current swivel and the wish.
            good_psi, good_q = self.geometry.swivel(q), q
            bad_psi = psi
            for _ in range(8):
                mid = 0.5 * (good_psi + bad_psi)
                trial, ok = solve_ik(self.geometry, X_target, mid, good_q)
                if ok and self._feasible(trial):
                    good_psi, good_q = mid, trial
                else:
                    bad_psi = mid
            solution = good_q
        self._q = solution
        return float(solution[self.yaw])
