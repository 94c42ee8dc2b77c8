"""The C++ closed loop (telesar.sim.rollout) against the Python loop it replaces."""

from __future__ import annotations

import numpy as np
import pytest

import telesar
from telesar.experiments.fig5 import run_case
from telesar.sim import MujocoArm, rollout


@pytest.mark.parametrize(
    "axis, Bd, profile, observer",
    [("x", 7.5, "ideal", None), ("z", 30.0, "ideal", None), ("y", 7.5, "realistic", 50.0)],
)
def test_cpp_loop_reproduces_the_python_loop(axis, Bd, profile, observer):
    python = run_case(axis, Bd, profile, observer_gain=observer, engine="python")
    cpp = run_case(axis, Bd, profile, observer_gain=observer, engine="cpp")
    assert cpp.metrics["backend"] == "mujoco_cpp" and python.metrics["backend"] == "mujoco"
    # The same MuJoCo calls, sensor model and noise in the same order: the same numbers. With
    # encoders, the hand's tool velocity (numpy's matmul there, a C++ sum here, 1e-17 apart)
    # can flip one encoder count, a 1e-5 rad reading step that the loop damps to < 1e-9 m.
    tolerance = 1e-12 if profile == "ideal" else 1e-8  # [m]
    np.testing.assert_array_equal(cpp.t, python.t)
    np.testing.assert_allclose(cpp.x_measured, python.x_measured, rtol=0, atol=tolerance)
    np.testing.assert_allclose(cpp.off_axis, python.off_axis, rtol=0, atol=tolerance)
    assert cpp.metrics["overshoot_measured"] == pytest.approx(
        python.metrics["overshoot_measured"], abs=1e-6
    )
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


def test_the_loop_advances_mujoco_in_place():
    plant = MujocoArm("ideal")
    q0 = telesar.keyframe("fig4")
    plant.reset(q0)
    ctrl = telesar.ImpedanceController(plant.arm, wrist_sensor=plant.wrist_sensor)
    loop = rollout.rollout(plant, 300)
    ticks = loop.run_until(ctrl, plant.arm.tool_pose(q0), 0.25)
    assert ticks == 250 and loop.time == pytest.approx(0.25) and plant.time == pytest.approx(0.25)
    assert loop.noise_used == 250
    with pytest.raises(RuntimeError, match="noise table"):
        loop.run_until(ctrl, plant.arm.tool_pose(q0), 0.5)
    # Held at the target: the tool stays where it was.
    np.testing.assert_allclose(plant.tool_position(), plant.arm.tool_pose(q0)[:3, 3], atol=1e-4)
