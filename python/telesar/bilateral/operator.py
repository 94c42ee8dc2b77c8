"""The operator holding the master's handle (issue 13): the hand's wrench on the handle and the
elbow accelerometer on the upper arm, the sensor that resolves the slave's 7th DOF.

Each control tick k (time t_k = k dt [s]), from the handle's true pose and twist:

- the wrench: the grasp (telesar.bilateral.grasp) pulls the handle toward the intended pose,
  the start pose X0 moved by the scenario's x_k along the world's x (telesar.bilateral.
  scenarios), and the hand carries its own weight (the master plant has the hand's mass at the
  handle): applied wrench = grasp wrench - m_hand g;
- the arm's posture (:meth:`SimulatedOperator.observe`): the hand AT the handle's true pose, in
  the operator's frame (the master calibration's inverse applied to the slave-world pose), the
  elbow at the intended swivel psi_k: ``telesar.teleop.swivel.solve_ik`` from the last tick's
  posture (RuntimeError if it does not converge);
- the elbow sensor: the ``elbow_sensor`` site's acceleration by the backward second difference
  of its positions, a_k = (p_k - 2 p_{k-1} + p_{k-2}) / dt^2 (causal: the arm's motion up to
  t_k; the central estimate of the acceleration at t_{k-1}, one tick late; before t_0 the arm
  was at rest, p_{-1} = p_{-2} = p_0), the specific force at that middle tick f_S =
  R_{k-1}^T (a_k - g) in the sensor's frame (R: the site's orientation) plus a constant bias and
  seeded white noise, sampled at the sensor's rate and held between samples (as
  :class:`telesar.teleop.elbow_sensor.ElbowAccelerometer`, whose defaults these are).

After the plan's last tick the operator holds its last intention.
"""

from __future__ import annotations

import inspect

import numpy as np

import telesar._core as _core
from telesar.bilateral.grasp import HandGrasp
from telesar.bilateral.scenarios import Intention
from telesar.data import keyframe
from telesar.teleop.elbow_sensor import ElbowAccelerometer
from telesar.teleop.operator import OPERATOR_XML, operator_geometry, operator_model

# The unilateral sensor's rate [Hz], noise [m/s^2], bias (3,) [m/s^2] and seed: one source.
ACCELEROMETER = {
    name: p.default
    for name, p in inspect.signature(ElbowAccelerometer).parameters.items()
    if p.default is not inspect.Parameter.empty
}


class SimulatedOperator:
    """The operator's ``side`` arm on the handle, following ``plan`` (sampled every ``dt`` [s],
    the control period) from the intended start pose ``X0`` (4, 4, slave world) through
    ``grasp``; ``calibration`` (4, 4): the master's frame in the slave's world (the operator's
    frame is its inverse applied to slave-world poses); the accelerometer's ``rate`` [Hz],
    ``noise`` [m/s^2] (std per axis), ``bias`` (3,) [m/s^2] and ``seed``."""

    def __init__(self, plan: Intention, grasp: HandGrasp, X0: np.ndarray,
                 calibration: np.ndarray, dt: float, side: str = "right",
                 rate: float = ACCELEROMETER["rate"], noise: float = ACCELEROMETER["noise"],
                 bias: tuple[float, float, float] = ACCELEROMETER["bias"],
                 seed: int = ACCELEROMETER["seed"]) -> None:  # fmt: skip
        X0, calibration = np.asarray(X0, dtype=float), np.asarray(calibration, dtype=float)
        for name, X in (("X0", X0), ("calibration", calibration)):
            if X.shape != (4, 4) or not np.all(np.isfinite(X)):
                raise ValueError(f"{name} must be a finite (4, 4) pose")
        if not (np.isfinite(dt) and dt > 0 and np.isfinite(rate) and rate > 0):
            raise ValueError(f"dt [s] and rate [Hz] must be finite and > 0, got {dt}, {rate}")
        if not (np.isfinite(noise) and noise >= 0):
            raise ValueError(f"noise must be finite and >= 0 [m/s^2], got {noise}")
        self.bias = np.asarray(bias, dtype=float)
        if self.bias.shape != (3,) or not np.all(np.isfinite(self.bias)):
            raise ValueError(f"bias must be finite with shape (3,) [m/s^2], got {bias}")
        self.plan, self.grasp, self.X0, self.dt, self.side = plan, grasp, X0, float(dt), side
        self.period, self.noise = 1.0 / rate, float(noise)  # [s], [m/s^2]
        self.X_operator_world = np.linalg.inv(calibration)
        self.geometry = operator_geometry(side)
        self.site = operator_model("elbow_sensor", side)
        self.gravity = self.site.gravity  # (3,) [m/s^2] the operator's world's
        self.hand_weight = grasp.hand_mass * self.gravity  # (3,) [N], carried by the operator
        self._rng = np.random.default_rng(seed)
        # The arm's posture starts at the Fig. 4 keyframe (the IK's warm start); each tick runs
        # in C++ (cpp/sim/simulated_operator.hpp), its noise drawn here sample by sample.
        settings = {
            "dt": self.dt, "period": self.period, "K": grasp.K, "B": grasp.B,
            "K_rot": grasp.K_rot, "B_rot": grasp.B_rot, "hand_weight": self.hand_weight,
            "gravity": self.gravity, "bias": self.bias, "X0": X0,
            "X_operator_world": self.X_operator_world,
        }  # fmt: skip
        plan_tables = (np.asarray(a, dtype=float) for a in (plan.x, plan.v, plan.swivel))
        self.core = _core.SimulatedOperator(self.geometry.core, self.site, settings, *plan_tables,
                                            keyframe("fig4", OPERATOR_XML))  # fmt: skip

    @property
    def q(self) -> np.ndarray:
        """(7,) [rad] the arm's posture at the last tick observed (set: the IK's warm start)."""
        return self.core.q

    @q.setter
    def q(self, q: np.ndarray) -> None:
        self.core.q = q

    @property
    def tick(self) -> int:
        """The last tick observed (-1: none yet)."""
        return self.core.tick

    @property
    def reading(self) -> np.ndarray:
        """(3,) [m/s^2] the accelerometer's held reading, sensor frame."""
        return self.core.reading

    def intended(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """The intended handle pose (4, 4) and twist (6,) [m/s; rad/s] at tick k, world."""
        return self.core.intended(k)

    def swivel(self, k: int) -> float:
        """[rad] the intended (and held) elbow swivel at tick k."""
        return self.core.swivel(k)

    def wrench(self, k: int, X_handle: np.ndarray, V_handle: np.ndarray) -> np.ndarray:
        """(6,) [N; N m about the handle point] the hand's wrench on the handle at tick k, world
        frame, from the handle's true pose X_handle (4, 4) and twist V_handle (6,) [m/s; rad/s]:
        the grasp's, less the hand's weight (which the operator carries)."""
        return self.core.wrench(k, X_handle, V_handle)

    def observe(self, k: int, X_handle: np.ndarray) -> np.ndarray:
        """The arm at tick k with its hand at the handle's true pose X_handle (4, 4, slave
        world) and the intended swivel; ticks in order from 0 (ValueError otherwise; RuntimeError
        if the arm cannot hold the handle). The accelerometer's reading (3,) [m/s^2], sensor
        frame (new at the sensor's rate, else the held one)."""
        due = self.core.sample_due(k) and k == self.tick + 1
        noise = self._rng.normal(0.0, self.noise, 3) if due else np.zeros(3)
        return self.core.observe(k, X_handle, noise)
