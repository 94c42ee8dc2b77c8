"""The elbow sensor: a 3-axis accelerometer on the operator's upper arm, and the swivel estimate.

Reading: the specific force at the sensor, f_S = R_WS^T (a_S - g) [m/s^2], in
the sensor frame, plus a constant bias and white noise, at the sensor's rate.

Estimate: the master gives the hand pose, hence the wrist centre W; with the
shoulder S and the operator's segment lengths the elbow lies on a circle
E(psi). For each psi the upper arm's orientation is fixed (its axis towards
S - E, the elbow axis normal to the plane S, E, W), so gravity has a predicted
direction in the sensor frame; the estimate is the psi whose prediction
matches the measured direction (Gauss-Newton in psi).

Where gravity cannot see psi the estimator holds and says so:
  - the shoulder-wrist axis near vertical: rotating about it leaves gravity's
    direction unchanged (sensitivity |d g_S / d psi| -> 0);
  - the elbow straight: the upper arm's rotation about its axis is undefined;
  - the arm accelerating: |f_S| far from g, gravity's direction is corrupted.
The update is blended by a weight in [0, 1] from these (1: full update, 0:
hold); the output is low-pass filtered and never NaN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import telesar._core as _core
from telesar.teleop.operator import OperatorMotion, operator_model
from telesar.teleop.swivel import ArmGeometry

GRAVITY = _core.SwivelEstimator.GRAVITY  # [m/s^2] 9.81


class ElbowAccelerometer:
    """The simulated sensor on the operator's ``elbow_sensor`` site."""

    def __init__(
        self,
        motion: OperatorMotion,
        rate: float = 100.0,
        noise: float = 0.02,
        bias: tuple[float, float, float] = (0.05, -0.03, 0.04),
        seed: int = 0,
    ) -> None:
        self.site = operator_model("elbow_sensor", motion.side)  # on the motion's arm
        self.motion, self.period, self.noise = motion, 1.0 / rate, noise
        self.bias = np.asarray(bias, dtype=float)
        dt = motion.t[1] - motion.t[0]
        self._qd = np.gradient(motion.q, dt, axis=0)
        self._qdd = np.gradient(self._qd, dt, axis=0)
        self._rng = np.random.default_rng(seed)
        self._last_time, self._last = -np.inf, None

    def true_specific_force(self, t: float) -> np.ndarray:
        """(3,) [m/s^2] f_S at time t without bias or noise."""
        m = self.motion
        q, qd, qdd = (
            np.array([np.interp(t, m.t, a[:, j]) for j in range(a.shape[1])])
            for a in (m.q, self._qd, self._qdd)
        )
        a_S = self.site.jacobian(q)[:3] @ qdd + self.site.jacobian_dot_qdot(q, qd)[:3]
        R = self.site.tool_pose(q)[:3, :3]
        return R.T @ (a_S - self.site.gravity)

    def sample(self, t: float) -> np.ndarray:
        """The reading at time t [s], held between samples."""
        if self._last is None or t >= self._last_time + self.period - 1e-9:
            noise = self._rng.normal(0.0, self.noise, 3)
            self._last_time, self._last = t, self.true_specific_force(t) + self.bias + noise
        return self._last


@dataclass
class SwivelEstimate:
    psi: float  # [rad] filtered estimate
    weight: float  # [0, 1] how much this update moved it (0: held)
    observable: bool


class SwivelEstimator:
    """Operator's swivel angle from the accelerometer and the hand pose (operator frame).

    A thin wrapper of the C++ estimator (telesar/swivel_estimator.hpp, ``core``), which the
    teleoperation tick uses in place."""

    def __init__(
        self,
        geometry: ArmGeometry,
        min_sensitivity: float = 0.15,
        full_sensitivity: float = 0.35,
        accel_tolerance: float = 1.5,
        filter_hz: float = 8.0,
        psi0: float = 0.0,
    ) -> None:
        self.geometry = geometry
        self.min_sensitivity, self.full_sensitivity = min_sensitivity, full_sensitivity
        self.accel_tolerance, self.filter_hz = accel_tolerance, filter_hz
        self.core = _core.SwivelEstimator(
            geometry.core, min_sensitivity, full_sensitivity, accel_tolerance, filter_hz, psi0
        )

    @property
    def psi(self) -> float:
        """[rad] the filtered estimate."""
        return self.core.psi

    def predicted(self, X_hand: np.ndarray, psi: float) -> np.ndarray | None:
        """Unit (3,) direction of -g in the upper-arm frame at swivel psi; None if undefined."""
        return self.core.predicted(X_hand, psi)

    def update(self, X_hand: np.ndarray, f_S: np.ndarray, dt: float) -> SwivelEstimate:
        """One update from the hand pose (4, 4), the reading f_S (3,) [m/s^2] and dt [s]."""
        return SwivelEstimate(*self.core.update(X_hand, np.asarray(f_S, dtype=float), dt))
