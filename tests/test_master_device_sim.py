"""The master as a device (telesar.bilateral.device): SimulatedMaster is the arm interface in
the slave's world with the operator's elbow accelerometer; bad torques are refused."""

from __future__ import annotations

import numpy as np
import pytest

from telesar.arm import Arm, ArmReading
from telesar.bilateral.device import MasterDevice, SimulatedMaster
from telesar.bilateral.grasp import HandGrasp
from telesar.bilateral.scenarios import intention
from telesar.models.robots import robot
from telesar.sim import MujocoArm
from telesar.sim.robot import robot_plant
from telesar.teleop.master import master_calibration

ROBOT = robot("telesar")


@pytest.fixture(scope="module")
def slave() -> MujocoArm:
    return robot_plant(ROBOT, "ideal")


def _master(slave: MujocoArm, scenario: str = "free") -> SimulatedMaster:
    plan = intention(scenario, slave.dt)
    return SimulatedMaster(
        "ideal", 1.0 / slave.dt, plan, HandGrasp(), master_calibration(ROBOT, slave)
    )


def test_it_is_a_master_device_and_an_arm(slave):
    master = _master(slave)
    assert isinstance(master, MasterDevice) and isinstance(master, Arm)
    assert not isinstance(slave, MasterDevice)  # the slave has no operator's elbow
    assert master.side == ROBOT.side and master.dt == slave.dt
    reading = master.read()
    assert isinstance(reading, ArmReading) and reading.q.shape == (master.arm.dof,)
    # Its world is the slave's: at Fig. 4 the handle is where the slave's tool is.
    X_handle = master.arm.tool_pose(reading.q)
    np.testing.assert_allclose(X_handle, slave.arm.tool_pose(ROBOT.q0(slave)), atol=1e-12)


def test_a_period_steps_the_plant_and_the_operators_elbow(slave):
    """Gravity compensation with the operator holding the handle still: the period passes, the
    elbow reads about gravity (|f_S| ~ 9.81 m/s^2), new at the sensor's rate."""
    master = _master(slave)
    readings = []
    for k in range(25):
        # The operator's wrench this period: from the handle's state at its start.
        expected = master.operator.wrench(k, *master.handle_state())
        master.write(master.arm.gravity_torques(master.read().q))
        np.testing.assert_array_equal(master.wrench, expected)
        readings.append(master.elbow_accel())
    assert master.plant.time == pytest.approx(25 * master.dt)
    assert np.linalg.norm(readings[-1]) == pytest.approx(9.81, abs=0.2)
    changes = [k for k in range(1, 25) if not np.array_equal(readings[k], readings[k - 1])]
    assert changes == [9, 19]  # the sensor's samples at t = 10, 20 ms (100 Hz)


def test_bad_torques_are_refused_and_nothing_applied(slave):
    master = _master(slave)
    limits = master.plant.arm.torque_limits
    for tau, match in (
        (np.zeros(7), "shape"),
        (np.full(6, np.nan), "finite"),
        (np.where(np.arange(6) == 2, 1.5 * limits, 0.0), "torque limits"),
    ):
        with pytest.raises(ValueError, match=match):
            master.write(tau)
    assert master.plant.time == 0.0 and master.operator.tick == 0
    assert not master.plant.data.xfrc_applied.any()  # no grasp pushed either


def test_brake_holds_and_enable_releases(slave):
    master = _master(slave)
    master.brake()
    assert master.plant.brakes.all() and not master.plant.enabled
    assert master.plant.time == pytest.approx(master.dt)  # the period passed
    assert master.operator.tick == 1  # with the operator still holding
    master.enable()
    assert not master.plant.brakes.any() and master.plant.enabled
