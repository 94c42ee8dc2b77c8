"""The operator's scripted motions and CSV playback (telesar.teleop.operator)."""

from __future__ import annotations

import csv
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from telesar.teleop.operator import (
    DWELL,
    MOVE,
    RATE,
    SWIVEL,
    dwells,
    from_csv,
    minimum_jerk,
    operator_geometry,
    resample,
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


def _quat(R: np.ndarray) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, R.reshape(9))
    return quat


def _Rx(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _write(path, t, X, quats, swivel=None):
    """A recording: t (n,), hand position X (4, 4) (its translation), quats (n, 4)."""
    swivel = np.zeros(len(t)) if swivel is None else swivel
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", "x", "y", "z", "qw", "qx", "qy", "qz", "swivel"])
        for row in zip(t, quats, swivel, strict=True):
            w.writerow([row[0], *X[:3, 3], *row[1], row[2]])
    return path


def _fig4_hand() -> np.ndarray:
    from telesar.models import keyframe
    from telesar.teleop.operator import OPERATOR_XML

    return operator_geometry().hand.tool_pose(keyframe("fig4", OPERATOR_XML))


def test_csv_orientation_follows_the_rotation_whatever_the_quaternion_signs(tmp_path):
    # 5.7 deg about x over 0.5 s, every other row written as -q (as recorders do).
    X0, total = _fig4_hand(), np.radians(5.7)
    t = np.linspace(0.0, 0.5, 11)
    quats = [(-1) ** k * _quat(X0[:3, :3] @ _Rx(total * s / 0.5)) for k, s in enumerate(t)]
    path = _write(tmp_path / "signs.csv", t, X0, 3.0 * np.array(quats))  # any norm
    times, hand, _ = resample(path)
    exact = np.array([X0[:3, :3] @ _Rx(total * s / 0.5) for s in times])
    np.testing.assert_allclose(hand[:, :3, :3], exact, atol=1e-12)  # the geodesic, no flip
    played = from_csv(path)  # and the operator's arm follows it
    np.testing.assert_allclose(played.hand[:, :3, :3], exact, atol=1e-12)
    # q then -q: one orientation (linear interpolation gave NaN half-way).
    q = _quat(X0[:3, :3])
    _write(tmp_path / "opposite.csv", [0.0, 0.1, 0.2], X0, [q, -q, q])
    _, hand, _ = resample(tmp_path / "opposite.csv")
    np.testing.assert_allclose(hand[:, :3, :3], np.broadcast_to(X0[:3, :3], (40, 3, 3)), atol=1e-12)


@pytest.mark.parametrize(("unit", "scale"), [("s", 1.0), ("ms", 1e3), ("us", 1e6), ("ns", 1e9)])
def test_csv_time_unit_is_told_from_the_rows(tmp_path, unit, scale):
    X0 = _fig4_hand()
    t = np.arange(0.0, 0.5, 1e-3)  # 1 kHz for 0.5 s, the swivel ramping to 0.1 rad
    q = np.broadcast_to(_quat(X0[:3, :3]), (len(t), 4))
    _write(tmp_path / "rec.csv", t * scale, X0, q, swivel=0.2 * t)
    times, _, swivel = resample(tmp_path / "rec.csv")
    np.testing.assert_allclose(times, np.arange(0.0, 0.499, 1 / RATE), atol=1e-12)
    np.testing.assert_allclose(swivel, 0.2 * times, atol=1e-12)
    times, _, _ = resample(tmp_path / "rec.csv", time_unit=unit)
    assert times[-1] == pytest.approx(0.495)


def test_csv_refuses_what_it_cannot_play_back(tmp_path):
    X0 = _fig4_hand()
    q = _quat(X0[:3, :3])
    path = tmp_path / "rec.csv"
    _write(path, [0.0], X0, [q])
    with pytest.raises(ValueError, match="a recording needs at least 2 rows to play back, got 1"):
        from_csv(path)
    path.write_text("")
    with pytest.raises(ValueError, match=r"needs the columns \['t', 'x'.*, got \[\]"):
        from_csv(path)
    _write(path, [0.0, 1.0, 2.0], X0, [q, q, q])  # 1 s rows: seconds? a 2 ms take in ms?
    with pytest.raises(ValueError, match="cannot tell the unit of t .*pass time_unit="):
        from_csv(path)
    assert resample(path, time_unit="s")[0][-1] == pytest.approx(1.995)
    with pytest.raises(ValueError, match="time_unit must be 'auto' or one of"):
        from_csv(path, time_unit="min")
    # 5 Hz rows in s read as ms would move the hand at 250 m/s: refused.
    t = np.arange(600) * 0.2
    moving = np.repeat(X0[None], 600, axis=0)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", "x", "y", "z", "qw", "qx", "qy", "qz", "swivel"])
        for s, X in zip(t, moving, strict=True):
            w.writerow([s, X[0, 3] + 0.05 * np.sin(s), X[1, 3], X[2, 3], *q, 0.0])
    with pytest.raises(ValueError, match="the hand slower than 10 m/s"):
        resample(path)
    _write(path, [0.0, 0.1, 0.1], X0, [q, q, q])
    with pytest.raises(ValueError, match="t must increase, row 3 has 0.1 after 0.1"):
        from_csv(path)
    _write(path, [0.0, 0.1, 0.2], X0, [q, 0 * q, q])
    with pytest.raises(ValueError, match=r"row 2: quaternion \(qw, qx, qy, qz\) is zero"):
        from_csv(path)


def test_csv_in_microseconds_read_as_seconds_is_refused_not_allocated(tmp_path):
    # 10 s at 1 kHz stamped in us, told to be seconds: 1e7 s at 200 Hz would ask for 15 GiB.
    X0 = _fig4_hand()
    t = np.arange(0.0, 10.0, 1e-3) * 1e6
    _write(tmp_path / "us.csv", t, X0, np.broadcast_to(_quat(X0[:3, :3]), (len(t), 4)))
    code = (
        "from telesar.teleop.operator import resample\n"
        "try:\n"
        f"    resample({str(tmp_path / 'us.csv')!r}, time_unit='s')\n"
        "except ValueError as e:\n"
        "    print(e)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "lasts 9.999e+06 s; playback is limited to max_duration = 600 s" in done.stdout
    assert "(120000 operator samples at 200 Hz)" in done.stdout
    assert resample(tmp_path / "us.csv")[0][-1] == pytest.approx(9.995)  # told as us
