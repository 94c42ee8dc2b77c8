"""OpenArm's configuration (Damiao buses in the robot TOML), CAN FD frames, `telesar hw --sim`."""

from __future__ import annotations

import os
import socket

import can
import numpy as np
import pytest

from telesar.cli import main
from telesar.hw.config import ROBOT_TOML, load_config, robot_name
from telesar.hw.fdbus import FdBus, pack_fd_frame, pack_frame, unpack_fd_frame
from telesar.hw.runlog import load_log
from telesar.models.robots import robot
from telesar.sim.robot import robot_plant

OPENARM = ROBOT_TOML.parent / "openarm.toml"
TEXT = OPENARM.read_text()
# The published position servos run as torque motors: the plant says so, in one line.
SERVOS = pytest.mark.filterwarnings("ignore:openarm_v20.*run as torque motors:UserWarning")


@pytest.fixture(scope="module")
def arm():
    with pytest.warns(UserWarning, match="position servo"):
        return robot_plant(robot("openarm-left")).arm


def load(tmp_path, arm, text: str):
    path = tmp_path / "robot.toml"
    path.write_text(text)
    return load_config(path, arm)


def test_the_openarm_configuration(arm):
    assert robot_name(OPENARM) == "openarm-left" and robot_name(ROBOT_TOML) == "telesar"
    config = load_config(OPENARM, arm)
    bus = config.buses["can0"]
    assert (config.protocol, bus.fd, bus.bitrate, bus.data_bitrate) == ("damiao", True, 1e6, 5e6)
    assert bus.load == pytest.approx(0.7924, abs=1e-4)  # 7 motors, 1 kHz, CAN FD 1/5 Mbit/s
    assert [j.motor for j in config.joints] == ["DM-J8009-2EC"] * 2 + ["DM-J4340-2EC"] * 2 + [
        "DM-J4310-2EC"
    ] * 3
    assert [(j.can_id, j.master_id) for j in config.joints] == [(k, 0x10 + k) for k in range(1, 8)]
    assert all(j.timeout == 0.01 for j in config.joints)
    assert load_config(ROBOT_TOML, robot_plant(robot("telesar")).arm).protocol == "cia402"


JOINT1 = 'motor = "DM-J8009-2EC"\ncan_id = 0x01\nmaster_id = 0x11'


@pytest.mark.parametrize(
    ("old", "new", "error"),
    [
        ('robot = "openarm-left"', 'robot = "openarm-middle"', "config.robot: must be one of"),
        (JOINT1, JOINT1.replace("DM-J8009-2EC", "DM-J9999"), "joints[0] (openarm_left_joint1)"
         ".motor: must be one of ['DM-J4310-2EC', 'DM-J4340-2EC', 'DM-J8009-2EC']"),
        (JOINT1, JOINT1.replace("DM-J8009-2EC", "DM-J4340-2EC"), "the model's torque limit of 40 "
         "N m exceeds the DM-J4340-2EC's T_MAX 28 N m"),
        ("can_id = 0x02", "can_id = 0x01", "joint openarm_left_joint2: can_id 0x01 is also joint "
         "openarm_left_joint1's on can0"),
        ("master_id = 0x12", "master_id = 0x11", "master_id 0x011 is also joint "
         "openarm_left_joint1's"),
        ("master_id = 0x12", "master_id = 0x103", "ends in can_id 0x03 of joint "
         "openarm_left_joint3"),
        ("fd = true\ndata_bitrate = 5000000", "fd = false", "buses.can0: worst-case load 189% "
         "exceeds max_load 100% (7 Damiao motor(s) at 1000 Hz, 1000000 bit/s): at most 3 motor(s) "
         "fit this bus; split them over more buses, lower control_rate to 529 Hz, or CAN FD "
         "(fd = true, data_bitrate = 5000000)"),
        ("data_bitrate = 5000000", "data_bitrate = 6000000", "buses.can0.data_bitrate: must be a "
         "Damiao CAN FD data rate"),
        (JOINT1, JOINT1 + "\nnode_id = 1", "joints[0] (openarm_left_joint1).node_id: a cia402 key, "
         "and bus 'can0' is protocol = 'damiao'"),
        ("timeout = 0.01           # [s]\n\n[[joints]]\nname = \"openarm_left_joint2\"",
         "timeout = 0.00105\n\n[[joints]]\nname = \"openarm_left_joint2\"",
         "joints[0] (openarm_left_joint1).timeout: must be at least 2 control periods"),
        ("velocity_limit = 5.445   # [rad/s] 52 rpm", "velocity_limit = 12.0", "joints[2] "
         "(openarm_left_joint3).velocity_limit: must be in (0, 10] rad/s (the DM-J4340-2EC's "
         "V_MAX)"),
    ],
)  # fmt: skip
def test_bad_damiao_configurations_are_refused_with_what_to_change(tmp_path, arm, old, new, error):
    assert old in TEXT
    with pytest.raises(ValueError) as refused:
        load(tmp_path, arm, TEXT.replace(old, new, 1))
    assert error in str(refused.value)


