"""The C++ closed loop (telesar.sim.rollout) against the Python loop it replaces."""

from __future__ import annotations

import numpy as np
import pytest

import telesar
from telesar.experiments.fig5 import run_case
from telesar.sim import MujocoArm, PushingHand, rollout


def _at_fig4(ticks: int):
    """(plant at the Fig. 4 posture, q0, impedance controller, C++ loop of ``ticks``)."""
    plant = MujocoArm("ideal")
    q0 = telesar.keyframe("fig4")
    plant.reset(q0)
    ctrl = telesar.ImpedanceController(plant.arm, wrist_sensor=plant.wrist_sensor)
    return plant, q0, ctrl, rollout.rollout(plant, ticks)


@pytest.mark.parametrize(
    "axis, Bd, profile, observer",
    [("x", 7.5, "ideal", None), ("z", 30.0, "ideal", None), ("y", 7.5, "realistic", 50.0)],
)
def test_cpp_loop_reproduces_the_python_loop(axis, Bd, profile, observer):
    python = run_case(axis, Bd, profile, observer_gain=observer, engine="python")
    cpp = run_case(axis, Bd, profile, observer_gain=observer, engine="cpp")
    assert cpp.metrics["backend"] == "mujoco_cpp" and python.metrics["backend"] == "mujoco"
    # The same MuJoCo calls, sensor model, noise, tick and arithmetic in the same order: the
    # same numbers, bit for bit, encoders and all.
    np.testing.assert_array_equal(cpp.t, python.t)
    np.testing.assert_array_equal(cpp.x_measured, python.x_measured)
    np.testing.assert_array_equal(cpp.off_axis, python.off_axis)
    for name in ("overshoot_measured", "rms_error_vs_theory", "safety"):
        assert cpp.metrics[name] == python.metrics[name], name
    assert cpp.saturated_ticks == python.saturated_ticks


def test_engines_are_chosen_and_checked():
    assert rollout.supports(MujocoArm("ideal")) and rollout.supports(MujocoArm("realistic"))
    stopped = MujocoArm("ideal")
    stopped.brake()
    assert not rollout.supports(stopped)
    with pytest.raises(ValueError, match="drives enabled"):
        rollout.rollout(stopped, 10)
    with pytest.raises(ValueError, match="unknown engine"):
        run_case("y", 30.0, "ideal", engine="gpu")


def test_a_diverged_state_stops_the_cpp_loop():
    plant = MujocoArm("ideal")
    plant.reset(telesar.keyframe("fig4"))
    ctrl = telesar.ImpedanceController(plant.arm, wrist_sensor=plant.wrist_sensor)
    loop = rollout.rollout(plant, 1000)
    plant.data.qvel[1] = np.nan
    with pytest.raises(RuntimeError, match="diverged"):
        loop.run_until(ctrl, plant.arm.tool_pose(telesar.keyframe("fig4")), 0.1)


@pytest.mark.parametrize("integrator", ["mjINT_EULER", "mjINT_IMPLICITFAST", "mjINT_RK4"])
def test_every_integrator_steps_as_mj_step(integrator):
    import mujoco

    from telesar.sim import ClosedLoop

    q0 = telesar.keyframe("fig4")
    plants = []
    for _ in range(2):
        plant = MujocoArm("ideal")
        plant.model.opt.integrator = getattr(mujoco.mjtIntegrator, integrator)
        plant.reset(q0, np.full(7, 0.3))
        plants.append(plant)
    python, cpp = plants
    X0 = python.arm.tool_pose(q0)
    loop = ClosedLoop(python, telesar.ImpedanceController(python.arm))
    for _ in range(100):
        loop.tick(X0)
    ctrl = telesar.ImpedanceController(cpp.arm, wrist_sensor=cpp.wrist_sensor)
    assert rollout.rollout(cpp, 100).run_until(ctrl, X0, 0.1) == 100
    assert cpp.time == python.time
    np.testing.assert_array_equal(cpp.data.qpos, python.data.qpos)
    np.testing.assert_array_equal(cpp.data.qvel, python.data.qvel)


def test_the_snapshot_is_the_state_at_the_last_read():
    plant = MujocoArm("ideal")
    q0 = telesar.keyframe("fig4")
    plant.reset(q0, np.full(7, 0.2))
    idle = plant.snapshot()
    assert (idle.t, idle.ticks) == (0.0, 0)
    np.testing.assert_array_equal(idle.q, q0)
    np.testing.assert_allclose(idle.X_WT, plant.arm.tool_pose(q0), atol=1e-12)
    ctrl = telesar.ImpedanceController(plant.arm, wrist_sensor=plant.wrist_sensor)
    loop = rollout.rollout(plant, 50)
    assert loop.snapshot().ticks == 0 and loop.snapshot().t == 0.0
    loop.run_until(ctrl, plant.arm.tool_pose(q0), 0.05)
    last = loop.snapshot()  # the read of tick 49, at t = 49 ms
    assert last.ticks == 49 and last.t == pytest.approx(0.049, abs=1e-12)
    np.testing.assert_allclose(last.X_WT, plant.arm.tool_pose(last.q), atol=1e-9)
    assert plant.snapshot().t == plant.time and not np.array_equal(plant.snapshot().q, last.q)


