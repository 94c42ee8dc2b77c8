"""Swivel angle geometry and the inverse kinematics that sets it (telesar.teleop.swivel)."""

from __future__ import annotations

import numpy as np
import pytest

import telesar
from telesar.teleop.operator import OPERATOR_XML
from telesar.teleop.swivel import ArmGeometry, elbow_on_circle, solve_ik, swivel_angle


@pytest.fixture(scope="module", params=["slave", "operator"])
def geometry(request):
    return ArmGeometry.from_mjcf(telesar.ARM_XML if request.param == "slave" else OPERATOR_XML)


def test_swivel_zero_with_the_elbow_below_and_signed():
    S, W = np.zeros(3), np.array([0.26, 0.0, -0.30])
    assert swivel_angle(S, np.array([0, 0, -0.30]), W)[0] == pytest.approx(0.0, abs=1e-15)
    # Elbow towards +y (towards the body of a right arm): positive.
    inward = swivel_angle(S, np.array([0.0, 0.1, -0.28]), W)[0]
    outward = swivel_angle(S, np.array([0.0, -0.1, -0.28]), W)[0]
    assert inward > 0 > outward and inward == pytest.approx(-outward)
    psi, observability = swivel_angle(S, np.array([0.1, 0, -0.2]), np.array([0, 0, -0.4]))
    assert psi == 0.0 and observability < 1e-9  # shoulder-wrist axis vertical


def test_elbow_circle_matches_the_definition(geometry):
    q = telesar.keyframe("fig4")
    S, _, W = geometry.points(q)
    for psi in np.linspace(-1.0, 1.0, 9):
        E = elbow_on_circle(S, W, psi, geometry.upper_arm_length, geometry.forearm_length)
        assert swivel_angle(S, E, W)[0] == pytest.approx(psi, abs=1e-12)
        assert np.linalg.norm(E - S) == pytest.approx(geometry.upper_arm_length, abs=1e-12)
        assert np.linalg.norm(W - E) == pytest.approx(geometry.forearm_length, abs=1e-12)


def test_gradient_matches_finite_differences(geometry):
    rng = np.random.default_rng(0)
    for _ in range(10):
        q = telesar.keyframe("fig4") + rng.normal(0, 0.3, 7)
        h = 1e-6
        fd = [
            (geometry.swivel(q + h * e) - geometry.swivel(q - h * e)) / (2 * h) for e in np.eye(7)
        ]
        np.testing.assert_allclose(geometry.swivel_gradient(q), fd, atol=1e-7)


def test_ik_reaches_pose_and_swivel(geometry):
    q0 = telesar.keyframe("fig4")
    X = geometry.hand.tool_pose(q0)
    X[:3, 3] += [0.03, -0.02, 0.04]
    for psi in (-0.5, -0.2, 0.0, 0.3):
        q, ok = solve_ik(geometry, X, psi, q0)
        assert ok
        np.testing.assert_allclose(geometry.hand.tool_pose(q), X, atol=1e-9)
        assert geometry.swivel(q) == pytest.approx(psi, abs=1e-9)
        np.testing.assert_allclose(geometry.wrist_from_hand(X), geometry.points(q)[2], atol=1e-9)
    far = X.copy()
    far[:3, 3] += [2.0, 0, 0]
    assert not solve_ik(geometry, far, 0.0, q0)[1]