def test_protocol_keys_stay_on_their_own_buses(tmp_path):
    telesar_arm = robot_plant(robot("telesar")).arm
    cia = ROBOT_TOML.read_text()
    for old, new, error in [
        ("node_id = 1\n", "node_id = 1\nmotor = \"DM-J4310-2EC\"\n", "joints[0] (shoulder_pitch)"
         ".motor: a damiao key, and bus 'can0' is protocol = 'cia402'"),
        ('channel = "can0"\n', 'channel = "can0"\nfd = true\n', "buses.can0.fd: CAN FD is for "
         "protocol = 'damiao' buses"),
        ('channel = "can3"\n', 'channel = "can3"\nprotocol = "damiao"\n', "buses: every bus of a "
         "robot must speak the same protocol"),
    ]:  # fmt: skip
        assert old in cia
        with pytest.raises(ValueError) as refused:
            load(tmp_path, telesar_arm, cia.replace(old, new, 1))
        assert error in str(refused.value)


def test_can_fd_frames_over_a_socketpair():
    raw = pack_fd_frame(0x011, bytes(range(12)))
    assert len(raw) == 72 and len(pack_frame(0x011, b"\x01")) == 16
    assert unpack_fd_frame(raw) == (0x011, bytes(range(12)), 0, 0x05)  # FDF | BRS
    assert unpack_fd_frame(raw[:16]) is None
    with pytest.raises(ValueError, match="a CAN FD frame carries one of"):
        pack_fd_frame(0x011, bytes(9))
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
    with a, b:
        bus = FdBus(a.fileno())
        bus.send(can.Message(arbitration_id=0x001, data=bytes(8), is_extended_id=False, is_fd=True,
                             bitrate_switch=True))  # fmt: skip
        assert len(os.read(b.fileno(), 80)) == 72
        os.write(b.fileno(), pack_fd_frame(0x012, b"\xaa" * 8, brs=False))
        os.write(b.fileno(), pack_frame(0x013, b"\xbb" * 8))
        fd_msg, classic = bus.recv(timeout=1.0), bus.recv(timeout=1.0)
        assert (fd_msg.is_fd, fd_msg.bitrate_switch, fd_msg.arbitration_id) == (True, False, 0x12)
        assert bytes(fd_msg.data) == b"\xaa" * 8
        assert (classic.is_fd, classic.arbitration_id, bytes(classic.data)) == (
            False, 0x13, b"\xbb" * 8)  # fmt: skip
        bus.shutdown()


CLI = ["--sim", "--config", str(OPENARM)]


@SERVOS
@pytest.mark.parametrize("host", ["cpp", "python"])
def test_check_sets_the_motors_up_and_leaves_them_disabled(capsys, host):
    assert main(["hw", "check", *CLI, "--host", host]) == 0
    out = capsys.readouterr().out
    assert out.count("0x0 (disabled)") == 7 and "faults none" in out
    # Fig. 4, the elbow at 90 deg: the disabled arm rests on its stand (DamiaoNetwork).
    assert "openarm_left_joint4     4  can0    1.5707" in out
    if host == "cpp":  # 50 cycles of the C++ host's monitor: zero torque to disabled motors
        assert "check (C++ host): 50 cycles" in out and "0 malformed, 0 unexpected" in out
    assert "bus can0: damiao socketcan/can0 1000000/5000000 bit/s CAN FD, load 79%" in out


HOSTS = pytest.mark.parametrize("host", ["cpp", "python"])


@SERVOS
@HOSTS
@pytest.mark.parametrize(("command", "drift"), [("gravity", 0.005), ("impedance", 0.002)])
def test_both_hosts_hold_the_openarm_alike(tmp_path, capsys, command, drift, host):
    """The C++ host's Damiao cycle and the Python host's: the same hold, the same frames."""
    log = tmp_path / f"{command}.csv"
    argv = ["hw", command, *CLI, "--duration", "1", "--log", str(log), "--host", host]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "supervisor running, faults none" in out and f"host={host}" in log.read_text()
    data = load_log(log)
    assert len(data) == 1000 and set(data["state"]) == {0} and data["feedback_age"][1:].max() == 0
    p = np.column_stack([data[f"p_WT_{a}"] for a in "xyz"])
    assert np.linalg.norm(p - p[0], axis=1).max() < drift  # [m] over 1 s
    assert np.all(np.abs(data["tau3"]) > 3.0)  # the elbow carries the forearm: torque flows
    other = tmp_path / "other.csv"
    flip = {"cpp": "python", "python": "cpp"}[host]
    assert main([*argv[:-4], "--log", str(other), "--host", flip]) == 0
    theirs = load_log(other)
    # The hosts send the same torques on the same 12-bit grid: the same run, to the bit.
    for name in [f"tau{i}" for i in range(7)] + [f"q{i}" for i in range(7)]:
        np.testing.assert_array_equal(data[name], theirs[name], err_msg=name)