def test_the_loop_advances_mujoco_in_place():
    plant, q0, ctrl, loop = _at_fig4(300)
    ticks = loop.run_until(ctrl, plant.arm.tool_pose(q0), 0.25)
    assert ticks == 250 and loop.time == pytest.approx(0.25) and plant.time == pytest.approx(0.25)
    assert loop.noise_used == 250
    with pytest.raises(RuntimeError, match="noise table"):
        loop.run_until(ctrl, plant.arm.tool_pose(q0), 0.5)
    # Held at the target: the tool stays where it was.
    np.testing.assert_allclose(plant.tool_position(), plant.arm.tool_pose(q0)[:3, 3], atol=1e-4)


def test_a_target_that_is_not_a_pose_is_refused_before_any_tick():
    # As ImpedanceController.step: a scaled rotation is no pose (it used to run silently).
    plant, q0, ctrl, loop = _at_fig4(100)
    X_WT0 = plant.arm.tool_pose(q0)
    X_WT0[:3, :3] *= 2.0
    hand = PushingHand([1.0, 0, 0], X_WT0[:3, 3])
    with pytest.raises(ValueError, match="^X_WT0 must hold a rotation matrix$"):
        loop.run_until(ctrl, X_WT0, 0.05)
    with pytest.raises(ValueError, match="^X_WT0 must hold a rotation matrix$"):
        loop.push(ctrl, X_WT0, hand, 0.05, 0.1)
    assert loop.time == 0.0 and loop.noise_used == 0 and plant.time == 0.0


@pytest.mark.parametrize(
    "scenario, profile, variant, duration",
    [
        ("fig7", "ideal", "ours", 3.0),
        ("elbow", "ideal", "paper", 3.5),
        ("fig7", "ideal", "pseudo_inverse", 2.0),
        ("elbow", "realistic", "ours", 3.5),
    ],
)
def test_cpp_teleop_loop_reproduces_the_python_loop(scenario, profile, variant, duration):
    from telesar.experiments.teleop import VARIANTS
    from telesar.teleop import session
    from telesar.teleop.operator import scripted

    strategy, mapping, gain = VARIANTS[variant]
    runs = {
        engine: session.run(
            scripted(scenario),
            profile,
            strategy,
            mapping,
            observer_gain=gain,
            duration=duration,
            engine=engine,
        )  # fmt: skip
        for engine in ("python", "cpp")
    }
    (python, python_loop), (cpp, cpp_loop) = runs["python"], runs["cpp"]
    a, b = python.arrays(), cpp.arrays()
    assert a.keys() == b.keys() and abs(len(a["t"]) - duration / 1e-3) <= 1
    # The same C++ pieces (TeleopTick, controller, sensor model), the same MuJoCo calls and the
    # same master and sensor draws in the same order: the same numbers, bit for bit, in both
    # profiles (unlike Fig. 5, no hand force is computed by numpy on one side and C++ on the
    # other; measured difference 0 in the realistic profile too).
    for key in a:
        np.testing.assert_array_equal(b[key], a[key], err_msg=key)
    assert cpp_loop.ticks == python_loop.ticks == len(a["t"])
    assert cpp_loop.saturated_ticks == python_loop.saturated_ticks
    assert cpp_loop.safety == python_loop.safety  # one supervisor's tick, the same counts
    assert cpp_loop.real_time_factor > 0


def test_teleop_engines_are_chosen_and_checked():
    from telesar.teleop import session
    from telesar.teleop.operator import scripted

    motion = scripted("fig7")
    with pytest.raises(ValueError, match="unknown engine"):
        session.run(motion, engine="gpu")
    with pytest.raises(ValueError, match="robot_config"):
        session.run(motion, engine="cpp", robot_config=object())
    log, _ = session.run(motion, duration=0.05)  # auto: the C++ loop, arrays
    assert isinstance(log.t, np.ndarray) and log.arrays()["q"].shape == (50, 7)


def test_teleop_tables_must_cover_the_run():
    from telesar.teleop import master_side, session
    from telesar.teleop.elbow_sensor import ElbowAccelerometer, SwivelEstimator
    from telesar.teleop.mapping import slave_geometry
    from telesar.teleop.master import MasterArm
    from telesar.teleop.operator import operator_geometry, scripted

    plant = MujocoArm("ideal")
    q0 = telesar.keyframe("fig4")
    plant.reset(q0)
    ctrl = telesar.ImpedanceController(plant.arm, wrist_sensor=plant.wrist_sensor)
    motion = scripted("fig7")
    sensor = ElbowAccelerometer(motion)
    tick = session._teleop_tick(
        plant, MasterArm(), sensor, SwivelEstimator(operator_geometry()), None, q0, "shoulder_yaw"
    )
    side = master_side.master_side(motion, 0.1, plant.model.opt.timestep, plant.substeps, 0)
    assert len(side.t) == 100 and len(side.f_S) == 10 and side.sensor_period == sensor.period
    geometry = slave_geometry().core
    with pytest.raises(RuntimeError, match="master's table"):
        rollout.teleop(plant, ctrl, tick, geometry, 0.2, q0, side.X_M, side.f_S)
    with pytest.raises(RuntimeError, match="accelerometer's table"):
        rollout.teleop(plant, ctrl, tick, geometry, 0.3, q0, np.tile(np.eye(4), (300, 1, 1)), [])
