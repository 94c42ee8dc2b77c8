"""Forward kinematics, Jacobian and Jdot qd against finite differences, MuJoCo and closed form."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import telesar
from telesar.validate import random_state

from conftest import mj_model_of, rotation_vector

FD_CASES = ["telesar_arm", "random_2", "random_13", "random_21"]


@pytest.mark.parametrize("case", FD_CASES)
def test_jacobian_is_the_derivative_of_the_tool_pose(case):
    arm = telesar.ArmModel.from_mujoco(mj_model_of(case))
    rng = np.random.default_rng(3)
    h = 1e-6
    for _ in range(50):
        q = random_state(arm, rng)[0]
        J = arm.jacobian(q)
        for i in range(arm.dof):
            dq = np.zeros(arm.dof)
            dq[i] = h
            T_plus, T_minus = arm.tool_pose(q + dq), arm.tool_pose(q - dq)
            v = (T_plus[:3, 3] - T_minus[:3, 3]) / (2 * h)
            w = rotation_vector(T_plus[:3, :3] @ T_minus[:3, :3].T) / (2 * h)
            np.testing.assert_allclose(J[:3, i], v, atol=1e-8)
            np.testing.assert_allclose(J[3:, i], w, atol=1e-8)


@pytest.mark.parametrize("case", FD_CASES)
def test_jacobian_dot_qdot_is_the_derivative_of_the_jacobian(case):
    arm = telesar.ArmModel.from_mujoco(mj_model_of(case))
    rng = np.random.default_rng(4)
    h = 1e-5
    for _ in range(100):
        q, qd = random_state(arm, rng)[:2]
        fd = (arm.jacobian(q + h * qd) - arm.jacobian(q - h * qd)) / (2 * h) @ qd
        ours = arm.jacobian_dot_qdot(q, qd)
        assert np.max(np.abs(ours - fd)) <= 1e-8 * max(1.0, np.max(np.abs(fd)))


def test_tool_acceleration_is_j_qdd_plus_jdot_qd():
    # Along q(t) = q0 + qd0 t + qdd0 t^2 / 2, d/dt (J qd) at t = 0 = J qdd0 + Jdot qd0.
    arm = telesar.load_arm()
    rng = np.random.default_rng(5)
    h = 1e-5
    for _ in range(50):
        q0, qd0, qdd0 = random_state(arm, rng)[:3]

        def twist(t, q0=q0, qd0=qd0, qdd0=qdd0):
            return arm.jacobian(q0 + qd0 * t + 0.5 * qdd0 * t**2) @ (qd0 + qdd0 * t)

        fd = (twist(h) - twist(-h)) / (2 * h)
        expected = arm.jacobian(q0) @ qdd0 + arm.jacobian_dot_qdot(q0, qd0)
        np.testing.assert_allclose(expected, fd, atol=1e-7 * max(1.0, np.abs(fd).max()))


def test_link_poses_match_mujoco_bodies(model_case):
    name, model = model_case
    arm = telesar.ArmModel.from_mujoco(model)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(6)
    # The frame of link i is MuJoCo's frame of the body of joint i once all its joints moved.
    last_joint_of_body = {int(model.jnt_bodyid[j]): j for j in range(model.njnt)}
    for _ in range(100):
        q = random_state(arm, rng)[0]
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        poses = arm.link_poses(q)
        assert poses.shape == (arm.dof, 4, 4)
        for body, j in last_joint_of_body.items():
            np.testing.assert_allclose(poses[j][:3, 3], data.xpos[body], atol=1e-12)
            np.testing.assert_allclose(poses[j][:3, :3], data.xmat[body].reshape(3, 3), atol=1e-12)
        X_WT = poses[arm.tool_link] @ arm.X_BT
        np.testing.assert_allclose(arm.tool_pose(q), X_WT, atol=1e-14)


def test_planar_two_link_closed_form():
    # Planar 2R arm in the x-z plane: p = (l1 s1 + l2 s12, -(l1 c1 + l2 c12)) from the shoulder.
    l1, l2 = 0.3, 0.26  # [m]
    xml = f"""<mujoco><worldbody><body><joint name="a" axis="0 1 0"/>
      <geom size="0.01" mass="1"/>
      <body pos="0 0 {-l1}"><joint name="b" axis="0 1 0"/><geom size="0.01" mass="1"/>
      <site name="tool" pos="0 0 {-l2}"/></body></body></worldbody></mujoco>"""
    arm = telesar.ArmModel.from_mujoco(mujoco.MjModel.from_xml_string(xml))
    for q1, q2 in np.random.default_rng(0).uniform(-np.pi, np.pi, (20, 2)):
        p = arm.tool_pose([q1, q2])[:3, 3]
        expected = [
            -(l1 * np.sin(q1) + l2 * np.sin(q1 + q2)),
            0.0,
            -(l1 * np.cos(q1) + l2 * np.cos(q1 + q2)),
        ]
        np.testing.assert_allclose(p, expected, atol=1e-15)
        J = arm.jacobian([q1, q2])
        np.testing.assert_allclose(J[4], [1.0, 1.0], atol=1e-15)
        np.testing.assert_allclose(
            J[0], [-(l1 * np.cos(q1) + l2 * np.cos(q1 + q2)), -l2 * np.cos(q1 + q2)], atol=1e-15
        )
