"""The plant's actuators as torque motors (telesar.sim.actuators): a model whose joints are
driven by servos or geared motors runs the controller's torques exactly as the bundled
arm's unit motors do; what cannot be run so is refused by name."""

from __future__ import annotations

import re
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest

import telesar
from telesar.models import MODELS_DIR
from telesar.sim import MujocoArm

TAU = np.array([3.0, -2.0, 1.5, 2.5, 0.3, -0.2, 0.1])  # [N m] within every joint's bound
STEPS = 200  # control ticks


def _scene(tmp_path: Path, actuator) -> str:
    """The bundled scene with each ``<motor name=J joint=J ctrlrange="-L L"/>`` rewritten by
    ``actuator(J, L)``; the scene's path."""
    for f in ("scene.xml", "operator_arm.xml"):
        shutil.copy(MODELS_DIR / f, tmp_path / f)
    arm = (MODELS_DIR / "telesar_arm.xml").read_text()
    pattern = r'<motor name="(\w+)" joint="\1" ctrlrange="-(\d+) \2"/>'
    rewritten, n = re.subn(pattern, lambda m: actuator(m[1], float(m[2])), arm)
    assert n == 7
    (tmp_path / "telesar_arm.xml").write_text(rewritten)
    return str(tmp_path / "scene.xml")


def _run(plant: MujocoArm) -> np.ndarray:
    plant.reset(telesar.keyframe("fig4"))
    for _ in range(STEPS):
        plant.step(TAU)
    return plant.data.qpos.copy()


def test_servos_run_as_motors_of_their_force_range_and_say_so(tmp_path):
    position = lambda j, L: f'<position name="{j}" joint="{j}" kp="300" forcerange="-{L} {L}"/>'  # noqa: E731
    with pytest.warns(UserWarning, match="position servo") as record:
        plant = MujocoArm(xml=_scene(tmp_path, position))
    assert len(plant.actuation) == 7 and len(record) == 1  # said once, naming all seven
    line = "actuator 'elbow' (position servo) on joint 'elbow' runs as a torque motor, +-20 N m"
    assert line in map(str, plant.actuation)
    said = "7 position servos (shoulder_pitch +-40, shoulder_roll +-40, shoulder_yaw +-20"
    assert f"telesar_arm scene: {said}" in str(record[0].message)
    np.testing.assert_array_equal(plant.arm.torque_limits, MujocoArm().arm.torque_limits)
    # The same torques, the same motion, to the bit: the servo's target is never the torque.
    np.testing.assert_array_equal(_run(plant), _run(MujocoArm()))


def test_geared_motors_take_the_joint_torque(tmp_path):
    gear = lambda j, L: f'<motor name="{j}" joint="{j}" gear="4" ctrlrange="-{L / 4} {L / 4}"/>'  # noqa: E731
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a motor is only normalised, nothing to say
        plant = MujocoArm(xml=_scene(tmp_path, gear))
    assert plant.actuation == []
    np.testing.assert_array_equal(_run(plant), _run(MujocoArm()))


def test_a_joint_without_its_own_actuator_is_refused(tmp_path):
    swap = {"elbow": "wrist_roll", "wrist_roll": "elbow"}  # actuators out of joint order
    other = lambda j, L: f'<motor name="{j}" joint="{swap.get(j, j)}" ctrlrange="-20 20"/>'  # noqa: E731
    with pytest.raises(ValueError, match="actuator 'elbow' must drive joint 3 \\('elbow'\\)"):
        MujocoArm(xml=_scene(tmp_path, other))
