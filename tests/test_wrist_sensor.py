"""External-wrench estimation from MuJoCo's simulated wrist force/torque sensor."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import telesar
from telesar.wrist_sensor import sensor_slices, wrist_sensor_from_mujoco


def test_bundled_sensor_model():
    sensor = telesar.load_wrist_sensor()
    assert sensor.hand_mass == pytest.approx(0.45)
    np.testing.assert_allclose(sensor.hand_com_S, [0, 0, -0.04])
    np.testing.assert_allclose(sensor.X_BS[:3, 3], [0, 0, -0.03])


def test_estimate_matches_the_applied_wrench_in_motion():
    # Random motion under random torques and a random wrench pushed on the tool:
    # the sensor reading, compensated with the true qacc, gives back that wrench.
    model = mujoco.MjModel.from_xml_path(str(telesar.ARM_XML))
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    data = mujoco.MjData(model)
    arm, sensor = telesar.load_arm(), wrist_sensor_from_mujoco(model)
    force, torque = sensor_slices(model)
    hand, tool = model.body("hand").id, model.site("tool").id
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(500):
        data.qpos[:] = rng.uniform(arm.lower_limits, arm.upper_limits)
        data.qvel[:] = rng.normal(0, 2.0, 7)
        data.ctrl[:] = rng.uniform(-1, 1, 7) * arm.torque_limits
        f_true = np.concatenate([rng.normal(0, 20, 3), rng.normal(0, 1, 3)])  # at the tool
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        # xfrc_applied acts at the hand's com: move the torque there.
        r = data.site_xpos[tool] - data.xipos[hand]
        data.xfrc_applied[hand] = np.concatenate([f_true[:3], f_true[3:] + np.cross(r, f_true[:3])])
        mujoco.mj_forward(model, data)
        reading = np.concatenate([data.sensordata[force], data.sensordata[torque]])
        estimate = sensor.external_wrench(arm, data.qpos, data.qvel, data.qacc, reading)
        worst = max(worst, np.abs(estimate - f_true).max() / np.abs(f_true).max())
    assert worst < 1e-9, worst


def test_uncompensated_reading_is_wrong():
    # Without the hand's weight removed the estimate would be off by m g: the test can see it.
    model = mujoco.MjModel.from_xml_path(str(telesar.ARM_XML))
    data = mujoco.MjData(model)
    arm, sensor = telesar.load_arm(), telesar.load_wrist_sensor()
    data.qpos[:] = telesar.keyframe("fig4")
    data.ctrl[:] = arm.gravity_torques(data.qpos)  # held still
    mujoco.mj_forward(model, data)
    assert np.abs(data.qacc).max() < 1e-9
    force, torque = sensor_slices(model)
    reading = np.concatenate([data.sensordata[force], data.sensordata[torque]])
    assert np.linalg.norm(reading[:3]) > 4.0  # 0.45 kg hand
    z = np.zeros(7)
    np.testing.assert_allclose(sensor.external_wrench(arm, data.qpos, z, z, reading), 0, atol=1e-9)


def test_bad_sensor_models_rejected():
    model = mujoco.MjModel.from_xml_path(str(telesar.ARM_XML))
    with pytest.raises(ValueError, match="unknown site 'nope'"):
        wrist_sensor_from_mujoco(model, "nope")
    with pytest.raises(ValueError, match="tool site 'elbow' is not beyond"):
        wrist_sensor_from_mujoco(model, "ft_sensor", tool_site="elbow")
    with pytest.raises(ValueError, match="have joints"):
        wrist_sensor_from_mujoco(model, "wrist")
    with pytest.raises(ValueError, match="no force or torque sensor"):
        sensor_slices(model, "tool")
    sensor = telesar.WristSensor()
    sensor.hand_mass = -1.0
    with pytest.raises(ValueError, match="hand_mass"):
        telesar.ImpedanceController(telesar.load_arm(), wrist_sensor=sensor)
