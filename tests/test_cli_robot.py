"""Which arm a command runs on (telesar.commands.robot): --robot, or --model with its tool site,
base and redundant joint."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest

from telesar.cli import build_parser, main
from telesar.commands.robot import robot_from_args
from telesar.models import SCENE_XML
from telesar.models.robots import Robot, robot


def _args(*argv: str):
    return build_parser().parse_args(["elbow", "--out", "unused", *argv])


def test_the_options_choose_the_robot():
    assert robot_from_args(_args()) == robot("telesar")
    right = robot_from_args(_args("--robot", "openarm-right"))
    assert (right.name, right.side, right.redundant_joint) == (
        "openarm-right", "right", "openarm_right_joint3"
    )  # fmt: skip
    changed = robot_from_args(_args("--robot", "telesar", "--redundant-joint", "elbow"))
    assert changed == dataclasses.replace(robot("telesar"), redundant_joint="elbow")
    mine = robot_from_args(_args("--model", str(SCENE_XML)))
    # A user's MJCF: its own redundant joint (<text name=telesar_redundant_joint>), its tool.
    assert mine == Robot(str(SCENE_XML), str(SCENE_XML), "shoulder_yaw", "tool")
    assert mine.master_frame == "hand"  # an arm of unknown size: hand onto hand


def test_choices_within_a_model_need_the_model(capsys):
    assert main(["elbow", "--out", "x", "--tool-site", "hand"]) == 2
    assert "--tool-site and --base choose within --model" in capsys.readouterr().err


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_a_users_mjcf_runs_the_elbow_experiment():
    """The bundled scene given as a user's file: the Fig. 4 keyframe, the named PD joint, the
    master's frame put hand onto hand; the swivel follows as on the bundled robot."""
    from telesar.experiments.teleop import run_elbow

    metrics = run_elbow("ours", "ideal", robot=Robot.from_model(SCENE_XML)).metrics
    assert metrics["robot"] == str(SCENE_XML)
    assert metrics["swivel_tracking_rms_rad"] <= np.radians(3.0)
    assert metrics["hand_position_drift_m"] <= 0.002


def test_a_model_without_what_the_experiment_needs_is_refused(tmp_path, capsys):
    bare = tmp_path / "arm.xml"
    bare.write_text(
        '<mujoco><worldbody><body name="a"><joint name="j" axis="0 0 1"/>'
        '<geom size="0.05" mass="1"/><site name="tool" pos="0.1 0 0"/></body></worldbody>'
        "</mujoco>"
    )
    assert main(["fig7", "--model", str(bare), "--out", str(tmp_path / "out")]) == 2
    assert "names no redundant joint" in capsys.readouterr().err
    argv = ["fig7", "--model", str(bare), "--redundant-joint", "j", "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    assert "ft_sensor" in capsys.readouterr().err


def test_openarms_published_servos_are_said_once_per_run(tmp_path):
    """A run on OpenArm prints one warning for its seven position servos, not seven."""
    argv = ["sim", "--robot", "openarm-left", "--duration", "0.02", "--headless", "--lockstep"]
    run = subprocess.run(
        [sys.executable, "-m", "telesar", *argv], capture_output=True, text=True, cwd=tmp_path
    )
    assert run.returncode == 0, run.stderr
    warned = [line for line in run.stderr.splitlines() if line.startswith("telesar: warning:")]
    assert len(warned) == 1 and "7 position servos (left_joint1_ctrl +-40" in warned[0]


def test_the_model_commands_take_a_robot_as_the_experiments_do(capsys, tmp_path):
    """info, validate and export-arm: --robot as on the experiments, or --model, not both."""
    assert main(["info", "--robot", "openarm-left"]) == 0
    assert capsys.readouterr().out.startswith("openarm-left: 7 hinge joints, tool site 'tool'")
    assert main(["validate", "--robot", "openarm-right", "--states", "20"]) == 0
    assert "FAIL" not in capsys.readouterr().out
    out = tmp_path / "openarm.txt"
    assert main(["export-arm", "--robot", "openarm-left", "--out", str(out)]) == 0
    assert main(["info", "--robot", "telesar", "--model", str(SCENE_XML)]) == 2
    assert "--robot and --model both name the arm" in capsys.readouterr().err
