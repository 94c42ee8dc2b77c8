"""`telesar hw ...` against simulated drives (lockstep), and its run log."""

from __future__ import annotations

import datetime
import os
import signal

import numpy as np
import pytest

import telesar.commands.hw as cli
from telesar.cli import build_parser, main
from telesar.hw.config import ROBOT_TOML
from telesar.hw.runlog import load_log

CONFIG = str(ROBOT_TOML)


HOSTS = pytest.mark.parametrize("host", ["cpp", "python"])


@HOSTS
def test_check_reports_every_drive(capsys, host):
    assert main(["hw", "check", "--sim", "--config", CONFIG, "--host", host]) == 0
    out = capsys.readouterr().out
    assert out.count("0x0233 (SWITCHED ON)") == 7  # check enables no torque
    assert "faults none" in out
    assert "bus can3: " in out and "load 62%" in out
    # What the host decoded of the drives: the Fig. 4 posture (elbow at 90 degrees).
    assert "elbow               4  can1    1.5708" in out
    assert ("check (C++ host): 50 cycles" in out) == (host == "cpp")
    assert "0 malformed, 0 unexpected" in out or host == "python"


@HOSTS
@pytest.mark.parametrize("command", ["gravity", "impedance"])
def test_control_commands_hold_the_arm_and_log(tmp_path, capsys, command, host):
    log = tmp_path / f"{command}.csv"
    argv = ["hw", command, "--sim", "--config", CONFIG, "--duration", "0.4", "--log", str(log)]
    argv += ["--host", host]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "supervisor running, faults none" in out and "400 ticks" in out
    assert ("(C++ host)" in out) == (host == "cpp")
    header = log.read_text().splitlines()[:4]
    assert header[0].startswith(f"# telesar 0.1.0 hw {command} sim=lockstep")
    assert "control_rate 1000 Hz" in header[1] and "force_transient=280" in header[2]
    start = datetime.datetime.fromisoformat(header[3].removeprefix("# start "))
    assert start.utcoffset() == datetime.timedelta(0)  # when the run began, UTC
    data = load_log(log)
    assert len(data) == 400 and set(data["state"]) == {0}
    # The C++ host's first tick uses the CanArm's reading of the enabling cycle: age 1.
    assert data["sensor_age"][1:].max() == 0 and data["feedback_age"].max() <= 1
    q = np.column_stack([data[f"q{i}"] for i in range(7)])
    assert np.abs(q - q[0]).max() < 0.01  # held: the arm does not fall
    # A second run does not overwrite the log unless told to.
    assert main(argv) == 2 and "exists" in capsys.readouterr().err
    assert main([*argv, "--overwrite"]) == 0


@HOSTS
def test_a_stop_is_printed_and_the_held_arm_logged(tmp_path, capsys, host):
    log = tmp_path / "stop.csv"
    argv = ["hw", "impedance", "--sim", "--duration", "1.0", "--log", str(log), "--host", host]

    def drill(k, arm, rig, loop):
        if k == 100:
            rig.emergency("elbow")

    assert cli.run(build_parser().parse_args(argv), drill) == 1
    out = capsys.readouterr().out
    assert "tick 100 (0.100 s): emergency\n  elbow: EMCY 0x2310 (Current)" in out
    assert "supervisor disabled" in out
    data = load_log(log)
    assert len(data) == 1000  # logged to the end, braked
    assert data["state"][99] == 0 and data["state"][100] == 1 and data["state"][-1] == 2
    tool = np.column_stack([data["p_WT_x"], data["p_WT_y"], data["p_WT_z"]])
    assert np.abs(tool[-300:] - tool[-1]).max() < 5e-3


@HOSTS
def test_ctrl_c_stops_the_arm_and_ends_with_the_summary(capsys, host):
    argv = ["hw", "gravity", "--sim", "--duration", "5.0", "--host", host]

    def drill(k, arm, rig, loop):
        if k == 200:
            os.kill(os.getpid(), signal.SIGINT)

    assert cli.run(build_parser().parse_args(argv), drill) == 1
    out = capsys.readouterr().out
    # The signal lands after the drill: the Python loop sees it at the next tick, the C++ host
    # at this tick's post (before the tick runs).
    tick = 200 if host == "cpp" else 201
    assert f"tick {tick} (0.{tick} s): stop_requested" in out
    ticks = int(out.split("gravity")[-1].split(": ")[1].split(" ticks")[0])
    assert 700 <= ticks < 800  # the 0.5 s controlled stop, braked, then the end
    assert "supervisor disabled" in out


@HOSTS
def test_teleop_follows_the_udp_stream(capsys, host):
    argv = ["hw", "teleop", "--sim", "--config", CONFIG, "--duration", "1.5", "--host", host]
    argv += ["--port", "0"]  # any free port: suites running side by side never collide
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "supervisor running" in out
    assert "master stream: accepted 1500, rejected none, resynchronised 0" in out


def test_bad_hardware_configuration_is_reported(tmp_path, capsys):
    bad = tmp_path / "robot.toml"
    bad.write_text("control_rate = 1000.0\n")
    assert main(["hw", "check", "--sim", "--config", str(bad)]) == 2
    assert "config.buses: missing" in capsys.readouterr().err


def test_no_adapter_names_what_was_tried_and_what_to_do(capsys):
    # A channel no machine has: SocketCAN missing (errno 97) or the device missing (19).
    argv = ["hw", "check", "--channel", "telesar_none0", "--config", CONFIG]
    for host in ("cpp", "python"):
        assert main([*argv, "--host", host]) == 2
        err = capsys.readouterr().err
        assert err.startswith(
            "telesar hw: bus can0: cannot open CAN interface 'socketcan', channel 'telesar_none0': "
        )
        assert "--sim runs simulated drives; --interface and --channel choose another" in err
        assert "Traceback" not in err and len(err.splitlines()) == 2


def test_an_unknown_interface_is_an_argparse_error(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["hw", "gravity", "--interface", "no_such_interface", "--host", "python"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "argument --interface: expected a python-can interface (canalystii, " in err
    assert "socketcan, " in err and "got 'no_such_interface'" in err


def test_a_bus_that_fails_to_open_closes_those_opened(monkeypatch):
    import can

    from telesar import load_arm
    from telesar.hw.can_arm import BusUnavailable, open_buses
    from telesar.hw.config import load_config

    opened, real = [], can.Bus

    def bus(interface, channel, bitrate):
        if channel == "can1":
            raise OSError(19, "No such device")
        opened.append(real(interface="virtual", channel=f"test_{channel}"))
        return opened[-1]

    monkeypatch.setattr(can, "Bus", bus)
    expected = r"bus can1: .*'can1': \[Errno 19\] No such device \(is the adapter plugged in"
    with pytest.raises(BusUnavailable, match=expected + r".*ip link set can1 up"):
        open_buses(load_config(CONFIG, load_arm()))
    assert len(opened) == 1 and opened[0]._is_shutdown


@pytest.mark.parametrize("option", ["--duration=1", "--log=check.csv", "--cpu=0"])
def test_check_refuses_the_options_it_would_ignore(capsys, option):
    with pytest.raises(SystemExit) as exit_:
        main(["hw", "check", "--sim", option])
    assert exit_.value.code == 2
    assert f"unrecognized arguments: {option}" in capsys.readouterr().err
