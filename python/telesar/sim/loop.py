"""The closed loop: plant readings -> impedance controller -> plant torques, one tick at a time."""

from __future__ import annotations

import time

import numpy as np

from telesar._core import ImpedanceStep, SafetySupervisor
from telesar.arm import Arm
from telesar.control import ImpedanceController


class ClosedLoop:
    """Runs ``controller`` on ``plant`` from the wrist sensor reading, and times itself.

    ``plant`` is any :class:`telesar.arm.Arm`: the MuJoCo arm, or a
    :class:`telesar.hw.can_arm.CanArm` on real or simulated drives. With a
    ``supervisor`` (:class:`telesar.SafetySupervisor`) every torque passes it
    before the plant: a non-finite reading never reaches the controller (the
    supervisor gets it and disables the arm), a non-finite controller output
    reaches the supervisor as such (its controlled stop), and once the supervisor
    is disabled the arm is braked (``plant.brake()``), never sent zero torque.
    Without a supervisor a non-finite output brakes the arm too.
    """

    def __init__(
        self,
        plant: Arm,
        controller: ImpedanceController,
        supervisor: SafetySupervisor | None = None,
    ) -> None:
        if not controller.has_wrist_sensor:
            controller.set_wrist_sensor(plant.wrist_sensor)
        self.plant, self.controller, self.supervisor = plant, controller, supervisor
        self.ticks = 0
        self.saturated_ticks = 0
        self.wall_time = 0.0  # [s] spent in tick()
        self.last_reading = None  # the ArmReading the controller saw last
        self.last_command = None  # (dof,) [N m] the torque written last; None: braked
        self._nan = np.full(plant.arm.dof, np.nan)  # a non-finite command for the supervisor

    def tick(
        self,
        X_WT0: np.ndarray,
        V_WT0: np.ndarray | None = None,
        A_WT0: np.ndarray | None = None,
        q_joint0: float = 0.0,
        qd_joint0: float = 0.0,
        external: tuple[str, ...] = (),
    ) -> ImpedanceStep:
        """One control period towards the target pose X_WT0 (4, 4), twist V_WT0 (6,) [m/s;
        rad/s], acceleration A_WT0 (6,) [m/s^2; rad/s^2] and PD-joint target q_joint0 [rad],
        qd_joint0 [rad/s]; ``external``: fault names for the supervisor from outside the loop.
        Returns the controller's step."""
        start = time.perf_counter()
        reading = self.last_reading = self.plant.read()
        finite = all(np.all(np.isfinite(v)) for v in (reading.q, reading.qd, reading.wrench_S))
        nan = self._nan
        command = nan
        if finite or self.supervisor is None:
            tau = self.controller.step_from_sensor(
                reading.q, reading.qd, reading.wrench_S, X_WT0, V_WT0, A_WT0, q_joint0, qd_joint0
            )
            command = tau if self.controller.last.finite else nan
        if self.supervisor is not None:
            F_ext_WT = self.controller.last.F_ext_WT if finite else np.full(6, np.nan)
            faults = sorted(set(external) | set(reading.faults))
            command = self.supervisor.check(
                reading.q,
                reading.qd,
                command,
                F_ext_WT,
                faults,
                reading.feedback_age,
                reading.sensor_age,
            )
            if self.supervisor.state == "disabled":
                command = nan
        if np.all(np.isfinite(command)):
            self.plant.write(command)
            self.last_command = command
        else:
            self.plant.brake()
            self.last_command = None
        self.wall_time += time.perf_counter() - start
        self.ticks += 1
        step = self.controller.last
        self.saturated_ticks += bool(step.saturated.any())
        return step

    def restart(self) -> bool:
        """After a stop: the arm enabled again (drive faults reset), one reading checked by
        the supervisor, which is reset if it shows no fault. True if the loop may run on;
        the torque then ramps from what the brakes hold."""
        self.plant.enable()
        reading = self.last_reading = self.plant.read()
        self.controller.step_from_sensor(reading.q, reading.qd, reading.wrench_S, np.eye(4))
        faults = sorted(reading.faults)
        self.supervisor.check(
            reading.q, reading.qd, self._nan, self.controller.last.F_ext_WT, faults,
            reading.feedback_age, reading.sensor_age,
        )  # fmt: skip
        if not self.supervisor.reset():
            return False
        self.supervisor.set_reference(self.plant.arm.gravity_torques(reading.q))
        return True

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second spent in the loop."""
        return self.ticks * self.plant.dt / self.wall_time if self.wall_time > 0 else float("nan")
