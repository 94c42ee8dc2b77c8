"""Master-slave experiments end to end: `telesar reproduce`, the numbers that must hold."""

from __future__ import annotations

import json

import numpy as np
import pytest
from cpp_programs import program

from telesar import _core
from telesar.render import render_strip
from telesar.teleop import session
from telesar.teleop.operator import scripted


@pytest.fixture(scope="module")
def reproduced(reproduce_out):
    out = reproduce_out
    fig7 = json.loads((out / "fig7_metrics.json").read_text())["runs"]
    elbow = json.loads((out / "elbow_metrics.json").read_text())["runs"]
    return out, fig7, elbow


def _run(runs, profile, variant):
    return next(r for r in runs if r["profile"] == profile and r["variant"] == variant)


@pytest.mark.slow
def test_everything_is_written(reproduced):
    out, fig7, elbow = reproduced
    for name in ("fig5.png", "fig7.png", "elbow.png", "summary.md", "fig5_metrics.json"):
        assert (out / name).stat().st_size > 1000, name
    assert len(fig7) == len(elbow) == 6
    for run in fig7:
        assert {"profile", "strategy", "max_error_m", "steady_state_error_m", "rms_error_m"} <= set(
            run
        )
        assert (out / f"fig7_{run['profile']}_{run['variant']}.csv").exists()
    for run in elbow:
        assert {
            "profile",
            "strategy",
            "mapping",
            "hand_position_drift_m",
            "hand_orientation_drift_rad",
            "swivel_amplitude_rad",
            "swivel_tracking_rms_rad",
        } <= set(run)
    summary = (out / "summary.md").read_text()
    assert (
        "| paper (real arm) | - | shoulder yaw PD | elbow sensor 1:1 | none | 7 | 3 | - |"
        in summary
    )
    assert "strip_elbow.png" in summary or "rendering unavailable" in summary


@pytest.mark.slow
def test_fig7_tracking_beats_half_the_papers_error(reproduced):
    _, fig7, _ = reproduced
    ours = _run(fig7, "realistic", "ours")
    assert ours["strategy"] == "shoulder_yaw_pd" and ours["compensation"] == "momentum_observer"
    assert ours["max_error_m"] <= 0.0035
    assert ours["steady_state_error_m"] <= 0.0015
    assert _run(fig7, "ideal", "ours")["max_error_m"] <= 0.0035
    # Without compensation the friction error is of the paper's size.
    paper = _run(fig7, "realistic", "paper")
    assert paper["max_error_m"] > 2 * ours["max_error_m"]


@pytest.mark.slow
@pytest.mark.parametrize("profile", ["ideal", "realistic"])
def test_slave_follows_the_operators_elbow(reproduced, profile):
    _, _, elbow = reproduced
    ours = _run(elbow, profile, "ours")
    assert ours["mapping"] == "swivel"
    assert ours["swivel_tracking_rms_rad"] <= np.radians(3.0)
    assert ours["hand_position_drift_m"] <= 0.002
    assert ours["swivel_amplitude_rad"] == pytest.approx(np.radians(30.0), abs=1e-6)
    # The pseudo-inverse keeps the slave's swivel still: its error is the operator's whole motion.
    pinv = _run(elbow, profile, "pseudo_inverse")
    assert pinv["swivel_tracking_rms_rad"] > 0.6 * pinv["swivel_amplitude_rad"]
    assert pinv["hand_position_drift_m"] <= 0.002


def test_engagement_has_no_torque_jump(monkeypatch):
    """The blend keeps the torque within the supervisor's rate limit without it acting; a jump
    straight to the master's pose would need the limit (which then holds it to 1 N m a tick)."""
    motion = scripted("fig7")
    log, loop = session.run(motion, "ideal", observer_gain=50.0, duration=1.2)
    smooth = np.abs(np.diff(np.array(log.tau), axis=0)).max()
    assert smooth < 0.5  # [N m] per 1 ms tick
    assert loop.safety["rate_limited_ticks"] == 0 and loop.safety["state"] == "running"
    monkeypatch.setattr(session, "ENGAGE_TIME", 1e-3)  # jump straight to the master's pose
    log, loop = session.run(motion, "ideal", observer_gain=50.0, duration=0.2)
    assert loop.safety["rate_limited_ticks"] > 10
    step = loop.supervisor.limits.torque_rate_max * 1e-3
    assert np.abs(np.diff(np.array(log.tau), axis=0)).max() == pytest.approx(step)


def test_render_skips_cleanly_without_opengl(tmp_path, monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "no-such-backend")
    reason = render_strip(np.zeros((1, 7)), ["x"], tmp_path / "strip.png")
    assert reason is not None and "rendering unavailable" in reason
    assert not (tmp_path / "strip.png").exists()


def test_bad_teleop_arguments():
    from telesar.experiments.teleop import run_experiment, run_fig7

    motion = scripted("fig7")
    with pytest.raises(ValueError, match="unknown mapping 'telepathy'"):
        session.run(motion, mapping="telepathy")
    with pytest.raises(ValueError, match="unknown strategy"):
        session.run(motion, strategy="jacobian_transpose")
    with pytest.raises(ValueError, match="unknown profile"):
        session.run(motion, profile="lunar")
    with pytest.raises(ValueError, match="unknown variant"):
        run_fig7("best", "ideal")
    with pytest.raises(ValueError, match="unknown experiment"):
        run_experiment("fig9", "/tmp", ["ideal"])


