"""The master side as a device: :class:`MasterDevice`, the slave's arm interface
(:class:`telesar.arm.Arm`: read, write, enable, brake) for the force-feedback master, and
:class:`SimulatedMaster`, the MuJoCo master plant with a simulated operator's hand on it.

A master device's world frame is the slave's: the poses its model gives (``arm.tool_pose``)
are in the slave's world (the bundled master's kinematics are the slave's, on the same base:
telesar.models.master). It also reads the operator's elbow accelerometer (``elbow_accel``),
which travels to the slave in the link's packet (``Packet.f_elbow``).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from telesar.arm import Arm, ArmReading
from telesar.bilateral.grasp import HandGrasp
from telesar.bilateral.operator import SimulatedOperator
from telesar.bilateral.scenarios import Intention
from telesar.models.master import SENSOR_SITE, TOOL_SITE, controller_arm, master_spec
from telesar.sim import MujocoArm
from telesar.wrist_sensor import wrist_sensor_from_mujoco


@runtime_checkable
class MasterDevice(Arm, Protocol):
    """A force-feedback master: the arm interface, its world the slave's, plus the operator's
    ``side`` ("right" or "left") and elbow accelerometer."""

    side: str

    def elbow_accel(self) -> np.ndarray:
        """(3,) [m/s^2] the operator's elbow accelerometer, its sensor frame (the latest
        sample, held between samples); zeros if the device has none."""


class SimulatedMaster:
    """The master plant (``master_spec(grasp.hand_mass)``: the operator's hand a point mass at
    the handle) under ``profile`` at ``control_rate`` [Hz], from the Fig. 4 posture, with the
    controller's model ``arm`` (:func:`controller_arm`, no hand) and the handle's sensor
    ``wrist_sensor`` (without the hand); the :class:`SimulatedOperator` on it follows ``plan``
    through ``grasp`` from the handle's pose as the master first reads it (one ``read()``
    here), ``calibration`` and ``side`` as the operator's, ``accelerometer`` its sensor's
    settings (rate, noise, bias, seed).

    Each :meth:`write` (and :meth:`brake`) is one control period: the operator's wrench from
    the handle's true pose and twist pushed on the handle, then the plant stepped, then the
    operator's arm observed at the new state (its elbow reading for :meth:`elbow_accel`)."""

    def __init__(
        self,
        profile: str,
        control_rate: float,
        plan: Intention,
        grasp: HandGrasp,
        calibration: np.ndarray,
        side: str = "right",
        **accelerometer,
    ) -> None:
        self.plant = MujocoArm(profile, control_rate, xml=master_spec(grasp.hand_mass),
                               tool_site=TOOL_SITE, sensor_site=SENSOR_SITE)  # fmt: skip
        self.plant.reset(self.plant.model.key_qpos[self.plant.model.key("fig4").id])
        self.arm = controller_arm()
        self.wrist_sensor = wrist_sensor_from_mujoco(master_spec(0.0).compile(), SENSOR_SITE,
                                                     TOOL_SITE)  # fmt: skip
        self.dt = self.plant.dt  # [s]
        X0 = self.arm.tool_pose(self.plant.read().q)
        self.operator = SimulatedOperator(plan, grasp, X0, calibration, self.dt, side,
                                          **accelerometer)  # fmt: skip
        if not np.array_equal(self.operator.gravity, self.arm.gravity):
            raise ValueError("the operator's and the master's gravity differ: one world")
        self.side = self.operator.side
        self._tick = 0
        self.operator.observe(0, self.arm.tool_pose(self.plant.data.qpos))
        self.handle = np.eye(4)  # (4, 4) the handle's true pose over the last period, world
        self.wrench = np.zeros(6)  # (6,) [N; N m] the operator's wrench over the last period

    def handle_state(self) -> tuple[np.ndarray, np.ndarray]:
        """The handle's true pose (4, 4) and twist (6,) [m/s; rad/s], world (the simulation's
        truth, not a reading)."""
        q, qd = self.plant.data.qpos.copy(), self.plant.data.qvel.copy()
        return self.arm.tool_pose(q), self.arm.tool_twist(q, qd)

    def read(self) -> ArmReading:
        return self.plant.read()

    def write(self, tau: np.ndarray) -> None:
        """Torques (dof,) [N m] for the next period; ValueError, nothing applied, if not of
        that shape, not finite or beyond the torque limits."""
        tau = np.asarray(tau, dtype=float)
        dof, limits = self.arm.dof, self.plant.arm.torque_limits
        if tau.shape != (dof,):
            raise ValueError(f"tau must have shape ({dof},), got {tau.shape}")
        if not np.all(np.isfinite(tau)):
            raise ValueError("tau must be finite")
        if np.any(np.abs(tau) > limits * (1 + 1e-12)):
            raise ValueError(f"tau exceeds the torque limits {limits} [N m]: {tau}")
        self._period(lambda: self.plant.step(tau))

    def enable(self) -> None:
        self.plant.enable()

    def brake(self) -> None:
        """Drives off, every brake grips (the operator still holding); the period passes."""
        self._period(self.plant.brake)

    def elbow_accel(self) -> np.ndarray:
        return self.operator.reading.copy()

    def _period(self, step) -> None:
        """One control period: the operator's wrench, ``step`` of the plant, the operator's
        arm at the new state."""
        self.handle, V_h = self.handle_state()
        self.wrench = self.operator.wrench(self._tick, self.handle, V_h)
        self.plant.push(self.wrench[:3], self.wrench[3:])
        step()
        self._tick += 1
        self.operator.observe(self._tick, self.arm.tool_pose(self.plant.data.qpos))
