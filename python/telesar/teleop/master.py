"""The 6-DOF master arm: it measures the operator's hand pose through its own encoders.

The master is a 6R linkage (the slave's kinematics with shoulder yaw locked)
whose base sits at the operator's shoulder and whose handle the operator
holds. Each sample solves the master's joint angles for the hand pose, rounds
them to encoder counts (plus count noise) and returns the forward kinematics
of those counts, mapped to the slave's base frame by a calibration transform
and an optional scale about the master's origin.
"""

from __future__ import annotations

import numpy as np

from telesar._core import rotation_vector
from telesar.data import ARM_XML, REDUNDANT_JOINT, keyframe
from telesar.mirror import check_side, mirror_arm
from telesar.model import ArmModel
from telesar.models.robots import Robot
from telesar.teleop.operator import operator_hand

LOCKED_JOINT = REDUNDANT_JOINT  # the 6-DOF master has no upper-arm rotation


def shoulder_frame(arm: ArmModel) -> np.ndarray:
    """(4, 4) world axes at the origin of the arm's first link (its shoulder)."""
    X = np.eye(4)
    X[:3, 3] = arm.link_poses(np.zeros(arm.dof))[0, :3, 3]
    return X


class MasterArm:
    """Args:
    rate: [Hz] sampling rate; between samples the last one is held.
    counts_per_rev: encoder resolution of each master joint.
    noise_counts: std of the count noise.
    calibration: (4, 4) master frame -> slave world; default: the slave's shoulder frame.
    scale: positions scaled about the master origin before the calibration.
    side: the master's arm, "right", or "left" (the linkage's mirror image).
    """

    def __init__(
        self,
        rate: float = 1000.0,
        counts_per_rev: int = 2**17,
        noise_counts: float = 0.5,
        calibration: np.ndarray | None = None,
        scale: float = 1.0,
        seed: int = 0,
        side: str = "right",
    ) -> None:
        if not (rate > 0 and counts_per_rev > 0 and noise_counts >= 0 and scale > 0):
            raise ValueError("rate, counts_per_rev and scale must be > 0, noise_counts >= 0")
        self.model = ArmModel.from_mjcf(ARM_XML)
        if check_side(side) == "left":
            self.model = mirror_arm(self.model)
        self.side = side
        self._joints = [i for i, n in enumerate(self.model.joint_names) if n != LOCKED_JOINT]
        # Master frame: origin at the linkage's shoulder, axes of the world.
        self._X_WM = shoulder_frame(self.model)
        self.calibration = (
            self._X_WM.copy() if calibration is None else np.asarray(calibration, float)
        )
        if self.calibration.shape != (4, 4) or not np.all(np.isfinite(self.calibration)):
            raise ValueError("calibration must be a finite (4, 4) transform")
        self.period, self.scale = 1.0 / rate, scale
        self.quantum = 2 * np.pi / counts_per_rev  # [rad]
        self.noise_counts = noise_counts
        self._rng = np.random.default_rng(seed)
        self.q = keyframe("fig4")  # master joints (locked joint stays 0)
        self._last_time, self._last = -np.inf, None

    def _solve(self, X_W: np.ndarray) -> None:
        """Master joints for a handle pose X_W (4, 4) (Newton on the six free joints)."""
        for _ in range(20):
            T = self.model.tool_pose(self.q)
            error = np.concatenate(
                [X_W[:3, 3] - T[:3, 3], rotation_vector(X_W[:3, :3] @ T[:3, :3].T)]
            )
            if np.max(np.abs(error)) < 1e-11:
                return
            J = self.model.jacobian(self.q)[:, self._joints]
            self.q[self._joints] += np.linalg.solve(J, error)
        raise ValueError("the master cannot reach the operator's hand pose")

    def sample(self, t: float, X_hand: np.ndarray) -> np.ndarray:
        """The master's reading at time t [s] of the hand pose X_hand (4, 4, operator frame):
        (4, 4) pose in the slave's world frame, held between samples."""
        if self._last is not None and t < self._last_time + self.period - 1e-9:
            return self._last
        self._solve(self._X_WM @ X_hand)
        counts = np.round(self.q / self.quantum) + self._rng.normal(
            0, self.noise_counts, self.q.size
        )
        counts[[i for i in range(self.model.dof) if i not in self._joints]] = 0.0
        X_M = np.linalg.inv(self._X_WM) @ self.model.tool_pose(counts * self.quantum)
        X_M[:3, 3] *= self.scale
        self._last_time, self._last = t, self.calibration @ X_M
        return self._last


def master_calibration(robot: Robot, plant) -> np.ndarray:
    """(4, 4) the master's frame (origin at the operator's shoulder) in the world of ``robot``'s
    ``plant``: the robot's ``master_frame`` rule at the Fig. 4 postures of both arms (the
    shoulder frame for equal arms, else the operator's hand put onto the slave's)."""
    if robot.master_frame == "shoulder":
        return shoulder_frame(plant.arm)
    X_slave, X_operator = plant.arm.tool_pose(robot.q0(plant)), operator_hand(robot.side)
    C = np.eye(4)
    C[:3, :3] = X_slave[:3, :3] @ X_operator[:3, :3].T
    C[:3, 3] = X_slave[:3, 3] - C[:3, :3] @ X_operator[:3, 3]
    return C
