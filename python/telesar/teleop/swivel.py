"""The elbow swivel angle of an anthropomorphic arm, and inverse kinematics that sets it.

The swivel angle psi is the rotation of the elbow E about the shoulder-wrist
axis u = (W - S)/|W - S|, measured from the plane that contains u and the
downward vertical: psi = 0 with the elbow hanging below the axis, positive
by the right-hand rule about u (for the right arm in the Fig. 4 posture: the
elbow towards the body, +y; out to the side is negative).
It is undefined when u is vertical; :func:`swivel_angle` then reports zero
observability and returns 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from telesar import _core
from telesar.model import ArmModel

DOWN = np.array([0.0, 0.0, -1.0])


def swivel_angle(S: np.ndarray, E: np.ndarray, W: np.ndarray) -> tuple[float, float]:
    """(psi [rad], sin of the angle between the shoulder-wrist axis and the vertical) of the
    shoulder, elbow and wrist centres S, E, W (3,) [m] (C++: telesar/swivel.hpp)."""
    return _core.swivel_angle(S, E, W)


def elbow_on_circle(
    S: np.ndarray, W: np.ndarray, psi: float, l_upper: float, l_fore: float
) -> np.ndarray | None:
    """Elbow position (3,) [m] at swivel psi for upper-arm and forearm lengths [m];
    None where psi is undefined (shoulder-wrist axis vertical)."""
    return _core.elbow_on_circle(S, W, psi, l_upper, l_fore)


@dataclass
class ArmGeometry:
    """An arm's hand, elbow and wrist points as three core models of one MJCF, and the
    C++ swivel geometry over them (``core``, a :class:`telesar._core.SwivelGeometry`)."""

    hand: ArmModel  # tool at the hand site
    elbow: ArmModel  # tool at the elbow centre
    wrist: ArmModel  # tool at the wrist centre

    def __post_init__(self) -> None:
        self.core = _core.SwivelGeometry(self.hand, self.elbow, self.wrist)
        self.upper_arm_length = self.core.upper_arm_length  # [m]
        self.forearm_length = self.core.forearm_length  # [m]
        # The wrist centre in the hand frame (fixed: the wrist axes meet there).
        self.wrist_in_hand = self.core.wrist_in_hand

    @classmethod
    def from_mjcf(cls, path, hand_site: str = "tool") -> ArmGeometry:
        return cls(
            ArmModel.from_mjcf(path, hand_site),
            ArmModel.from_mjcf(path, "elbow"),
            ArmModel.from_mjcf(path, "wrist"),
        )

    @property
    def shoulder(self) -> np.ndarray:
        """(3,) [m] the shoulder centre (first link's frame origin; constant)."""
        return self.core.shoulder

    def wrist_from_hand(self, X_hand: np.ndarray) -> np.ndarray:
        """(3,) [m] the wrist centre of a hand pose X_hand (4, 4)."""
        return self.core.wrist_from_hand(X_hand)

    def points(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Shoulder, elbow and wrist centres (3,) [m] at q."""
        return self.core.points(q)

    def swivel(self, q: np.ndarray) -> float:
        """psi [rad] at q."""
        return self.core.swivel(q)

    def swivel_gradient(self, q: np.ndarray, h: float = 1e-7) -> np.ndarray:
        """d psi / dq (dof,) through the elbow and wrist Jacobians (chain rule).

        d psi / dE is analytic, d psi / dW by central differences of step h [m].
        """
        return self.core.swivel_gradient(q, h)


def solve_ik(
    geometry: ArmGeometry,
    X_target: np.ndarray,
    psi: float,
    q0: np.ndarray,
    tolerance: float = 1e-10,
    iterations: int = 30,
) -> tuple[np.ndarray, bool]:
    """Joint angles (dof,) [rad] with the hand at X_target (4, 4) and swivel psi [rad].

    Damped Newton from q0 on [position; orientation; swivel], at most ``iterations``
    steps (C++: telesar/swivel_ik.hpp); returns (q, converged).
    """
    return geometry.core.solve_ik(X_target, psi, q0, tolerance, iterations)
