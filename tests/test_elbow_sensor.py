"""The elbow accelerometer and the swivel estimator against the true operator kinematics."""

from __future__ import annotations

import numpy as np
import pytest

import telesar
from telesar.teleop.elbow_sensor import GRAVITY, ElbowAccelerometer, SwivelEstimator
from telesar.teleop.operator import OPERATOR_XML, operator_geometry, scripted


def test_reading_is_gravity_plus_acceleration():
    motion = scripted("elbow")
    sensor = ElbowAccelerometer(motion, noise=0.0, bias=(0, 0, 0))
    still = sensor.true_specific_force(0.5)
    assert np.linalg.norm(still) == pytest.approx(GRAVITY, abs=1e-9)
    moving = [np.linalg.norm(sensor.true_specific_force(t)) for t in np.arange(1.5, 2.5, 0.01)]
    assert max(abs(np.array(moving) - GRAVITY)) > 0.05  # the arm's own acceleration shows
    noisy = ElbowAccelerometer(motion, noise=0.02, seed=3)
    samples = np.array([noisy.sample(t) for t in np.arange(0.0, 1.0, 0.01)])
    np.testing.assert_allclose(samples.mean(axis=0) - still, noisy.bias, atol=0.01)


def test_estimator_tracks_the_operators_swivel():
    motion = scripted("elbow")
    sensor = ElbowAccelerometer(motion, seed=0)
    estimator = SwivelEstimator(operator_geometry())
    errors = []
    for t, X, psi in zip(motion.t, motion.hand, motion.swivel, strict=True):
        errors.append(estimator.update(X, sensor.sample(t), motion.t[1]).psi - psi)
    assert np.degrees(np.sqrt(np.mean(np.square(errors)))) < 3.0
    assert np.degrees(np.abs(errors[-100:]).max()) < 1.0  # settled after the last swing


def _hand_with_wrist_below_shoulder():
    """A hand pose whose wrist centre is straight below the shoulder (elbow bent)."""
    g = operator_geometry()
    X = g.hand.tool_pose(telesar.keyframe("fig4", OPERATOR_XML))
    W = g.wrist_from_hand(X)
    X[:3, 3] += np.array([g.shoulder[0], g.shoulder[1], W[2] + 0.05]) - W
    return X


def test_unobservable_postures_hold_and_never_nan():
    g = operator_geometry()
    estimator = SwivelEstimator(g, psi0=0.2)
    up = np.array([0.0, 0.0, GRAVITY])
    vertical = estimator.update(_hand_with_wrist_below_shoulder(), up, 0.01)
    assert not vertical.observable and vertical.psi == pytest.approx(0.2)
    straight = g.hand.tool_pose(np.zeros(7))  # elbow straight
    assert not estimator.update(straight, up, 0.01).observable
    X = g.hand.tool_pose(telesar.keyframe("fig4", OPERATOR_XML))
    for bad in ([np.nan, 0, 9.8], [np.inf, 0, 0], [0, 0, 0]):
        estimate = estimator.update(X, bad, 0.01)
        assert not estimate.observable and np.isfinite(estimate.psi)
    hard = estimator.update(X, [0.0, 0.0, 3 * GRAVITY], 0.01)  # violent acceleration
    assert hard.weight == 0.0
    assert np.isfinite(estimator.update(np.full((4, 4), np.nan), up, 0.01).psi)
