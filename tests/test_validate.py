"""The core against MuJoCo on 1000 random states per model (telesar.validate)."""

from __future__ import annotations

import mujoco
import numpy as np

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
