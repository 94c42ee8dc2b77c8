"""The operator's scripted motions and CSV playback (telesar.teleop.operator)."""

from __future__ import annotations

import csv

import mujoco
import numpy as np
import pytest

from telesar.teleop.operator import (
    DWELL,
    MOVE,
    SWIVEL,
    dwells,
    from_csv,
    minimum_jerk,
    operator_geometry,
    scripted,
)


def test_minimum_jerk_profile():
    s = np.linspace(0, 1, 101)
    y = minimum_jerk(s)
    assert y[0] == 0 and y[-1] == 1 and np.all(np.diff(y) >= 0)
    assert np.gradient(y, s)[0] == pytest.approx(0, abs=1e-3)  # starts and ends at rest
    assert minimum_jerk(np.array(2.0)) == 1.0


def test_fig7_moves_along_x_with_dwells():
    motion = scripted("fig7")
    g = operator_geometry()
    hands = np.array([g.hand.tool_pose(q) for q in motion.q[::10]])
    np.testing.assert_allclose(hands, motion.hand[::10], atol=1e-9)
    x = motion.hand[:, 0, 3] - motion.hand[0, 0, 3]
    assert x.max() == pytest.approx(MOVE) and x.min() == pytest.approx(-MOVE)
    np.testing.assert_allclose(motion.hand[:, 1:3, 3], motion.hand[:1, 1:3, 3].repeat(len(x), 0))
    for start, end in dwells("fig7"):
        still = (motion.t >= start) & (motion.t < end)
        assert np.ptp(x[still]) < 1e-12
        assert end - start == DWELL


def test_elbow_swings_while_the_hand_stays():
    motion = scripted("elbow")
    g = operator_geometry()
    assert np.min(motion.swivel) == pytest.approx(-SWIVEL)
    for q, X, psi in zip(motion.q[::20], motion.hand[::20], motion.swivel[::20], strict=True):
        np.testing.assert_allclose(g.hand.tool_pose(q), X, atol=1e-9)
        assert g.swivel(q) == pytest.approx(psi, abs=1e-9)
    assert np.ptp(motion.hand[:, :3, 3], axis=0).max() == 0.0


def test_scripted_motions_respect_human_joint_limits():
    g = operator_geometry()
    for scenario in ("fig7", "elbow", "wave"):
        q = scripted(scenario).q
        assert np.all(q >= g.hand.lower_limits - 1e-9) and np.all(q <= g.hand.upper_limits + 1e-9)
    with pytest.raises(ValueError, match="unknown scenario"):
        scripted("juggle")


def test_csv_playback_round_trip(tmp_path):
    motion = scripted("elbow")
    path = tmp_path / "recorded.csv"
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", "x", "y", "z", "qw", "qx", "qy", "qz", "swivel"])
        for t, X, psi in zip(motion.t[::5], motion.hand[::5], motion.swivel[::5], strict=True):
            quat = np.zeros(4)
            mujoco.mju_mat2Quat(quat, X[:3, :3].reshape(9))
            w.writerow([t, *X[:3, 3], *quat, psi])
    played = from_csv(path)
    n = len(played.t)
    np.testing.assert_allclose(played.hand[:, :3, :3], motion.hand[:n, :3, :3], atol=1e-9)
    np.testing.assert_allclose(played.swivel, motion.swivel[:n], atol=2e-3)  # linear resampling
    path.write_text("t,x\n0,1\n")
    with pytest.raises(ValueError, match="needs the columns"):
        from_csv(path)
