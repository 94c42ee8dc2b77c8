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

from telesar._core import rotation_vector
from telesar.model import ArmModel

DOWN = np.array([0.0, 0.0, -1.0])


def swivel_angle(S: np.ndarray, E: np.ndarray, W: np.ndarray) -> tuple[float, float]:
    """(psi [rad], sin of the angle between the shoulder-wrist axis and the vertical)."""
    u = W - S
    u = u / np.linalg.norm(u)
    r = DOWN - (DOWN @ u) * u
    observability = float(np.linalg.norm(r))
    if observability < 1e-9:
        return 0.0, observability
    r /= observability
    e = (E - S) - ((E - S) @ u) * u
    return float(np.arctan2(u @ np.cross(r, e), r @ e)), observability


def elbow_on_circle(
    S: np.ndarray, W: np.ndarray, psi: float, l_upper: float, l_fore: float
) -> np.ndarray | None:
    """Elbow position (3,) [m] at swivel psi for upper-arm and forearm lengths [m];
    None where psi is undefined (shoulder-wrist axis vertical)."""
    d = np.linalg.norm(W - S)
    u = (W - S) / d
    along = (l_upper**2 - l_fore**2 + d**2) / (2 * d)
    radius = np.sqrt(max(l_upper**2 - along**2, 0.0))
    r = DOWN - (DOWN @ u) * u
    if np.linalg.norm(r) < 1e-9:
        return None
    r /= np.linalg.norm(r)
    return S + along * u + radius * (np.cos(psi) * r + np.sin(psi) * np.cross(u, r))


@dataclass
class ArmGeometry:
    """An arm's hand, elbow and wrist points as three core models of one MJCF."""

    hand: ArmModel  # tool at the hand site
    elbow: ArmModel  # tool at the elbow centre
    wrist: ArmModel  # tool at the wrist centre

    def __post_init__(self) -> None:
        zero = np.zeros(self.hand.dof)
        self._shoulder = self.hand.link_poses(zero)[0, :3, 3]
        S, E, W = self.points(zero)
        self.upper_arm_length = float(np.linalg.norm(E - S))  # [m]
        self.forearm_length = float(np.linalg.norm(W - E))  # [m]
        # The wrist centre in the hand frame (fixed: the wrist axes meet there).
        T = self.hand.tool_pose(zero)
        self.wrist_in_hand = T[:3, :3].T @ (W - T[:3, 3])

    @classmethod
    def from_mjcf(cls, path, hand_site: str = "tool") -> ArmGeometry:
        return cls(
            ArmModel.from_mjcf(path, hand_site),
            ArmModel.from_mjcf(path, "elbow"),
            ArmModel.from_mjcf(path, "wrist"),
        )

    @property
    def shoulder(self) -> np.ndarray:
        """(3,) [m] the shoulder centre (first joint's anchor; constant)."""
        return self._shoulder

    def wrist_from_hand(self, X_hand: np.ndarray) -> np.ndarray:
        """(3,) [m] the wrist centre of a hand pose X_hand (4, 4)."""
        return X_hand[:3, 3] + X_hand[:3, :3] @ self.wrist_in_hand

    def points(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Shoulder, elbow and wrist centres (3,) [m] at q."""
        return self.shoulder, self.elbow.tool_pose(q)[:3, 3], self.wrist.tool_pose(q)[:3, 3]

    def swivel(self, q: np.ndarray) -> float:
        """psi [rad] at q."""
        return swivel_angle(*self.points(q))[0]

    def swivel_gradient(self, q: np.ndarray, h: float = 1e-7) -> np.ndarray:
        """d psi / dq (dof,) through the elbow and wrist Jacobians (chain rule).

        d psi / dE is analytic, d psi / dW by central differences.
        """
        S, E, W = self.points(q)
        u = (W - S) / np.linalg.norm(W - S)
        r = DOWN - (DOWN @ u) * u
        r /= np.linalg.norm(r)
        e = (E - S) - ((E - S) @ u) * u
        x, y, ur = r @ e, u @ np.cross(r, e), np.cross(u, r)
        grad_E = (x * ur - y * r) / (x * x + y * y)
        grad_W = np.zeros(3)
        for k in range(3):
            d = np.zeros(3)
            d[k] = h
            grad_W[k] = (swivel_angle(S, E, W + d)[0] - swivel_angle(S, E, W - d)[0]) / (2 * h)
        return grad_E @ self.elbow.jacobian(q)[:3] + grad_W @ self.wrist.jacobian(q)[:3]


def solve_ik(
    geometry: ArmGeometry,
    X_target: np.ndarray,
    psi: float,
    q0: np.ndarray,
    tolerance: float = 1e-10,
    iterations: int = 30,
) -> tuple[np.ndarray, bool]:
    """Joint angles (dof,) [rad] with the hand at X_target (4, 4) and swivel psi [rad].

    Damped Newton from q0 on [position; orientation; swivel]; returns (q, converged).
    """
    q = np.array(q0, dtype=float)
    for _ in range(iterations):
        T = geometry.hand.tool_pose(q)
        error = np.concatenate(
            [
                X_target[:3, 3] - T[:3, 3],
                rotation_vector(X_target[:3, :3] @ T[:3, :3].T),
                [np.angle(np.exp(1j * (psi - geometry.swivel(q))))],
            ]
        )
        if np.max(np.abs(error)) < tolerance:
            return q, True
        A = np.vstack([geometry.hand.jacobian(q), geometry.swivel_gradient(q)])
        q = q + np.linalg.solve(A.T @ A + 1e-10 * np.eye(len(q)), A.T @ error)
    return q, False
