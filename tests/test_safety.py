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
        ("force_transient", {"F_ext_WT": [300.0, 0, 0, 0, 0, 0]}, 1),
        ("force_quasi_static", {"F_ext_WT": [150.0, 0, 0, 0, 0, 0]}, 500),  # 0.5 s above 140 N
        ("feedback_stale", {"feedback_age": 4}, 1),  # older than 3 ms at 1 kHz
        ("ft_stale", {"sensor_age": 4}, 1),
        ("non_finite_torque", {"tau": np.full(7, np.nan)}, 1),
        ("heartbeat_lost", {"external": ["heartbeat_lost"]}, 1),
        ("emergency", {"external": ["emergency"]}, 1),
        ("drive_fault", {"external": ["drive_fault"]}, 1),
        ("master_stale", {"external": ["master_stale"]}, 1),
        ("overrun", {"external": ["overrun"]}, 1),
        ("node_state", {"external": ["node_state"]}, 1),
        ("stop_requested", {"external": ["stop_requested"]}, 1),
    ],
)
def test_each_fault_stops_within_its_cycles(supervisor, arm, fault, inputs, cycles):
    g = _settle(supervisor, arm)
    base = {"q": FIG4_Q, "qd": np.zeros(7), "tau": g, "F_ext_WT": np.zeros(6)}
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


@pytest.mark.parametrize(
    ("dt", "stop_time", "stop_ticks"),
    [(1e-3, 0.5, 500), (2e-3, 0.05, 25), (1e-3, 0.0104, 10), (1e-2, 1e-3, 1)],
)
def test_controlled_stop_lasts_stop_time_even_when_still(arm, dt, stop_time, stop_ticks):
    supervisor = telesar.SafetySupervisor(arm, dt, stop_time=stop_time)
    assert supervisor.stop_ticks == stop_ticks
    g = _settle(supervisor, arm)
    # The fault's tick is the first stop tick; the arm is still all along.
    for k in range(1, stop_ticks + 1):
        external = ["stop_requested"] if k == 1 else []
        tau = supervisor.check(FIG4_Q, np.zeros(7), np.full(7, 5.0), external=external)
        assert supervisor.state == "controlled_stop", k
        np.testing.assert_allclose(tau, g, atol=1e-9)  # gravity compensation, no damping
        assert supervisor.stop_elapsed == pytest.approx(k * dt)
    # Then disabled: zero torque from the next tick on.
    for _ in range(3):
        tau = supervisor.check(FIG4_Q, np.zeros(7), np.full(7, 5.0))
        assert supervisor.state == "disabled" and not tau.any()


def test_controlled_stop_damps_the_joints(arm):
    supervisor = telesar.SafetySupervisor(arm, DT, stop_damping=np.arange(1.0, 8.0))
    _settle(supervisor, arm)
    supervisor.check(FIG4_Q, np.zeros(7), np.zeros(7), external=["overrun"])
    q = FIG4_Q.copy()
    qd = np.array([0.1, -0.1, 0.05, 0.0, 0.02, -0.03, 0.05])  # [rad/s] within qd_max
    for _ in range(50):
        q = q + qd * DT
        tau = supervisor.check(q, qd, np.zeros(7))
        np.testing.assert_allclose(
            tau, arm.gravity_torques(q) - np.arange(1.0, 8.0) * qd, atol=1e-9
        )
    assert supervisor.state == "controlled_stop"


def test_fault_latches_until_reset(supervisor, arm):
    g = _settle(supervisor, arm)
    supervisor.check(FIG4_Q, np.zeros(7), g, external=["emergency"])
    for _ in range(500):  # the cause is gone, the stop goes on (0.5 s), then disables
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
    with pytest.raises(ValueError, match=r"^feedback_age must be >= 0 .*, got -5$"):
        supervisor.check(FIG4_Q, np.zeros(7), np.zeros(7), feedback_age=-5)
    assert supervisor.ticks == 0  # refused calls are not ticks
    limits = telesar.SafetyLimits(arm)
    with pytest.raises(ValueError, match=r"^stale_time must be a number, got shape \(3,\)$"):
        limits.stale_time = np.zeros(3)
    with pytest.raises(TypeError, match="^torque_rate_max must be a number, got NoneType$"):
        limits.torque_rate_max = None
    with pytest.raises(ValueError, match=r"^q_min must have shape \(7,\), got \(3,\)$"):
        limits.q_min = np.zeros(3)
    with pytest.raises(ValueError, match="^stale_time is too large for a float$"):
        limits.stale_time = 10**400
    limits.stale_time = np.float64(0.02)
    assert limits.stale_time == 0.02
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