def test_tracking_filter_is_the_second_order_recurrence():
    scalar = session.TrackingFilter(0.5, 10.0, 1e-3)
    vector = session.TrackingFilter([0.0, 1.0, 2.0], 15.0, 1e-3)
    assert scalar.value.shape == () and vector.rate.shape == (3,)
    value, rate, w = 0.5, 0.0, 2 * np.pi * 10.0
    for _ in range(200):
        scalar.update(1.0)
        acceleration = w**2 * (1.0 - value) - 2 * w * rate
        rate += acceleration * 1e-3
        value += rate * 1e-3
    assert float(scalar.value) == pytest.approx(value, abs=1e-12)
    assert float(scalar.acceleration) == pytest.approx(acceleration, abs=1e-9)
    with pytest.raises(ValueError, match="hz > 0"):
        session.TrackingFilter(0.0, 0.0, 1e-3)


def test_blend_ends_at_both_poses():
    from telesar._core import minimum_jerk

    X_a = np.eye(4)
    X_b = np.eye(4)
    X_b[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]  # 90 deg about z
    X_b[:3, 3] = [0.1, 0.2, 0.3]
    np.testing.assert_allclose(session._slerp_blend(X_a, X_b, 0.0), X_a, atol=1e-15)
    np.testing.assert_allclose(session._slerp_blend(X_a, X_b, 1.0), X_b, atol=1e-15)
    half = session._slerp_blend(X_a, X_b, 0.5)
    assert np.degrees(np.arctan2(half[1, 0], half[0, 0])) == pytest.approx(45.0)
    assert minimum_jerk(-1.0) == 0.0 and minimum_jerk(0.5) == 0.5 and minimum_jerk(2.0) == 1.0


def test_teleop_tick_holds_the_start_and_reads_the_sensor_at_its_period():
    from telesar.models import keyframe
    from telesar.sim import MujocoArm
    from telesar.teleop.elbow_sensor import ElbowAccelerometer, SwivelEstimator
    from telesar.teleop.mapping import SwivelMapping, slave_geometry
    from telesar.teleop.master import MasterArm
    from telesar.teleop.operator import operator_geometry

    plant, q0 = MujocoArm("ideal"), keyframe("fig4")
    mapper = SwivelMapping(slave_geometry())
    sensor = ElbowAccelerometer(scripted("elbow"))
    tick = session._teleop_tick(
        plant, MasterArm(), sensor, SwivelEstimator(operator_geometry()), mapper, q0,
        "shoulder_yaw",
    )  # fmt: skip
    X_start = plant.arm.tool_pose(q0)
    sensed = []
    for k in range(25):
        t = k * 1e-3
        X_WT0, V_WT0, A_WT0, yaw, yaw_rate, psi, read = tick.tick(t, X_start, [0, 0, 9.81], q0)
        sensed.append(read)
    assert sensed == [k % 10 == 0 for k in range(25)]  # 100 Hz at 1 kHz ticks
    np.testing.assert_allclose(X_WT0, X_start, atol=1e-15)
    assert (
        yaw == pytest.approx(q0[2], abs=1e-12) and np.all(np.isfinite(V_WT0)) and np.isfinite(psi)
    )
    assert mapper._q is not None  # the mapping ran (and keeps its warm start)


def test_teleop_tick_does_not_allocate(tmp_path):
    """telesar_teleop_alloc (tests/cpp/teleop_no_alloc.cpp, built with the wheel)."""
    import subprocess

    from telesar import load_arm

    arm = tmp_path / "arm.txt"
    load_arm().save(arm)
    run = subprocess.run([str(program("telesar_teleop_alloc")), str(arm)], capture_output=True,
                         text=True)  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert "allocations=0 finite=1" in run.stdout


def _tick_without_yaw() -> tuple[_core.TeleopTick, np.ndarray]:
    """A teleop tick of the pseudo-inverse (no yaw mapping), its start pose X_start."""
    from telesar.teleop.elbow_sensor import SwivelEstimator
    from telesar.teleop.operator import operator_geometry

    X_start = np.eye(4)
    X_start[:3, 3] = [0.3, -0.2, 0.9]
    estimator = SwivelEstimator(operator_geometry("right"))
    tick = _core.TeleopTick(1e-3, session.ENGAGE_TIME, session.FEEDFORWARD_HZ,
                            session.YAW_FILTER_HZ, 0.01, X_start, 0.0, np.eye(4), 1.0,
                            estimator.core, None)  # fmt: skip
    return tick, X_start


def test_a_late_master_is_blended_in_from_its_first_tick_and_again_after_a_loss():
    tick, X_start = _tick_without_yaw()
    X_M = X_start.copy()
    X_M[:3, 3] += [0.1, 0.0, 0.0]  # the master's hand 10 cm away
    q = np.zeros(7)
    assert not tick.engaged
    # First seen 2.5 s into the run (longer than the engagement): no jump, the blend starts.
    first = tick.tick(2.5, X_M, None, q)[0]
    assert tick.engaged
    np.testing.assert_allclose(first, X_start, atol=1e-12)
    half = tick.tick(2.5 + session.ENGAGE_TIME / 2, X_M, None, q)[0]
    assert half[0, 3] == pytest.approx(X_start[0, 3] + 0.05)  # minimum jerk: half way at half time
    held = tick.tick(2.5 + session.ENGAGE_TIME, X_M, None, q)[0]
    np.testing.assert_allclose(held, X_M, atol=1e-12)
    # Lost, then back 20 cm further: blended again from where the target was.
    tick.disengage()
    assert not tick.engaged
    X_back = X_M.copy()
    X_back[:3, 3] += [0.2, 0.0, 0.0]
    again = tick.tick(5.0, X_back, None, q)[0]
    np.testing.assert_allclose(again, X_M, atol=1e-12)
    assert tick.tick(5.0 + session.ENGAGE_TIME, X_back, None, q)[0][0, 3] == pytest.approx(
        X_back[0, 3]
    )
