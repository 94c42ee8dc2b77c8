"""The 6-DOF master arm (telesar.teleop.master)."""

from __future__ import annotations

import numpy as np
import pytest

import telesar
from telesar.teleop.master import MasterArm
from telesar.teleop.operator import operator_geometry, scripted


def test_reading_is_the_hand_pose_within_encoder_resolution():
    master = MasterArm(seed=1)
    motion = scripted("fig7")
    g = operator_geometry()
    errors = []
    for k in range(0, len(motion.t), 40):
        X_op = g.hand.tool_pose(motion.q[k])
        X_slave = master.sample(motion.t[k], X_op)
        expected = master.calibration @ X_op
        errors.append(np.abs(X_slave[:3, 3] - expected[:3, 3]).max())
    # 2^17 counts/rev over ~0.6 m of arm: about 0.03 mm per count.
    assert 0 < max(errors) < 2e-4
    shoulder = telesar.load_arm().link_poses(np.zeros(7))[0, :3, 3]
    np.testing.assert_allclose(master.calibration[:3, 3], shoulder)


def test_sampling_rate_holds_and_scale():
    g = operator_geometry()
    X = g.hand.tool_pose(telesar.keyframe("fig4"))
    master = MasterArm(rate=100.0, noise_counts=0.0, scale=2.0, calibration=np.eye(4))
    first = master.sample(0.0, X)
    moved = X.copy()
    moved[0, 3] += 0.01
    assert master.sample(0.005, moved) is first  # held until the next sample
    np.testing.assert_allclose(master.sample(0.01, moved)[:3, 3], 2 * moved[:3, 3], atol=1e-4)


def test_bad_master_arguments():
    with pytest.raises(ValueError, match="must be > 0"):
        MasterArm(rate=0.0)
    with pytest.raises(ValueError, match="calibration"):
        MasterArm(calibration=np.full((4, 4), np.nan))
    X = np.eye(4)
    X[:3, 3] = [3.0, 0, 0]
    with pytest.raises(ValueError, match="cannot reach"):
        MasterArm().sample(0.0, X)