@SERVOS
def test_a_cpp_host_stop_holds_the_brakeless_openarm(tmp_path, capsys):
    """A controlled stop on the C++ host: the motors stay enabled and hold where the stop
    began (gravity, spring, damping) to the end of the run; nothing falls."""
    import telesar.commands.hw as cli
    from telesar.cli import build_parser

    log = tmp_path / "stop.csv"
    argv = ["hw", "impedance", *CLI, "--duration", "3", "--log", str(log)]

    def drill(k, arm, rig, loop):
        return ["stop_requested"] if k == 500 else []

    assert cli.run(build_parser().parse_args(argv), drill) == 1
    out = capsys.readouterr().out
    assert "tick 500 (0.500 s): stop_requested" in out and "supervisor disabled" in out
    data = load_log(log)
    assert len(data) == 3000 and data["state"][499] == 0 and data["state"][-1] == 2
    p = np.column_stack([data[f"p_WT_{a}"] for a in "xyz"])
    assert np.linalg.norm(p - p[500], axis=1).max() < 0.01  # [m] held, not dropped
    assert np.linalg.norm(p[-1000:] - p[-1], axis=1).max() < 1e-3  # at rest in the hold
    assert np.all(np.abs(data["tau3"][-1000:]) > 3.0)  # the elbow still carries the forearm


@SERVOS
def test_no_adapter_for_the_openarm_is_reported(capsys):
    assert main(["hw", "check", "--config", str(OPENARM), "--channel", "telesar_none0"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("telesar hw: bus can0: cannot open CAN interface 'socketcan', channel ")
    assert "--sim runs simulated drives" in err and "Traceback" not in err


@SERVOS
def test_teleop_drives_the_openarm_through_the_cpp_host(tmp_path, capsys):
    """`hw teleop --sim` on OpenArm's left arm: the mirrored operator's Fig. 7 motion over UDP,
    the C++ host's Damiao cycle; the tool follows the master's 5 cm moves."""
    log = tmp_path / "teleop.csv"
    argv = ["hw", "teleop", *CLI, "--duration", "4", "--port", "0", "--log", str(log)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "supervisor running, faults none" in out
    assert "master stream: accepted 4000, rejected none, resynchronised 0" in out
    data = load_log(log)
    p = np.column_stack([data[f"p_WT_{a}"] for a in "xyz"])
    p0 = np.column_stack([data[f"p_WT0_{a}"] for a in "xyz"])
    engaged = data["t"] >= 1.5
    assert np.linalg.norm(p - p0, axis=1)[engaged].max() < 2e-3  # [m]
    assert p[:, 0].max() - p[:, 0].min() > 0.045  # the first 5 cm move


def test_two_bus_tables_on_one_channel_are_refused(tmp_path, arm):
    """Two [buses.*] on one wire would each pass the id and load checks alone (three of the
    motors moved to a second table on can0)."""
    second = TEXT.replace("[buses.can0]", '[buses.again]\nprotocol = "damiao"\ninterface = '
                          '"socketcan"\nchannel = "can0"\nbitrate = 1000000\nfd = true\n'
                          "data_bitrate = 5000000\n\n[buses.can0]", 1)  # fmt: skip
    second = second.replace('bus = "can0"', 'bus = "again"', 3)
    with pytest.raises(ValueError, match=r"buses.can0: channel 'can0' \(socketcan\) is "
                       r"buses.again's too: one table per channel"):  # fmt: skip
        load(tmp_path, arm, second)


@pytest.mark.parametrize("value", ["100.0", "1e9", "0.021"])
def test_a_motor_timeout_beyond_a_few_periods_is_refused_by_name(tmp_path, arm, value):
    text = TEXT.replace("timeout = 0.01 ", f"timeout = {value} ", 1)
    with pytest.raises(ValueError, match=r"joints\[0\] \(openarm_left_joint1\).timeout: must be at "
                       r"most 0.02 s \(a silent host leaves each motor's last torque"):  # fmt: skip
        load(tmp_path, arm, text)
