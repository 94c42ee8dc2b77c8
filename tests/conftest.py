"""Shared fixtures: the bundled arm and seeded random arms, as (name, MjModel)."""

from __future__ import annotations

import sys
from pathlib import Path

import mujoco
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import telesar  # noqa: E402

from arm_factory import random_arm_xml  # noqa: E402

RANDOM_SEEDS = range(24)
MODEL_CASES = ["telesar_arm"] + [f"random_{seed}" for seed in RANDOM_SEEDS]


def mj_model_of(case: str) -> mujoco.MjModel:
    """The MjModel of a case name from MODEL_CASES."""
    if case == "telesar_arm":
        return mujoco.MjModel.from_xml_path(str(telesar.ARM_XML))
    return mujoco.MjModel.from_xml_string(random_arm_xml(int(case.removeprefix("random_"))))


@pytest.fixture(params=MODEL_CASES)
def model_case(request) -> tuple[str, mujoco.MjModel]:
    return request.param, mj_model_of(request.param)


@pytest.fixture
def arm() -> telesar.ArmModel:
    return telesar.load_arm()
