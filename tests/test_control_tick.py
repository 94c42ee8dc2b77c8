"""The one control tick (telesar.ControlTick): the supervisor in every loop, the brake."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import telesar
from telesar import _core
from telesar.control import GravityCompensation
from telesar.sim import ClosedLoop, MujocoArm, rollout

FORCE = np.array([0.0, 400.0, 0.0])  # [N] on the hand: past the 280 N transient limit


def _fig4(profile: str = "ideal"):
    plant = MujocoArm(profile)
    q0 = telesar.keyframe("fig4")
    plant.reset(q0)
    return plant, q0, telesar.ImpedanceController(plant.arm, wrist_sensor=plant.wrist_sensor)


def _drag_python(ticks: int, push_at: int) -> tuple[MujocoArm, ClosedLoop, np.ndarray]:
    plant, q0, controller = _fig4()
    loop = ClosedLoop(plant, controller)
    X_WT0 = plant.arm.tool_pose(q0)
    qpos = np.empty((ticks, plant.arm.dof))
    for k in range(ticks):
        if k == push_at:
            plant.push(FORCE)
        loop.tick(X_WT0)
        qpos[k] = plant.data.qpos
    return plant, loop, qpos


def test_a_drag_past_the_force_limit_stops_the_simulated_arm_as_the_real_one():
    """The controlled stop (gravity and damping for stop_time), then the brakes: the arm held
    against the 400 N pull, in the Python loop and in the C++ loop alike, bit for bit."""
    ticks, push_at = 1000, 100
    plant, loop, qpos = _drag_python(ticks, push_at)
    supervisor = loop.supervisor
    assert supervisor.state == "disabled" and "force_transient" in supervisor.latched
    # The pull's first tick spins the light wrist past its speed limit: the stop starts there.
    event = supervisor.events[0]
    assert event["fault"] == "velocity_limit" and push_at <= event["tick"] <= push_at + 2
    assert not plant.enabled and plant.brakes.all()
    assert loop.last_command is None  # braked: nothing written, zero torque never sent
    # Braked: the arm barely moves under the pull (the brakes' creep, not a fall).
    stopped = event["tick"] + supervisor.stop_ticks + 5
    tool = [plant.arm.tool_pose(q)[:3, 3] for q in (qpos[stopped], qpos[-1])]
    assert np.linalg.norm(tool[1] - tool[0]) < 2e-3
    # The C++ loop: the same tick, the same supervisor, the same brakes.
    cpp_plant, q0, controller = _fig4()
    loop_cpp = rollout.rollout(cpp_plant, ticks)
    X_WT0 = cpp_plant.arm.tool_pose(q0)
    loop_cpp.run_until(controller, X_WT0, push_at * cpp_plant.dt)
    cpp_plant.push(FORCE)
    loop_cpp.run_until(controller, X_WT0, ticks * cpp_plant.dt)
    assert loop_cpp.braked and not cpp_plant.enabled and cpp_plant.brakes.all()
    assert loop_cpp.supervisor.events == supervisor.events
    np.testing.assert_array_equal(cpp_plant.data.qpos, qpos[-1])


def test_a_braked_plant_is_refused_by_the_cpp_loop():
    plant, q0, controller = _fig4()
    loop = rollout.rollout(plant, 10)
    plant.brake()
    with pytest.raises(RuntimeError, match="braked; enable"):
        loop.run_until(controller, plant.arm.tool_pose(q0), 0.005)
    with pytest.raises(ValueError, match="drives enabled"):
        rollout.rollout(plant, 10)


def test_the_first_tick_starts_from_the_gravity_torque():
    """Before the first tick the brakes carried the arm: the rate limit starts from G(q), so
    the arm does not sag while the torque ramps up from zero."""
    plant, q0, controller = _fig4()
    supervisor = _core.SafetySupervisor(plant.arm, plant.dt)
    tick = _core.ControlTick(controller, supervisor)
    reading = plant.read()
    tau = tick.step(reading.q, reading.qd, reading.wrench_S, plant.arm.tool_pose(q0))
    step = supervisor.limits.torque_rate_max * plant.dt
    gravity = plant.arm.gravity_torques(reading.q)
    assert np.all(np.abs(tau - gravity) <= step * (1 + 1e-12))
    assert np.abs(gravity).max() > 3 * step  # from zero it would be rate limited far off


def test_a_given_reference_is_kept():
    plant, q0, controller = _fig4()
    supervisor = _core.SafetySupervisor(plant.arm, plant.dt)
    tick = _core.ControlTick(controller, supervisor)
    tick.set_reference(np.zeros(plant.arm.dof))
    reading = plant.read()
    tau = tick.step(reading.q, reading.qd, reading.wrench_S, plant.arm.tool_pose(q0))
    assert np.all(np.abs(tau) <= supervisor.limits.torque_rate_max * plant.dt * (1 + 1e-12))


def test_a_non_finite_reading_brakes_at_once_and_never_reaches_the_controller():
    plant, q0, controller = _fig4()
    tick = _core.ControlTick(controller, _core.SafetySupervisor(plant.arm, plant.dt))
    reading = plant.read()
    X_WT0 = plant.arm.tool_pose(q0)
    assert tick.step(reading.q, reading.qd, reading.wrench_S, X_WT0) is not None
    before = controller.last.tau
    q = reading.q.copy()
    q[3] = np.nan
    assert tick.step(q, reading.qd, reading.wrench_S, X_WT0) is None
    assert tick.last.brake and not tick.last.reading_finite
    assert np.all(np.isnan(tick.last.F_ext_WT))
    np.testing.assert_array_equal(controller.last.tau, before)  # not called


def test_a_non_finite_command_is_a_controlled_stop():
    plant, _, _ = _fig4()
    supervisor = _core.SafetySupervisor(plant.arm, plant.dt)
    tick = _core.ControlTick(supervisor)
    reading = plant.read()
    nan = np.full(plant.arm.dof, np.nan)
    tau = tick.supervise(reading.q, reading.qd, nan, np.zeros(6))
    assert tau is not None and np.all(np.isfinite(tau))
    assert supervisor.state == "controlled_stop" and supervisor.latched == ["non_finite_torque"]
    assert not tick.last.command_finite


def test_restart_after_a_stop():
    plant, q0, controller = _fig4()
    loop = ClosedLoop(plant, controller)
    X_WT0 = plant.arm.tool_pose(q0)
    loop.tick(X_WT0, external=("stop_requested",))
    for _ in range(loop.supervisor.stop_ticks + 1):
        loop.tick(X_WT0)
    assert loop.supervisor.state == "disabled" and not plant.enabled
    assert loop.restart() and loop.supervisor.state == "running" and plant.enabled
    loop.tick(X_WT0)
    assert loop.last_command is not None


def test_bad_arguments_are_refused_by_name():
    plant, q0, controller = _fig4()
    supervisor = _core.SafetySupervisor(plant.arm, plant.dt)
    tick = _core.ControlTick(controller, supervisor)
    reading = plant.read()
    with pytest.raises(ValueError, match="needs the target X_WT0"):
        tick.step(reading.q, reading.qd, reading.wrench_S)
    with pytest.raises(ValueError, match="q"):
        tick.step(reading.q[:3], reading.qd, reading.wrench_S, np.eye(4))
    with pytest.raises(ValueError, match="unknown external fault"):
        tick.step(reading.q, reading.qd, reading.wrench_S, np.eye(4), external=["gremlins"])
    with pytest.raises(ValueError, match="feedback_age"):
        tick.step(reading.q, reading.qd, reading.wrench_S, np.eye(4), feedback_age=-1)
    with pytest.raises(ValueError, match="no controller"):
        _core.ControlTick(supervisor).step(reading.q, reading.qd, reading.wrench_S)
    bare = telesar.ImpedanceController(plant.arm)
    with pytest.raises(ValueError, match="no wrist sensor"):
        _core.ControlTick(bare, supervisor)
    link = plant.arm.links[0]
    one_joint = telesar.ArmModel([link], 0, np.eye(4), [0.0, 0.0, -9.81])
    with pytest.raises(ValueError, match="1 joints, the supervisor's 7"):
        _core.ControlTick(GravityCompensation(one_joint, 1.0), supervisor)


def test_a_loop_without_a_controller_is_refused_by_name():
    plant, _, _ = _fig4()
    with pytest.raises(TypeError, match="controller must be a telesar.ImpedanceController"):
        ClosedLoop(plant, None)


def test_gravity_compensation_against_mujoco():
    """tau = G(q) - d qd, G from MuJoCo's bias force at rest (an oracle), clamped."""
    plant = MujocoArm("ideal")
    rng = np.random.default_rng(3)
    controller = GravityCompensation(plant.arm, 0.5, plant.wrist_sensor)
    data = mujoco.MjData(plant.model)
    limits = plant.arm.torque_limits
    for _ in range(5):
        q = rng.uniform(-1.0, 1.0, plant.arm.dof)
        qd = rng.uniform(-0.5, 0.5, plant.arm.dof)
        data.qpos[:] = q
        data.qvel[:] = 0.0
        mujoco.mj_forward(plant.model, data)
        expected = np.clip(data.qfrc_bias - 0.5 * qd, -limits, limits)
        tau = controller.step_from_sensor(q, qd, np.zeros(6))
        np.testing.assert_allclose(tau, expected, atol=1e-6)
        assert controller.last.finite
        saturated = np.abs(data.qfrc_bias - 0.5 * qd) > limits
        np.testing.assert_array_equal(controller.last.saturated, saturated)
    q[0] = np.inf
    with pytest.raises(ValueError, match="q must be finite"):
        controller.step_from_sensor(q, qd, np.zeros(6))
    with pytest.raises(ValueError, match="damping"):
        GravityCompensation(plant.arm, -1.0)


def test_the_live_loop_logs_the_supervisor_that_stops_it():
    """`telesar sim`'s loop: a drag far past the limits (the issue's 949 N before) is stopped,
    then braked; the state, active and latched faults are in its records and its state."""
    from telesar.sim.live import LiveRun

    plant, q0, controller = _fig4()
    r = plant.data.site_xpos[plant._tool] - plant.data.xipos[plant._hand]
    wrench = np.concatenate([FORCE, np.cross(r, FORCE)])
    with LiveRun(plant, controller, pace=0.0, until=0.0) as run:
        run.advance(0.1)
        state = run.advance(1.0, perturbation=(plant._hand, wrench))
        records = run.pop_records()
    assert state.state == "disabled" and "velocity_limit" in state.latched
    codes = records["state"]
    assert codes[0] == 0 and codes[-1] == 2 and (codes == 1).any()  # running, stop, disabled
    assert records["latched"][-1] & telesar.FAULTS["velocity_limit"]
    braked = codes == 2
    np.testing.assert_array_equal(records["tau"][braked], 0.0)  # no torque: the brakes hold
    assert plant.brakes.all() and not plant.enabled
