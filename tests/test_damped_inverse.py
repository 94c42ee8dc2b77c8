"""The damped inverse behind every tick: its exact threshold decision and its sigma_min."""

from __future__ import annotations

import numpy as np
import pytest

import telesar

YAW = 2  # shoulder_yaw, the PD joint: J loses its column


def _sigma_min(arm, q) -> float:
    """Smallest singular value of the task Jacobian (J without the PD joint), by numpy's SVD."""
    J = np.delete(arm.jacobian(q), YAW, axis=1)
    return float(np.linalg.svd(J, compute_uv=False).min())


def _step(ctrl, arm, q):
    ctrl.step(q, np.zeros(7), np.zeros(6), arm.tool_pose(q))
    return ctrl.last


def _expected_damping(ctrl, sigma: float) -> float:
    ratio = sigma / ctrl.singular_threshold
    return np.sqrt(max(1.0 - ratio**2, 0.0)) * ctrl.max_damping


def test_damping_follows_the_exact_smallest_singular_value():
    arm = telesar.load_arm()
    ctrl = telesar.ImpedanceController(arm)
    rng = np.random.default_rng(3)
    lo, hi = np.maximum(arm.lower_limits, -np.pi), np.minimum(arm.upper_limits, np.pi)
    damped = 0
    for _ in range(400):
        q = rng.uniform(lo, hi)
        sigma = _sigma_min(arm, q)
        step = _step(ctrl, arm, q)
        assert step.damping == pytest.approx(_expected_damping(ctrl, sigma), abs=1e-9)
        if sigma < ctrl.singular_threshold:
            damped += 1
            assert step.sigma_min == pytest.approx(sigma, abs=1e-9)  # exact where damped
        else:
            assert step.damping == 0.0
            assert step.sigma_min >= sigma - 1e-12  # the estimate bounds it from above
    assert 20 < damped < 380  # both regions were visited


def test_threshold_decision_is_exact_on_both_sides():
    arm = telesar.load_arm()
    ctrl = telesar.ImpedanceController(arm)
    t = ctrl.singular_threshold
    # Bisect the elbow angle (straight arm: singular) for sigma_min just above / below t.
    q = telesar.keyframe("fig4").copy()
    lo, hi = 0.0, q[3]
    for _ in range(60):
        q[3] = 0.5 * (lo + hi)
        lo, hi = (lo, q[3]) if _sigma_min(arm, q) > t else (q[3], hi)
    for elbow, damped in ((hi + 1e-6, False), (lo - 1e-6, True)):
        q[3] = elbow
        assert (_sigma_min(arm, q) < t) == damped
        assert (_step(ctrl, arm, q).damping > 0) == damped


def test_sigma_min_estimate_converges_along_a_smooth_motion():
    arm = telesar.load_arm()
    ctrl = telesar.ImpedanceController(arm)
    q = telesar.keyframe("fig4").copy()
    errors = []
    for k in range(300):
        q[0] = 0.2 * np.sin(2 * np.pi * k / 300)  # 1 ms ticks of a 0.3 s motion
        q[5] = 0.3 * np.sin(2 * np.pi * k / 150)
        step = _step(ctrl, arm, q)
        errors.append(abs(step.sigma_min - _sigma_min(arm, q)) / _sigma_min(arm, q))
    assert max(errors[50:]) < 1e-4


def test_sigma_min_estimate_is_exact_at_rest():
    # At rest the estimate converges tick after tick (its entries that go to 0 are flushed
    # before they turn subnormal, which once made a tick at rest 1.5x slower).
    arm = telesar.load_arm()
    ctrl = telesar.ImpedanceController(arm)
    q = telesar.keyframe("fig4")
    for _ in range(5000):
        step = _step(ctrl, arm, q)
    assert step.sigma_min == pytest.approx(_sigma_min(arm, q), rel=1e-12)
