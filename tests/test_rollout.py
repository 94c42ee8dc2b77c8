"""The C++ closed loop (telesar.sim.rollout) against the Python loop it replaces."""

from __future__ import annotations

import numpy as np
import pytest

import telesar
from telesar.experiments.fig5 import run_case
from telesar.sim import MujocoArm, rollout


@pytest.mark.parametrize("axis, Bd", [("x", 7.5), ("z", 30.0)])
def test_cpp_loop_reproduces_the_python_loop_exactly(axis, Bd):
    python = run_case(axis, Bd, "ideal", engine="python")
    cpp = run_case(axis, Bd, "ideal", engine="cpp")
    assert cpp.metrics["backend"] == "mujoco_cpp" and python.metrics["backend"] == "mujoco"
    # The same MuJoCo calls in the same order: the same numbers.
    np.testing.assert_array_equal(cpp.t, python.t)
    np.testing.assert_allclose(cpp.x_measured, python.x_measured, rtol=0, atol=1e-12)
    np.testing.assert_allclose(cpp.off_axis, python.off_axis, rtol=0, atol=1e-12)
    assert cpp.metrics["overshoot_measured"] == pytest.approx(
        python.metrics["overshoot_measured"], abs=1e-12
    )
    assert cpp.saturated_ticks == python.saturated_ticks


def test_auto_engine_picks_cpp_only_for_exact_sensors():
    assert rollout.supports(MujocoArm("ideal"))
    assert not rollout.supports(MujocoArm("realistic"))
    assert run_case("y", 30.0, "realistic").metrics["backend"] == "mujoco"
    with pytest.raises(ValueError, match="exact sensors"):
        run_case("y", 30.0, "realistic", engine="cpp")
    with pytest.raises(ValueError, match="unknown engine"):
        run_case("y", 30.0, "ideal", engine="gpu")


def test_a_diverged_state_stops_the_cpp_loop():
    plant = MujocoArm("ideal")
    plant.reset(telesar.keyframe("fig4"))
    ctrl = telesar.ImpedanceController(plant.arm, wrist_sensor=plant.wrist_sensor)
    loop = rollout.rollout(plant)
    plant.data.qvel[1] = np.nan
    with pytest.raises(RuntimeError, match="diverged"):
        loop.run_until(ctrl, plant.arm.tool_pose(telesar.keyframe("fig4")), 0.1)


def test_the_loop_advances_mujoco_in_place():
    plant = MujocoArm("ideal")
    q0 = telesar.keyframe("fig4")
    plant.reset(q0)
    ctrl = telesar.ImpedanceController(plant.arm, wrist_sensor=plant.wrist_sensor)
    loop = rollout.rollout(plant)
    ticks = loop.run_until(ctrl, plant.arm.tool_pose(q0), 0.25)
    assert ticks == 250 and loop.time == pytest.approx(0.25) and plant.time == pytest.approx(0.25)
    # Held at the target: the tool stays where it was.
    np.testing.assert_allclose(plant.tool_position(), plant.arm.tool_pose(q0)[:3, 3], atol=1e-4)
