"""The bilateral session's operator (telesar.bilateral.operator): its hand at the handle, its
elbow accelerometer against MuJoCo's own site acceleration, its grasp on the handle."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from telesar.bilateral.grasp import HandGrasp
from telesar.bilateral.operator import ACCELEROMETER, SimulatedOperator
from telesar.bilateral.scenarios import Intention
from telesar.models import keyframe
from telesar.teleop.operator import OPERATOR_XML, operator_geometry

DT = 1e-3  # [s] the control period
# The master frame in the slave's world: the bundled robot's (its shoulder).
CALIBRATION = np.array([[1, 0, 0, 0], [0, 1, 0, -0.2], [0, 0, 1, 1.4], [0, 0, 0, 1.0]])
Q0 = keyframe("fig4", OPERATOR_XML)  # (7,) [rad]


def _plan(swivel: np.ndarray) -> Intention:
    """The hand meaning to stay where it starts, the elbow at ``swivel`` (n,) [rad]."""
    t = np.arange(len(swivel)) * DT
    return Intention(t, np.zeros_like(t), np.zeros_like(t), swivel, {}, t[-1] + DT)


class _Mujoco:
    """The operator's arm in MuJoCo: its hand pose and the accelerometer an ``elbow_sensor``
    site would read, R^T (a - g), from MuJoCo's own kinematics and acceleration."""

    def __init__(self) -> None:
        self.m = mujoco.MjModel.from_xml_path(str(OPERATOR_XML))
        self.d = mujoco.MjData(self.m)
        self.sensor, self.hand = self.m.site("elbow_sensor").id, self.m.site("tool").id

    def hand_pose(self, q: np.ndarray) -> np.ndarray:
        self.d.qpos[:] = q
        mujoco.mj_kinematics(self.m, self.d)
        X = np.eye(4)
        X[:3, :3], X[:3, 3] = self.d.site_xmat[self.hand].reshape(3, 3), self.d.site_xpos[self.hand]
        return X

    def specific_force(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        self.d.qpos[:], self.d.qvel[:] = q, qd
        mujoco.mj_forward(self.m, self.d)
        self.d.qacc[:] = qdd
        mujoco.mj_rnePostConstraint(self.m, self.d)  # cacc from qacc, the world at -g
        acc = np.zeros(6)
        mujoco.mj_objectAcceleration(self.m, self.d, mujoco.mjtObj.mjOBJ_SITE, self.sensor, acc, 1)
        return acc[3:]  # linear, in the site's frame


def _operator(swivel, **sensor) -> SimulatedOperator:
    X0 = CALIBRATION @ _Mujoco().hand_pose(Q0)
    return SimulatedOperator(_plan(swivel), HandGrasp(), X0, CALIBRATION, DT, **sensor)


def test_held_still_it_reads_gravity_with_its_bias_and_noise():
    """A static posture (swivel -20 deg): f_S = -R^T g + bias + noise, new every sensor
    period (10 ticks at 100 Hz), held between."""
    n, psi = 3000, np.radians(-20.0)
    op = _operator(np.full(n, psi))
    X_handle = op.X0.copy()
    readings = np.array([op.observe(k, X_handle).copy() for k in range(n)])
    mj = _Mujoco()
    expected = mj.specific_force(op.q, np.zeros(7), np.zeros(7))  # -R^T g
    np.testing.assert_allclose(expected, mj.d.site_xmat[mj.sensor].reshape(3, 3).T @ [0, 0, 9.81])
    assert operator_geometry().swivel(op.q) == pytest.approx(psi, abs=1e-9)
    changes = np.flatnonzero(np.any(np.diff(readings, axis=0) != 0, axis=1)) + 1
    np.testing.assert_array_equal(changes, np.arange(10, n, 10))
    samples = readings[::10] - np.asarray(ACCELEROMETER["bias"]) - expected
    sigma = ACCELEROMETER["noise"]
    assert np.abs(samples.mean(axis=0)).max() < 4 * sigma / np.sqrt(len(samples))
    np.testing.assert_allclose(samples.std(axis=0), sigma, rtol=0.25)


def test_moving_its_accelerometer_is_mujocos_one_tick_late():
    """The arm on a closed-form joint motion q(t) (the hand pose from MuJoCo's kinematics, the
    swivel the geometry's): the operator's IK finds q(t) with the hand at the handle to 1e-9,
    and without noise or bias its reading at t_k is MuJoCo's R^T (a - g) at t_{k-1} (the
    backward second difference is the central one there)."""
    amplitude = np.array([0.15, 0.1, 0.2, 0.25, 0.1, 0.1, 0.1])  # [rad]
    w = 2 * np.pi * np.array([0.7, 1.1, 0.9, 1.3, 0.5, 0.8, 1.0])  # [rad/s]
    phase = np.linspace(0.0, 2.0, 7)

    def q_at(t: float, order: int = 0) -> np.ndarray:
        return Q0 * (order == 0) + amplitude * w**order * np.sin(w * t + phase + order * np.pi / 2)

    n, mj, geometry = 1500, _Mujoco(), operator_geometry()
    t = np.arange(n) * DT
    swivel = np.array([geometry.swivel(q_at(tk)) for tk in t])
    op = _operator(swivel, noise=0.0, bias=(0.0, 0.0, 0.0))
    op.q = q_at(0.0)  # the IK's warm start on the motion's branch
    worst_pose, worst_q, worst_f = 0.0, 0.0, 0.0
    for k in range(n):
        X_hand = mj.hand_pose(q_at(t[k]))
        f_S = op.observe(k, CALIBRATION @ X_hand)
        worst_pose = max(worst_pose, np.abs(geometry.hand.tool_pose(op.q) - X_hand).max())
        worst_q = max(worst_q, np.abs(op.q - q_at(t[k])).max())
        if k >= 2 and k % 10 == 0:
            expected = mj.specific_force(*(q_at(t[k - 1], order) for order in range(3)))
            worst_f = max(worst_f, np.abs(f_S - expected).max())
    assert worst_pose < 1e-9  # [m], rotation entries
    assert worst_q < 1e-8  # [rad]
    assert worst_f < 1e-4  # [m/s^2] (O(dt^2): 5e-6), beside the sensor's 0.02 of noise


def test_it_pulls_the_handle_to_its_intention_and_carries_the_hand():
    op = _operator(np.zeros(10))
    X_h = op.X0.copy()
    X_h[:3, 3] += [0.01, -0.02, 0.005]
    V_h = np.array([0.1, 0.0, -0.2, 0.0, 0.0, 0.0])
    grasp = HandGrasp()
    weight = np.array([0.0, 0.0, grasp.hand_mass * 9.81])  # [N] up: the operator carries it
    expected = -grasp.K * np.array([0.01, -0.02, 0.005]) - grasp.B * V_h[:3] + weight
    np.testing.assert_allclose(op.wrench(3, X_h, V_h)[:3], expected, rtol=1e-12)
    np.testing.assert_allclose(op.wrench(3, X_h, V_h)[3:], 0.0, atol=1e-12)


def test_it_refuses_what_it_cannot_do():
    op = _operator(np.zeros(10))
    with pytest.raises(ValueError, match="in order"):
        op.observe(1, op.X0)
    far = op.X0.copy()
    far[0, 3] += 2.0  # [m] beyond the arm's reach
    with pytest.raises(RuntimeError, match="cannot hold the handle"):
        op.observe(0, far)
    with pytest.raises(ValueError, match="X0"):
        SimulatedOperator(_plan(np.zeros(3)), HandGrasp(), np.eye(3), CALIBRATION, DT)
    with pytest.raises(ValueError, match="rate"):
        _operator(np.zeros(3), rate=0.0)
    with pytest.raises(ValueError, match="noise"):
        _operator(np.zeros(3), noise=-1.0)
    with pytest.raises(ValueError, match="bias"):
        _operator(np.zeros(3), bias=(0.0, np.nan, 0.0))
