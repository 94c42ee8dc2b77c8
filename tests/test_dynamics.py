"""Inverse dynamics, gravity torques and the mass matrix: closed form and internal identities."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import telesar
from telesar.validate import random_state

from conftest import mj_model_of

CASES = ["telesar_arm", "random_0", "random_9", "random_20"]


def test_pendulum_closed_form():
    # Point-like bob m at distance l, armature Ia: tau = (m l^2 + Ic + Ia) qdd + m g l sin q.
    m, l, g, Ic, Ia = 2.0, 0.4, 9.81, 0.003, 0.02
    xml = f"""<mujoco><option gravity="0 0 {-g}"/><worldbody><body>
      <joint name="j" axis="0 1 0" armature="{Ia}"/>
      <inertial pos="0 0 {-l}" mass="{m}" diaginertia="{Ic} {Ic} {Ic}"/>
      <site name="tool" pos="0 0 {-l}"/></body></worldbody></mujoco>"""
    arm = telesar.ArmModel.from_mujoco(mujoco.MjModel.from_xml_string(xml))
    for q, qd, qdd in np.random.default_rng(1).normal(size=(20, 3)):
        # Rotation about +y moves the hanging bob towards -x: gravity torque +m g l sin q.
        expected = (m * l**2 + Ic + Ia) * qdd + m * g * l * np.sin(q)
        np.testing.assert_allclose(arm.inverse_dynamics([q], [qd], [qdd]), [expected], rtol=1e-13)
        np.testing.assert_allclose(arm.gravity_torques([q]), [m * g * l * np.sin(q)], atol=1e-14)
        np.testing.assert_allclose(arm.mass_matrix([q]), [[m * l**2 + Ic + Ia]], rtol=1e-14)
        # A horizontal push F on the bob: tau gains -J^T F = -(l cos q) F_x (sign: J_x = -l cos q).
        F = np.array([3.0, 0, 0, 0, 0, 0])
        tau_push = arm.inverse_dynamics([q], [qd], [qdd], F)[0]
        np.testing.assert_allclose(tau_push - expected, l * np.cos(q) * 3.0, atol=1e-12)


@pytest.mark.parametrize("case", CASES)
def test_rnea_is_mass_matrix_plus_bias(case):
    arm = telesar.ArmModel.from_mujoco(mj_model_of(case))
    rng = np.random.default_rng(2)
    for _ in range(100):
        q, qd, qdd, F_ext_WT = random_state(arm, rng)
        bias = arm.inverse_dynamics(q, qd, np.zeros(arm.dof))
        tau = arm.inverse_dynamics(q, qd, qdd, F_ext_WT)
        expected = arm.mass_matrix(q) @ qdd + bias - arm.jacobian(q).T @ F_ext_WT
        np.testing.assert_allclose(tau, expected, atol=1e-10 * max(1.0, np.abs(tau).max()))
        np.testing.assert_allclose(
            arm.inverse_dynamics(q, np.zeros(arm.dof), np.zeros(arm.dof)),
            arm.gravity_torques(q),
            atol=1e-12,
        )


@pytest.mark.parametrize("case", CASES)
def test_mass_matrix_is_symmetric_positive_definite(case):
    arm = telesar.ArmModel.from_mujoco(mj_model_of(case))
    rng = np.random.default_rng(8)
    for _ in range(100):
        M = arm.mass_matrix(random_state(arm, rng)[0])
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0.0


def test_kinetic_energy_rate_is_power():
    # d/dt (qd^T M qd / 2) = qd^T (tau - G) for the unforced arm with armature.
    arm = telesar.load_arm()
    rng = np.random.default_rng(9)
    h = 1e-6
    for _ in range(30):
        q, qd, qdd = random_state(arm, rng)[:3]

        def kinetic(t, q=q, qd=qd, qdd=qdd):
            qt, qdt = q + qd * t + 0.5 * qdd * t**2, qd + qdd * t
            return 0.5 * qdt @ arm.mass_matrix(qt) @ qdt

        rate = (kinetic(h) - kinetic(-h)) / (2 * h)
        power = qd @ (arm.inverse_dynamics(q, qd, qdd) - arm.gravity_torques(q))
        np.testing.assert_allclose(rate, power, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize(
    ("arg", "value", "culprit"),
    [("qd", 1e200, "qd"), ("qdd", 1e308, "qdd"), ("F_ext_WT", 1e308, "F_ext_WT")],
)
def test_overflow_raises_naming_the_input(arg, value, culprit):
    # Finite inputs so large that tau is not finite: a clear error, never a NaN torque.
    arm = telesar.ArmModel.from_mujoco(mj_model_of("telesar_arm"))
    args = {"q": np.full(7, 0.3), "qd": np.zeros(7), "qdd": np.zeros(7), "F_ext_WT": np.zeros(6)}
    args[arg] = np.full(args[arg].shape, value)
    if arg == "F_ext_WT":
        args["F_ext_WT"][3:] = -value  # force and torque that do not cancel
        args["F_ext_WT"][:3] = value
    message = f"^inverse_dynamics: the result overflowed .* every input is finite; {culprit} too"
    with pytest.raises(ValueError, match=message):
        arm.inverse_dynamics(**args)


def test_jacobian_dot_qdot_overflow_raises():
    arm = telesar.ArmModel.from_mujoco(mj_model_of("telesar_arm"))
    with pytest.raises(
        ValueError, match="^jacobian_dot_qdot: the result overflowed .* qd too large"
    ):
        arm.jacobian_dot_qdot(np.full(7, 0.3), np.full(7, 1e200))
    # Large but representable: finite, and still MuJoCo's answer scaled (quadratic in qd).
    qd = np.linspace(-1.0, 1.0, 7)
    np.testing.assert_allclose(
        arm.jacobian_dot_qdot(np.full(7, 0.3), 1e100 * qd),
        1e200 * arm.jacobian_dot_qdot(np.full(7, 0.3), qd),
        rtol=1e-12,
    )
