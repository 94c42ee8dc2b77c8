"""Shared fixtures: the bundled arm and seeded random arms, as (name, MjModel)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import telesar

from arm_factory import random_arm_xml  # tests/ is on pythonpath (pyproject.toml)

RANDOM_SEEDS = range(24)
MODEL_CASES = ["telesar_arm"] + [f"random_{seed}" for seed in RANDOM_SEEDS]


def mj_model_of(case: str) -> mujoco.MjModel:
    """The MjModel of a case name from MODEL_CASES."""
    if case == "telesar_arm":
        return mujoco.MjModel.from_xml_path(str(telesar.ARM_XML))
    return mujoco.MjModel.from_xml_string(random_arm_xml(int(case.removeprefix("random_"))))


def rotation_vector(R: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) [rad] of a rotation matrix, by MuJoCo's own quaternion functions."""
    quat, vec = np.zeros(4), np.zeros(3)
    mujoco.mju_mat2Quat(quat, np.asarray(R, dtype=float).reshape(9))
    mujoco.mju_quat2Vel(vec, quat, 1.0)
    return vec


@pytest.fixture(params=MODEL_CASES)
def model_case(request) -> tuple[str, mujoco.MjModel]:
    return request.param, mj_model_of(request.param)


@pytest.fixture
def arm() -> telesar.ArmModel:
    return telesar.load_arm()


@pytest.fixture(scope="session")
def reproduce_out(tmp_path_factory):
    """The folder ``telesar reproduce`` wrote (run once for the session: test_teleop and
    test_bilateral read it)."""
    import contextlib
    import io

    from telesar.cli import main

    out = tmp_path_factory.mktemp("reproduce")
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        assert main(["reproduce", "--out", str(out)]) == 0
    return out
