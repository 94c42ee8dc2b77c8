"""The tick runner: an arm's readings -> :class:`telesar.ControlTick` -> its torques or brakes."""

from __future__ import annotations

import time

import telesar._core as _core
from telesar._core import ControlTick, ImpedanceStep, SafetyLimits, SafetySupervisor
from telesar.arm import Arm
from telesar.control import GravityCompensation, ImpedanceController


class ClosedLoop:
    """Runs ``controller`` on ``plant`` through the C++ :class:`telesar.ControlTick`, the tick
    every loop runs (the C++ rollouts and the C++ host too), and times itself.

    ``plant`` is any :class:`telesar.arm.Arm`: the MuJoCo arm, or a
    :class:`telesar.hw.can_arm.CanArm` on real or simulated drives. Every torque passes the
    ``supervisor`` (:class:`telesar.SafetySupervisor`; default: one with ``limits``, or the
    core's defaults for the plant's arm) before the plant: a non-finite reading never reaches
    the controller, and once the supervisor is disabled the arm is braked
    (``plant.brake()``), never sent zero torque.
    """

    def __init__(
        self,
        plant: Arm,
        controller: ImpedanceController | GravityCompensation,
        supervisor: SafetySupervisor | None = None,
        limits: SafetyLimits | None = None,
    ) -> None:
        if not isinstance(controller, (_core.ImpedanceController, _core.GravityCompensation)):
            raise TypeError(
                "controller must be a telesar.ImpedanceController or a GravityCompensation, got "
                f"{type(controller).__name__}"
            )
        if not controller.has_wrist_sensor and plant.wrist_sensor is not None:
            controller.set_wrist_sensor(plant.wrist_sensor)
        if supervisor is None:
            supervisor = SafetySupervisor(plant.arm, plant.dt, limits)
        elif limits is not None:
            raise ValueError("give the supervisor or its limits, not both")
        self.plant, self.controller, self.supervisor = plant, controller, supervisor
        self.control_tick = ControlTick(controller, supervisor)
        self.ticks = 0
        self.saturated_ticks = 0
        self.wall_time = 0.0  # [s] spent in tick()
        self.last_reading = None  # the ArmReading the controller saw last
        self.last_command = None  # (dof,) [N m] the torque written last; None: braked

    def tick(
        self,
        X_WT0=None,
        V_WT0=None,
        A_WT0=None,
        q_joint0: float = 0.0,
        qd_joint0: float = 0.0,
        external: tuple[str, ...] = (),
    ) -> ImpedanceStep:
        """One control period towards the target pose X_WT0 (4, 4), twist V_WT0 (6,) [m/s;
        rad/s], acceleration A_WT0 (6,) [m/s^2; rad/s^2] and PD-joint target q_joint0 [rad],
        qd_joint0 [rad/s] (ignored by gravity compensation); ``external``: fault names for the
        supervisor from outside the loop. Returns the controller's step."""
        start = time.perf_counter()
        reading = self.last_reading = self.plant.read()
        command = self.control_tick.step(
            reading.q, reading.qd, reading.wrench_S, X_WT0, V_WT0, A_WT0, q_joint0, qd_joint0,
            external=sorted(set(external) | set(reading.faults)),
            feedback_age=reading.feedback_age, sensor_age=reading.sensor_age,
        )  # fmt: skip
        if command is None:
            self.plant.brake()
        else:
            self.plant.write(command)
        self.last_command = command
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
        return self.control_tick.restart(
            reading.q, reading.qd, reading.wrench_S, external=sorted(reading.faults),
            feedback_age=reading.feedback_age, sensor_age=reading.sensor_age,
        )  # fmt: skip

    @property
    def safety(self) -> dict:
        """What the supervisor did so far (:meth:`telesar.ControlTick.summary`)."""
        return self.control_tick.summary()

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second spent in the loop."""
        return self.ticks * self.plant.dt / self.wall_time if self.wall_time > 0 else float("nan")


def stopped(summary: dict) -> str | None:
    """None if the run's supervisor never stopped it, else what stopped it first (from a
    :meth:`telesar.ControlTick.summary`)."""
    if not summary["events"]:
        return None
    e = summary["events"][0]
    return f"{e['fault']} at {e['time']:.3f} s"
