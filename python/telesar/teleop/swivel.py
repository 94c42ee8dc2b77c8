"""The elbow swivel angle of an anthropomorphic arm, and inverse kinematics that sets it.

The swivel angle psi is the rotation of the elbow E about the shoulder-wrist
axis u = (W - S)/|W - S|, measured from the plane that contains u and the
downward vertical: psi = 0 with the elbow hanging below the axis, positive
by the right-hand rule about u (for the right arm in the Fig. 4 posture: the
elbow towards the body, +y; out to the side is negative).
It is undefined when u is vertical; :func:`swivel_angle` then reports zero
observability and returns 0.

The centres come from an MJCF's ``elbow`` and ``wrist`` sites, or from the arm's joint axes
(:meth:`ArmGeometry.from_axes`): where the shoulder's three axes meet, the elbow axis's point
nearest the shoulder and the wrist, where the wrist's three axes meet. For an S-R-S arm (the
bundled one, OpenArm) the axes meet and the centres are exact; for an arm with offsets they are
least-squares points, reported in ``offsets``. The swivel's inverse (:func:`solve_ik`, the
mapping's) is numerical either way, from the forward kinematics of those points.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

import telesar._core as _core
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
    shoulder_centre: np.ndarray | None = None  # (3,) [m] world; None: link 0's frame origin
    offsets: dict | None = None  # [m] the centres' distances from their axes (from_axes)

    def __post_init__(self) -> None:
        self.core = _core.SwivelGeometry(self.hand, self.elbow, self.wrist, self.shoulder_centre)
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

    @classmethod
    def from_axes(
        cls,
        hand: ArmModel,
        shoulder: tuple[int, int, int] = (0, 1, 2),
        elbow: int = 3,
        wrist: tuple[int, int, int] = (4, 5, 6),
    ) -> ArmGeometry:
        """The centres from the joint axes of ``hand`` (its tool at the hand) at the zero
        posture: S on the first shoulder axis nearest the other two (fixed: no joint moves it),
        W nearest the three wrist axes and E on the elbow axis midway between its points nearest
        S and W; E and W carried by the elbow's link. ``offsets`` [m]: S's largest distance from
        a shoulder axis, W's from a wrist axis, and the two elbow points' distance (all 0 for an
        S-R-S arm). ValueError for joint indices out of order or parallel axes."""
        if not (
            len(shoulder) == 3
            and len(wrist) == 3
            and 0 <= shoulder[0] < shoulder[1] < shoulder[2] < elbow < wrist[0] < wrist[1]
            and wrist[1] < wrist[2] < hand.dof
        ):
            raise ValueError(
                f"shoulder {tuple(shoulder)}, elbow {elbow}, wrist {tuple(wrist)}: need three "
                f"shoulder joints, the elbow, three wrist joints, in chain order (dof {hand.dof})"
            )
        c, a = joint_axes(hand, np.zeros(hand.dof))
        S, s_off = _nearest_on_axis(c, a, shoulder)
        W, w_off = _nearest_to_axes(c, a, wrist)
        ce, ae = c[elbow], a[elbow]
        feet = [ce + ae * ae.dot(x - ce) for x in (S, W)]
        E = (feet[0] + feet[1]) / 2
        # E and W ride on the elbow's link (the forearm): the wrist joints do not move them.
        links, _, _, gravity = hand.__getstate__()
        X_WL = hand.link_poses(np.zeros(hand.dof))[wrist[0] - 1]
        models = []
        for point in (E, W):
            X_BT = np.eye(4)
            X_BT[:3, 3] = X_WL[:3, :3].T @ (point - X_WL[:3, 3])
            models.append(ArmModel(links, wrist[0] - 1, X_BT, gravity))
        offsets = {"shoulder": s_off, "elbow": float(np.linalg.norm(feet[1] - feet[0])),
                   "wrist": w_off}  # fmt: skip
        return cls(hand, models[0], models[1], S, offsets)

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


def joint_axes(arm: ArmModel, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each joint's axis at q: a point (dof, 3) [m] and the unit direction (dof, 3), world."""
    X = arm.link_poses(q)
    points, directions = [], []
    for X_WB, link in zip(X, arm.links, strict=True):
        points.append(X_WB[:3, 3] + X_WB[:3, :3] @ link.anchor_B)
        axis = X_WB[:3, :3] @ link.axis_B
        directions.append(axis / np.linalg.norm(axis))
    return np.array(points), np.array(directions)


def _off_axis(c: np.ndarray, a: np.ndarray, x: np.ndarray) -> float:
    """[m] the distance of x from the line through c along the unit a."""
    r = x - c
    return float(np.linalg.norm(r - a * a.dot(r)))


def _nearest_on_axis(c: np.ndarray, a: np.ndarray, joints) -> tuple[np.ndarray, float]:
    """The point of the first joint's axis nearest (least squares) the others' axes, and its
    largest distance from any of them [m]."""
    first, *others = joints
    P = [np.eye(3) - np.outer(a[j], a[j]) for j in others]
    den = sum(a[first] @ Pj @ a[first] for Pj in P)
    if den < 1e-12:
        raise ValueError(f"the axes of joints {tuple(joints)} are parallel: no centre")
    t = -sum(a[first] @ Pj @ (c[first] - c[j]) for Pj, j in zip(P, others, strict=True)) / den
    x = c[first] + t * a[first]
    return x, max(_off_axis(c[j], a[j], x) for j in joints)


def _nearest_to_axes(c: np.ndarray, a: np.ndarray, joints) -> tuple[np.ndarray, float]:
    """The point nearest (least squares) the joints' axes, and its largest distance [m]."""
    P = [np.eye(3) - np.outer(a[j], a[j]) for j in joints]
    A = sum(P)
    if np.linalg.cond(A) > 1e12:
        raise ValueError(f"the axes of joints {tuple(joints)} are parallel: no centre")
    x = np.linalg.solve(A, sum(Pj @ c[j] for Pj, j in zip(P, joints, strict=True)))
    return x, max(_off_axis(c[j], a[j], x) for j in joints)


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


def plant_geometry(plant) -> ArmGeometry:
    """The swivel geometry of a plant's arm (a :class:`telesar.sim.MujocoArm`): the model's
    ``elbow`` and ``wrist`` sites where it has both, else from the joint axes."""
    sites = [
        mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_SITE, s) for s in ("elbow", "wrist")
    ]
    if min(sites) >= 0:
        points = (ArmModel.from_mujoco(plant.model, s) for s in ("elbow", "wrist"))
        return ArmGeometry(plant.arm, *points)
    return ArmGeometry.from_axes(plant.arm)