def test_joint_limits_of_the_safety_limits_narrower_than_the_model(arm):
    limits = telesar.SafetyLimits(arm)
    np.testing.assert_array_equal(limits.q_min, arm.lower_limits)
    np.testing.assert_array_equal(limits.q_max, arm.upper_limits)
    limits.q_max = np.minimum(arm.upper_limits, FIG4_Q + 0.1)
    supervisor = telesar.SafetySupervisor(arm, DT, limits, q_min=FIG4_Q - 0.2)
    g = _settle(supervisor, arm)
    # Inside the model's limits, outside the configured ones: a position fault.
    q = FIG4_Q + [0, 0, 0, 0.15, 0, 0, 0]
    assert np.all(q < arm.upper_limits) and np.all(q > arm.lower_limits)
    supervisor.check(q, np.zeros(7), g)
    assert supervisor.latched == ["position_limit"]
    event = supervisor.events[0]
    assert event["joint"] == 3 and event["value"] == q[3] and event["limit"] == limits.q_max[3]
    # The lower bound given as a keyword.
    supervisor = telesar.SafetySupervisor(arm, DT, limits, q_min=FIG4_Q - 0.2)
    q = FIG4_Q - [0, 0.25, 0, 0, 0, 0, 0]
    supervisor.check(q, np.zeros(7), g)
    assert supervisor.events[0]["joint"] == 1
    assert supervisor.events[0]["limit"] == pytest.approx(FIG4_Q[1] - 0.2)
    # Wider than the model is refused.
    with pytest.raises(ValueError, match=r"q_max of joint 3 \(.*\) must be <= the model's limit"):
        telesar.SafetySupervisor(arm, DT, q_max=arm.upper_limits + [0, 0, 0, 0.1, 0, 0, 0])
    with pytest.raises(ValueError, match="q_min of joint 0 .* must be < q_max"):
        telesar.SafetySupervisor(arm, DT, q_min=FIG4_Q, q_max=FIG4_Q)


@pytest.mark.parametrize(("dt", "stale_ticks"), [(1e-3, 3), (5e-4, 6), (2e-3, 2), (1e-2, 1)])
def test_stale_times_are_converted_with_the_supervisors_dt(arm, dt, stale_ticks):
    for age_name, fault, kwargs in (
        ("feedback_age", "feedback_stale", {"stale_time": 0.003}),
        ("sensor_age", "ft_stale", {"ft_stale_time": 0.003}),
    ):
        supervisor = telesar.SafetySupervisor(arm, dt, **kwargs)
        ticks = supervisor.stale_ticks if fault == "feedback_stale" else supervisor.ft_stale_ticks
        assert ticks == stale_ticks
        g = _settle(supervisor, arm)
        supervisor.check(FIG4_Q, np.zeros(7), g, **{age_name: stale_ticks})
        assert supervisor.state == "running"
        supervisor.check(FIG4_Q, np.zeros(7), g, **{age_name: stale_ticks + 1})
        assert supervisor.latched == [fault] and supervisor.state == "controlled_stop"
        assert (supervisor.events[0]["value"], supervisor.events[0]["limit"]) == (
            stale_ticks + 1,
            stale_ticks,
        )


def test_no_ft_sensor_is_never_stale(supervisor, arm):
    g = _settle(supervisor, arm)
    for age in (-1, -5, -(2**31)):
        for _ in range(100):
            supervisor.check(FIG4_Q, np.zeros(7), g, sensor_age=age)
    assert supervisor.state == "running" and supervisor.latched == []
    supervisor.check(FIG4_Q, np.zeros(7), g, sensor_age=supervisor.ft_stale_ticks + 1)
    assert supervisor.latched == ["ft_stale"]


BASE_EVENT_INPUTS = {"qd": np.zeros(7), "F_ext_WT": np.zeros(6)}


