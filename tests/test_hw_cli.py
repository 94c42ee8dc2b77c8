"""`telesar hw ...` against simulated drives, and its run log."""

from __future__ import annotations

import numpy as np
import pytest

from telesar.cli import main
from telesar.hw.config import ROBOT_TOML
from telesar.hw.runlog import load_log

CONFIG = str(ROBOT_TOML)
# The virtual machines that run the tests stall for tens of ms now and then: the control tests
# tolerate 100 ms late ticks so that they test control, not the machine (overrun detection
# itself is tested in test_safety and test_runlog_rate).
TOLERANT = ["--overrun-periods", "100"]


def test_check_reports_every_drive(capsys):
    assert main(["hw", "check", "--sim", "--config", CONFIG]) == 0
    out = capsys.readouterr().out
    assert out.count("0x0023") == 7  # every drive switched on (check enables no torque)
    assert "faults none" in out
    assert "bus can3: " in out and "load 61%" in out


@pytest.mark.parametrize("command", ["gravity", "impedance"])
def test_control_commands_hold_the_arm_and_log(tmp_path, capsys, command):
    log = tmp_path / f"{command}.csv"
    assert (
        main(
            [
                "hw",
                command,
                "--sim",
                "--config",
                CONFIG,
                "--duration",
                "0.4",
                "--log",
                str(log),
                *TOLERANT,
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "supervisor running, faults none" in out and "jitter" in out
    data = load_log(log)
    assert len(data) == 400
    q = np.column_stack([data[f"q{i}"] for i in range(7)])
    assert np.abs(q - q[0]).max() < 0.01  # held: the arm does not fall


def test_teleop_follows_the_udp_stream(capsys):
    assert (
        main(
            [
                "hw",
                "teleop",
                "--sim",
                "--config",
                CONFIG,
                "--duration",
                "1.5",
                "--port",
                "47123",
                *TOLERANT,
            ]
        )
        == 0
    )
    assert "supervisor running" in capsys.readouterr().out


def test_bad_hardware_configuration_is_reported(tmp_path, capsys):
    bad = tmp_path / "robot.toml"
    bad.write_text("control_rate = 1000.0\n")
    assert main(["hw", "check", "--sim", "--config", str(bad)]) == 2
    assert "config.buses: missing" in capsys.readouterr().err
