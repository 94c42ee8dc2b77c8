"""The C++ core's argument checks (cpp/include/telesar/assert.hpp).

Debug builds and -DTELESAR_CHECKS arm TELESAR_ASSERT_* in the free functions
(std::invalid_argument naming the function, the argument, the size expected and
the size received); release builds compile them out. ImpedanceController::step and
SafetySupervisor::check always check sizes and take their fail-safe path.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import telesar

ROOT = Path(__file__).resolve().parents[1]
INCLUDE = ROOT / "cpp" / "include"
needs_compiler = pytest.mark.skipif(shutil.which("g++") is None, reason="needs a C++ compiler")


@pytest.fixture(scope="module")
def checks_run() -> subprocess.CompletedProcess:
    """telesar_core_checks (tests/cpp/core_checks.cpp on a release-optimised core with
    -DTELESAR_CHECKS, built with the wheel), run."""
    from cpp_programs import program

    return subprocess.run([str(program("telesar_core_checks"))], capture_output=True, text=True,
                          timeout=60)  # fmt: skip


@pytest.mark.slow
@needs_compiler
def test_free_functions_refuse_wrong_sizes_with_a_clear_message(checks_run):
    assert checks_run.returncode == 0, checks_run.stdout + checks_run.stderr
    caught = [line.removeprefix("caught ") for line in checks_run.stdout.splitlines()]
    for message in [
        "forward_kinematics: q must have size 7 (the model's dof), got 3",
        "forward_kinematics: data was built for a model of 5 joints, this model has 7"
        " (use ArmData(model))",
        "forward_motion: qdd must have size 7 (the model's dof), got 3",
        "tool_jacobian: data was built for a model of 5 joints, this model has 7"
        " (use ArmData(model))",
        "tool_jacobian_dot_qdot: qd must have size 7 (the model's dof), got 3",
        "rnea: qd must have size 7 (the model's dof), got 3",
        "rnea_from_kinematics: qdd must have size 7 (the model's dof), got 3",
        "gravity_torques: q must have size 7 (the model's dof), got 3",
        "crba: q must have size 7 (the model's dof), got 3",
        "crba_from_kinematics: data was built for a model of 5 joints, this model has 7"
        " (use ArmData(model))",
        "DampedInverse::solve: J must have 6 to 16 columns, got 5",
        "MomentumObserver::update: tau_applied must have size 7 (the model's dof), got 3",
        "MomentumObserver::update: the observer was built for a model of 7 joints,"
        " this model has 5",
        "estimate_external_wrench: qd must have size 7 (the model's dof), got 3",
        "set_reference: tau must have size 7 (the model's dof), got 3",
    ]:
        assert message in caught


@pytest.mark.slow
@needs_compiler
def test_step_and_check_fail_safe_on_wrong_sizes_and_nan_without_allocating(checks_run):
    out = checks_run.stdout
    assert checks_run.returncode == 0, out + checks_run.stderr
    assert "step: valid=1 wrong_q=1 wrong_qd_sensor=1 nan_q=1 recovers=1" in out
    # kControlledStop (1) on kNonFiniteTorque (2); then kDisabled (2) with kNonFiniteInput (1).
    assert "check tau(3): state=1 latched=2 value=3 limit=7 finite=1" in out
    assert "check q(3): state=2 latched=3 value=3 limit=7 zero=1" in out
    assert "tick allocations=0" in out
    assert "all checks passed" in out


@needs_compiler
@pytest.mark.parametrize(
    ("flags", "armed"),
    [(["-DNDEBUG"], 0), ([], 1), (["-DNDEBUG", "-DTELESAR_CHECKS"], 1)],
    ids=["release", "debug", "release+checks"],
)
def test_assertions_compiled_out_in_release_only(tmp_path, flags, armed):
    source = tmp_path / "armed.cpp"
    source.write_text(
        '#include <cstdio>\n#include "telesar/assert.hpp"\n'
        "int main() {\n"
        "  int evaluated = 0;\n"
        '  try { TELESAR_ASSERT(++evaluated < 0, "refused"); } catch (...) {}\n'
        '  std::printf("armed=%d evaluated=%d\\n", telesar::kChecksArmed, evaluated);\n'
        "}\n"
    )
    exe = tmp_path / "armed"
    build = ["g++", "-std=c++17", "-Wall", "-Wextra", "-Werror", *flags, f"-I{INCLUDE}"]
    subprocess.run([*build, str(source), "-o", str(exe)], check=True, capture_output=True)
    run = subprocess.run([str(exe)], capture_output=True, text=True, check=True)
    # Disarmed, the condition is compiled but never evaluated (no cost in the tick).
    assert run.stdout.strip() == f"armed={armed} evaluated={armed}"


@pytest.mark.parametrize(
    "call",
    [
        lambda arm, q, z: arm.tool_pose(q),
        lambda arm, q, z: arm.jacobian(q),
        lambda arm, q, z: arm.jacobian_dot_qdot(q, z),
        lambda arm, q, z: arm.inverse_dynamics(q, z, z, np.zeros(6)),
        lambda arm, q, z: arm.gravity_torques(q),
        lambda arm, q, z: arm.mass_matrix(q),
    ],
    ids=["tool_pose", "jacobian", "jacobian_dot_qdot", "inverse_dynamics", "gravity", "mass"],
)
def test_bindings_refuse_wrong_shapes_before_the_release_core(call):
    """The wheel's core is Release (checks compiled out): the bindings check first."""
    arm = telesar.load_arm()
    with pytest.raises(ValueError, match=r"^q must have shape \(7,\), got \(3,\)$"):
        call(arm, np.zeros(3), np.zeros(7))


def test_supervisor_nan_through_the_bindings_gives_zero_torque_and_the_fault():
    arm = telesar.load_arm()
    supervisor = telesar.SafetySupervisor(arm, 1e-3)
    q_nan = telesar.keyframe("fig4").copy()
    q_nan[4] = np.nan
    tau = supervisor.check(q_nan, np.zeros(7), np.zeros(7))
    assert supervisor.state == "disabled" and "non_finite_input" in supervisor.latched
    assert np.array_equal(tau, np.zeros(7))