@pytest.mark.parametrize(
    ("inputs", "fault", "joint", "value", "limit"),
    [
        ({"q": FIG4_Q + [0, 0, 0, 0, 0, -2.0, 0]}, "position_limit", 5, FIG4_Q[5] - 2.0, -1.2217),
        ({"qd": [0, 0, 0, 0, 0, 0, -2.5]}, "velocity_limit", 6, -2.5, 2.0),
        ({"qd": [0, 3.0, 0, 0, 0, 0, 2.5]}, "velocity_limit", 1, 3.0, 2.0),
        ({"F_ext_WT": [0, 300.0, 400.0, 9, 9, 9]}, "force_transient", None, 500.0, 280.0),
        ({"feedback_age": 12}, "feedback_stale", None, 12.0, 3.0),
        ({"sensor_age": 7}, "ft_stale", None, 7.0, 3.0),
        ({"tau": [0, 0, 0, np.inf, np.nan, 0, 0]}, "non_finite_torque", 3, np.inf, 0.0),
        ({"tau": [0, 0, 0, 0, 0, 0, np.nan]}, "non_finite_torque", 6, np.nan, 0.0),
        ({"qd": [0, 0, np.nan, 0, 0, 0, 0]}, "non_finite_input", 2, np.nan, 0.0),
        ({"F_ext_WT": [0, 0, -np.inf, 0, 0, 0]}, "non_finite_input", None, -np.inf, 0.0),
        ({"external": ["node_state"]}, "node_state", None, 0.0, 0.0),
        ({"external": ["drive_fault"]}, "drive_fault", None, 0.0, 0.0),
    ],
)
def test_event_of_the_first_latch(supervisor, arm, inputs, fault, joint, value, limit):
    g = _settle(supervisor, arm)  # ticks 0..19
    base = {"q": FIG4_Q, "tau": g} | BASE_EVENT_INPUTS
    supervisor.check(**(base | inputs))
    assert supervisor.ticks == 21
    (event,) = supervisor.events
    assert event["fault"] == fault and event["tick"] == 20
    assert event["time"] == pytest.approx(20 * DT)
    assert event["joint"] == joint
    np.testing.assert_allclose(event["value"], value, rtol=1e-4)
    np.testing.assert_allclose(event["limit"], limit, rtol=1e-4)
    # The fault persisting, or latching again, records nothing more.
    for _ in range(5):
        supervisor.check(**(base | inputs))
    assert len(supervisor.events) == 1


def test_quasi_static_force_event_after_its_time(supervisor, arm):
    g = _settle(supervisor, arm)
    for _ in range(500):
        supervisor.check(FIG4_Q, np.zeros(7), g, [145.0, 0, 0, 0, 0, 0])
    (event,) = supervisor.events
    assert event == {
        "fault": "force_quasi_static",
        "tick": 20 + 499,
        "time": pytest.approx(0.519),
        "joint": None,
        "value": 145.0,
        "limit": 140.0,
    }


def test_events_in_latch_order_and_reset_clears_them(supervisor, arm):
    g = _settle(supervisor, arm)
    supervisor.check(FIG4_Q, np.zeros(7), g, external=["stop_requested"])  # tick 20
    supervisor.check(FIG4_Q, np.zeros(7), g, feedback_age=5)  # tick 21
    # Two faults in one tick: in bit order.
    supervisor.check(FIG4_Q, [0, 0, 0, 0, 0, 3.0, 0], g, external=["emergency"])  # tick 22
    supervisor.check(FIG4_Q, np.zeros(7), g, external=["stop_requested"])  # already latched
    events = supervisor.events
    assert [(e["fault"], e["tick"]) for e in events] == [
        ("stop_requested", 20),
        ("feedback_stale", 21),
        ("velocity_limit", 22),
        ("emergency", 22),
    ]
    assert events[2]["joint"] == 5 and events[0]["joint"] is None
    # Refused while a fault is active: nothing is cleared.
    assert supervisor.reset() is False and len(supervisor.events) == 4
    supervisor.check(FIG4_Q, np.zeros(7), g)
    assert supervisor.reset() is True
    assert supervisor.events == [] and supervisor.latched == [] and supervisor.ticks == 25
    # The next latch is recorded again, ticks counted since construction.
    supervisor.check(FIG4_Q, np.zeros(7), g, external=["stop_requested"])
    assert [(e["fault"], e["tick"]) for e in supervisor.events] == [("stop_requested", 25)]


