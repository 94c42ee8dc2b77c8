"""The safety supervisor: every named fault, its detection time, its reaction, latch and reset."""

from __future__ import annotations

import numpy as np
import pytest

import telesar

DT = 1e-3  # [s]
FIG4_Q = telesar.keyframe("fig4")


@pytest.fixture
def arm():
    return telesar.load_arm()


@pytest.fixture
def supervisor(arm):
    return telesar.SafetySupervisor(arm, DT)


def _settle(supervisor, arm, ticks=20):
    """Runs a healthy still arm holding itself against gravity."""
    g = arm.gravity_torques(FIG4_Q)
    for _ in range(ticks):
        tau = supervisor.check(FIG4_Q, np.zeros(7), g)
    np.testing.assert_allclose(tau, g)
    return g


def _ticks_to_detect(supervisor, make_inputs, limit=2000):
    for k in range(1, limit + 1):
        supervisor.check(**make_inputs(k))
        if supervisor.state != "running":
            return k
    return None


@pytest.mark.parametrize(
    ("fault", "inputs", "cycles"),
    [
        ("position_limit", {"q": FIG4_Q + [0, 0, 0, 1.5, 0, 0, 0]}, 1),  # elbow past 145 deg
        ("velocity_limit", {"qd": np.array([0, 0, 0, 2.5, 0, 0, 0])}, 1),
        ("force_transient", {"f_ext": [300.0, 0, 0, 0, 0, 0]}, 1),
        ("force_quasi_static", {"f_ext": [150.0, 0, 0, 0, 0, 0]}, 500),  # 0.5 s above 140 N
        ("feedback_stale", {"feedback_age": 4}, 1),
        ("non_finite_torque", {"tau": np.full(7, np.nan)}, 1),
        ("heartbeat_lost", {"external": ["heartbeat_lost"]}, 1),
        ("emergency", {"external": ["emergency"]}, 1),
        ("drive_fault", {"external": ["drive_fault"]}, 1),
        ("master_stale", {"external": ["master_stale"]}, 1),
        ("overrun", {"external": ["overrun"]}, 1),
    ],
)
def test_each_fault_stops_within_its_cycles(supervisor, arm, fault, inputs, cycles):
    g = _settle(supervisor, arm)
    base = {"q": FIG4_Q, "qd": np.zeros(7), "tau": g, "f_ext": np.zeros(6)}
    detected = _ticks_to_detect(supervisor, lambda k: base | inputs)
    assert detected == cycles
    assert fault in supervisor.latched and supervisor.state == "controlled_stop"
    # The stop holds the arm against gravity with damping, then disables.
    tau = supervisor.check(**(base | {"tau": np.full(7, 5.0)}))
    np.testing.assert_allclose(tau, arm.gravity_torques(base["q"]), atol=1e-9)
    for _ in range(600):
        tau = supervisor.check(**(base | inputs))
    assert supervisor.state == "disabled" and not tau.any()


def test_non_finite_state_disables_at_once(supervisor, arm):
    _settle(supervisor, arm)
    for bad in ({"q": np.full(7, np.nan)}, {"qd": [0, np.inf, 0, 0, 0, 0, 0]}):
        tau = supervisor.check(**({"q": FIG4_Q, "qd": np.zeros(7), "tau": np.zeros(7)} | bad))
        assert supervisor.state == "disabled" and "non_finite_input" in supervisor.latched
        assert not tau.any() and np.all(np.isfinite(tau))
        assert supervisor.reset() is False  # still active: no re-enable
        supervisor.check(FIG4_Q, np.zeros(7), np.zeros(7))
        assert supervisor.reset() is True and supervisor.state == "running"
    assert supervisor.latched == []
    f_bad = supervisor.check(FIG4_Q, np.zeros(7), np.zeros(7), [np.nan, 0, 0, 0, 0, 0])
    assert supervisor.state == "disabled" and not f_bad.any()


def test_controlled_stop_ends_early_once_still(supervisor, arm):
    g = _settle(supervisor, arm)
    supervisor.check(FIG4_Q, np.zeros(7), g, external=["overrun"])
    for _ in range(15):
        supervisor.check(FIG4_Q, np.zeros(7), g)
    assert supervisor.state == "disabled" and supervisor.stop_elapsed < 0.02


