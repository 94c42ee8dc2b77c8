"""The telesar command line."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

import telesar
from telesar.cli import main


def test_info_prints_joints_limits_and_tool_pose(capsys):
    assert main(["info"]) == 0
    out = capsys.readouterr().out
    for name in telesar.load_arm().joint_names:
        assert name in out
    assert "tool pose at keyframe 'fig4': position [m] [ 0.36 -0.2   1.1 ]" in out
    assert "145.0" in out  # elbow flexion limit [deg]


def test_validate_passes_on_the_bundled_arm(capsys):
    assert main(["validate", "--states", "200", "--seed", "3"]) == 0
    out = capsys.readouterr().out
    assert "200 random states" in out and "FAIL" not in out
    assert "mass_matrix" in out


def test_bad_model_is_reported_not_raised(capsys, tmp_path):
    assert main(["info", "--model", str(tmp_path / "missing.xml")]) == 2
    assert "telesar info:" in capsys.readouterr().err
    assert main(["info", "--tool-site", "nope"]) == 2
    assert "unknown site 'nope'" in capsys.readouterr().err
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    assert main(["fig7", "--out", str(blocker / "sub"), "--profile", "ideal"]) == 2
    assert "telesar fig7:" in capsys.readouterr().err


def test_console_entry_point_runs():
    run = subprocess.run([sys.executable, "-m", "telesar", "info"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "shoulder_yaw" in run.stdout


def test_export_arm_writes_a_file_the_core_reads(tmp_path, capsys):
    path = tmp_path / "arm.txt"
    assert main(["export-arm", "--out", str(path)]) == 0
    arm, other = telesar.load_arm(), telesar.ArmModel.load(path)
    q = telesar.keyframe("fig4")
    np.testing.assert_array_equal(other.tool_pose(q), arm.tool_pose(q))
    assert "wrote" in capsys.readouterr().out