def test_safety_limits_defaults(arm):
    limits = telesar.SafetyLimits(arm)
    assert limits.dof == 7
    np.testing.assert_array_equal(limits.q_min, arm.lower_limits)
    np.testing.assert_array_equal(limits.q_max, arm.upper_limits)
    np.testing.assert_array_equal(limits.qd_max, np.full(7, 2.0))
    np.testing.assert_array_equal(limits.stop_damping, np.full(7, 2.0))
    scalars = {
        "torque_rate_max": 1000.0,
        "force_transient": 280.0,
        "force_quasi_static": 140.0,
        "quasi_static_time": 0.5,
        "stale_time": 0.003,
        "ft_stale_time": 0.003,
        "stop_time": 0.5,
        "overrun_time": 0.01,
    }
    assert {name: getattr(limits, name) for name in scalars} == scalars
    assert not hasattr(limits, "stale_cycles") and not hasattr(limits, "still_velocity")
    # The supervisor without limits uses exactly these.
    used = telesar.SafetySupervisor(arm, DT).limits
    assert {name: getattr(used, name) for name in scalars} == scalars
    np.testing.assert_array_equal(used.q_max, arm.upper_limits)


def test_safety_limits_overrides_and_the_limits_copy(arm):
    limits = telesar.SafetyLimits(arm)
    limits.stop_time = 0.2
    limits.qd_max = np.full(7, 1.5)
    supervisor = telesar.SafetySupervisor(
        arm, 2e-3, limits, overrun_time=0.004, qd_max=np.arange(1.0, 8.0), stale_time=0.01
    )
    used = supervisor.limits
    assert isinstance(used, telesar.SafetyLimits)
    assert (used.stop_time, used.overrun_time, used.stale_time) == (0.2, 0.004, 0.01)
    np.testing.assert_array_equal(used.qd_max, np.arange(1.0, 8.0))
    assert (supervisor.stop_ticks, supervisor.stale_ticks, supervisor.dt) == (100, 5, 2e-3)
    # A copy: changing it, or the limits it was built from, changes nothing.
    used.stop_time = 9.0
    limits.force_transient = 1.0
    assert supervisor.limits.stop_time == 0.2 and supervisor.limits.force_transient == 280.0
    with pytest.raises(TypeError, match="incompatible constructor arguments"):
        telesar.SafetySupervisor(arm, DT, None, 2.0)  # overrides are keyword-only
    with pytest.raises(TypeError):
        telesar.SafetySupervisor(arm, DT, stale_cycles=3)
    with pytest.raises(TypeError):
        telesar.SafetySupervisor(arm, DT, still_velocity=0.02)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"qd_max": np.zeros(7)}, "qd_max must hold one entry per joint"),
        ({"qd_max": np.ones(6)}, r"qd_max must have shape \(7,\), got \(6,\)"),
        ({"q_min": np.full(7, np.nan)}, "q_min of joint 0 .* must be a number"),
        ({"stop_damping": -np.ones(7)}, "stop_damping must hold .* >= 0"),
        ({"torque_rate_max": np.inf}, "torque_rate_max must be finite and > 0"),
        ({"force_transient": -1.0}, "force_transient must be finite and > 0"),
        ({"force_quasi_static": 0.0}, "force_quasi_static must be finite with 0 <"),
        ({"quasi_static_time": 0.0}, "quasi_static_time must be finite and > 0"),
        ({"stale_time": -0.003}, "stale_time must be finite and > 0, got -0.003"),
        ({"ft_stale_time": np.nan}, "ft_stale_time must be finite and > 0"),
        ({"stop_time": 0.0}, "stop_time must be finite and > 0"),
        ({"overrun_time": np.inf}, "overrun_time must be finite and > 0"),
        ({"stop_time": 1e9}, "stop_time must be at most 1e9 control periods"),
    ],
)
def test_safety_limits_validation_names_the_field(arm, overrides, message):
    with pytest.raises(ValueError, match=message):
        telesar.SafetySupervisor(arm, DT, **overrides)
    # The same through SafetyLimits.
    limits = telesar.SafetyLimits(arm)
    with pytest.raises(ValueError, match=message.split(" ")[0]):
        for name, value in overrides.items():
            setattr(limits, name, value)
        telesar.SafetySupervisor(arm, DT, limits)


def test_limits_for_another_arm_refused(arm):
    six = telesar.ArmModel(arm.links[:6], 5, np.eye(4), arm.gravity)
    with pytest.raises(ValueError, match="limits are for 7 joints, the arm has 6"):
        telesar.SafetySupervisor(six, DT, telesar.SafetyLimits(arm))
    assert telesar.SafetySupervisor(six, DT, telesar.SafetyLimits(six)).limits.dof == 6