def test_fault_latches_until_reset(supervisor, arm):
    g = _settle(supervisor, arm)
    supervisor.check(FIG4_Q, np.zeros(7), g, external=["emergency"])
    for _ in range(100):  # the cause is gone, the stop goes on
        tau = supervisor.check(FIG4_Q, np.zeros(7), g)
    assert supervisor.state == "disabled" and "emergency" in supervisor.latched and not tau.any()
    assert supervisor.reset() is True
    # Re-enabled: the torque ramps up from zero at the rate limit (1 N m per tick).
    tau = supervisor.check(FIG4_Q, np.zeros(7), g)
    assert np.abs(tau).max() <= 1.0 + 1e-12 and "torque_rate_limited" in supervisor.active


def test_warnings_clamp_and_rate_limit_without_stopping(supervisor, arm):
    _settle(supervisor, arm)
    wild = np.full(7, 100.0)
    previous = supervisor.check(FIG4_Q, np.zeros(7), arm.gravity_torques(FIG4_Q))
    for _ in range(200):
        tau = supervisor.check(FIG4_Q, np.zeros(7), wild)
        assert np.all(np.abs(tau - previous) <= 1000.0 * DT + 1e-12)
        assert np.all(np.abs(tau) <= arm.torque_limits)
        previous = tau
    np.testing.assert_allclose(tau, arm.torque_limits)
    assert supervisor.state == "running"
    assert {"torque_clamped"} <= set(supervisor.active)


def test_output_is_always_finite_and_within_limits(arm):
    rng = np.random.default_rng(0)
    supervisor = telesar.SafetySupervisor(arm, DT)
    for _ in range(3000):
        q = FIG4_Q + rng.normal(0, 0.5, 7)
        qd = rng.normal(0, 1.5, 7)
        tau = rng.normal(0, 30, 7)
        for v in (q, qd, tau):
            if rng.random() < 0.05:
                v[rng.integers(7)] = rng.choice([np.nan, np.inf, -np.inf])
        out = supervisor.check(q, qd, tau, rng.normal(0, 100, 6))
        assert np.all(np.isfinite(out)) and np.all(np.abs(out) <= arm.torque_limits)
        if rng.random() < 0.02:
            supervisor.reset()


def test_bad_configuration_and_inputs(arm):
    with pytest.raises(ValueError, match="qd_max"):
        telesar.SafetySupervisor(arm, DT, qd_max=-np.ones(7))
    with pytest.raises(ValueError, match="force_quasi_static <= force_transient"):
        telesar.SafetySupervisor(arm, DT, force_quasi_static=300.0)
    with pytest.raises(ValueError, match="dt"):
        telesar.SafetySupervisor(arm, 0.0)
    supervisor = telesar.SafetySupervisor(arm, DT)
    with pytest.raises(ValueError, match=r"q must have shape \(7,\)"):
        supervisor.check(np.zeros(6), np.zeros(7), np.zeros(7))
    with pytest.raises(ValueError, match="unknown external fault 'gremlins'"):
        supervisor.check(FIG4_Q, np.zeros(7), np.zeros(7), external=["gremlins"])
    assert set(telesar.FAULTS) >= {"heartbeat_lost", "position_limit", "torque_rate_limited"}


def test_reference_sets_where_the_rate_limit_starts(arm):
    supervisor = telesar.SafetySupervisor(arm, DT)
    g = arm.gravity_torques(FIG4_Q)
    supervisor.set_reference(g)
    np.testing.assert_allclose(supervisor.check(FIG4_Q, np.zeros(7), g), g)  # no ramp from zero
    # A reference beyond the limits is clamped to them: the next tick is already there.
    supervisor.set_reference(np.full(7, 1e3))
    tau = supervisor.check(FIG4_Q, np.zeros(7), np.full(7, 1e3))
    np.testing.assert_allclose(tau, arm.torque_limits)
    assert "torque_rate_limited" not in supervisor.active
