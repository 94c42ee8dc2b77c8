"""The core against MuJoCo on 1000 random states per model (telesar.validate)."""

from __future__ import annotations

import subprocess
import sys

import mujoco
import numpy as np
import pytest

import telesar
from telesar.validate import QUANTITIES, compare_with_mujoco

from arm_factory import random_arm_xml
from conftest import RANDOM_SEEDS

TOLERANCE = 1e-9  # relative


def test_every_quantity_agrees_with_mujoco(model_case):
    name, model = model_case
    errors = compare_with_mujoco(model, n_states=1000, seed=7)
    assert set(errors) == set(QUANTITIES)
    bad = {k: v for k, v in errors.items() if not v <= TOLERANCE}
    assert not bad, f"{name}: {bad}"


def test_comparison_detects_a_wrong_model():
    # A core built from a slightly different arm must fail the comparison.
    model = mujoco.MjModel.from_xml_path(str(telesar.ARM_XML))
    perturbed = mujoco.MjModel.from_xml_path(str(telesar.ARM_XML))
    perturbed.body_mass[5] *= 1.001
    perturbed.body_pos[5, 2] += 1e-6
    arm = telesar.ArmModel.from_mujoco(perturbed)
    errors = compare_with_mujoco(model, n_states=20, seed=1, arm=arm)
    for quantity in QUANTITIES:
        if quantity != "tool_rotation":
            assert errors[quantity] > 1e-8, quantity


def test_random_arms_cover_every_feature():
    # The generator must exercise what the builder supports.
    seen = {
        "two_hinges_in_a_body": 0,
        "tool_before_last_joint": 0,
        "joint_ref": 0,
        "welded_body": 0,
        "fullinertia": 0,
        "unlimited_joint": 0,
        "nine_joints": 0,
        "three_joints": 0,
    }
    for seed in RANDOM_SEEDS:
        xml = random_arm_xml(seed)
        model = mujoco.MjModel.from_xml_string(xml)
        arm = telesar.ArmModel.from_mujoco(model)
        seen["two_hinges_in_a_body"] += bool(np.any(model.body_jntnum > 1))
        seen["tool_before_last_joint"] += arm.tool_link < arm.dof - 1
        seen["joint_ref"] += bool(np.any(model.qpos0 != 0))
        seen["welded_body"] += bool(np.any(model.body_jntnum[1:] == 0))
        seen["fullinertia"] += "fullinertia" in xml
        seen["unlimited_joint"] += bool(np.any(~np.isfinite(arm.lower_limits)))
        seen["nine_joints"] += arm.dof == 9
        seen["three_joints"] += arm.dof == 3
        assert np.linalg.norm(model.opt.gravity - [0, 0, -9.81]) > 0.1
    assert all(seen.values()), seen


@pytest.mark.parametrize("n_states", [0, -3, 2.5, True])
def test_no_states_is_refused(n_states):
    model = mujoco.MjModel.from_xml_path(str(telesar.ARM_XML))
    with pytest.raises(ValueError, match=f"n_states must be an integer >= 1, got {n_states!r}"):
        compare_with_mujoco(model, n_states=n_states)


def test_cli_refuses_zero_states():
    run = subprocess.run(
        [sys.executable, "-m", "telesar", "validate", "--states", "0"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert run.returncode == 2
    assert "telesar validate" in run.stderr and ">= 1, got" in run.stderr and "0" in run.stderr
    assert "FAIL" not in run.stdout and "random states" not in run.stdout


@pytest.mark.parametrize(
    ("edit", "refused"),
    [
        (('<joint name="j2"', '<joint name="j2" stiffness="40" springref="15"'), "has a spring"),
        (('<body name="b3"', '<body name="b3" gravcomp="0.7"'), "has gravcomp 0.7"),
    ],
)
def test_passive_forces_are_in_the_reference(edit, refused):
    # A core without the spring / gravcomp is refused, and fails against that model: the
    # reference is qfrc_bias minus them (mj_rne alone would pass it at 1e-15).
    plain_xml = random_arm_xml(3)
    model = mujoco.MjModel.from_xml_string(plain_xml.replace(*edit))
    with pytest.raises(ValueError, match=refused):
        compare_with_mujoco(model, n_states=5)
    arm = telesar.ArmModel.from_mujoco(mujoco.MjModel.from_xml_string(plain_xml))
    errors = compare_with_mujoco(model, n_states=50, seed=2, arm=arm)
    for quantity in ("inverse_dynamics_rne", "inverse_dynamics_inverse", "gravity_torques"):
        assert errors[quantity] > 1e-3, quantity
    # mj_rne less qfrc_spring and qfrc_gravcomp is what mj_inverse subtracts too.
    assert abs(errors["inverse_dynamics_rne"] - errors["inverse_dynamics_inverse"]) <= 1e-9
    for quantity in ("tool_position", "jacobian", "mass_matrix"):
        assert errors[quantity] <= TOLERANCE, quantity
