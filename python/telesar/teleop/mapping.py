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

import telesar._core as _core
from telesar.data import ARM_XML, REDUNDANT_JOINT
from telesar.teleop.swivel import ArmGeometry

YAW = REDUNDANT_JOINT  # the joint the mappings drive by default (the bundled MJCF's)


def slave_geometry() -> ArmGeometry:
    return ArmGeometry.from_mjcf(ARM_XML)


def _index(geometry: ArmGeometry, joint: str) -> int:
    """The index of the mapping's joint (the redundant one) in the arm."""
    names = geometry.hand.joint_names
    if joint not in names:
        raise ValueError(f"the redundant joint '{joint}' is not a joint of the arm {names}")
    return names.index(joint)


class PaperMapping:
    """The paper's mapping (C++: telesar/swivel_mapping.hpp, ``core``)."""

    name = "paper"

    def __init__(
        self, geometry: ArmGeometry, q_ref: np.ndarray, psi_ref: float = 0.0, joint: str = YAW
    ) -> None:
        self.yaw = _index(geometry, joint)
        # Self-motion with the hand still (the null space of J at q_ref) sets the sign.
        self.core = _core.PaperMapping(geometry.core, self.yaw, q_ref, psi_ref)
        self.sign, self.q_ref, self.psi_ref = self.core.sign, self.core.q_ref, psi_ref

    def __call__(self, psi: float, X_target: np.ndarray, q: np.ndarray) -> float:
        """Shoulder-yaw target [rad] for the operator's swivel psi [rad]."""
        return self.core.yaw(psi, X_target, q)


class SwivelMapping:
    """The slave's swivel made equal to the operator's (C++: telesar/swivel_mapping.hpp,
    ``core``): at most (1 + 8 bisections) x 30 Newton steps per call."""

    name = "swivel"
    LIMIT_MARGIN = 0.05  # [rad] kept from every joint limit by the chosen solution

    def __init__(self, geometry: ArmGeometry, joint: str = YAW) -> None:
        self.geometry = geometry
        self.yaw = _index(geometry, joint)
        self.core = _core.SwivelMapping(geometry.core, self.yaw, self.LIMIT_MARGIN)
        self.lower, self.upper = self.core.lower, self.core.upper

    @property
    def clamped(self) -> bool:
        """The last call had to pull psi back."""
        return self.core.clamped

    @property
    def _q(self) -> np.ndarray | None:
        """(dof,) [rad] the last call's solution; None before the first."""
        return self.core.solution

    def __call__(self, psi: float, X_target: np.ndarray, q: np.ndarray) -> float:
        """Shoulder-yaw target [rad] putting the slave's swivel at psi with the hand at X_target.

        q (dof,): the slave's measured joints (start of the search, assumed feasible).
        """
        return self.core.yaw(psi, X_target, q)
