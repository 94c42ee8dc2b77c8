"""Robot configuration (TOML) validation and the CAN bus budget (telesar.hw)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import telesar
from telesar import _core
from telesar.hw import bus_load, frame_bits, load_config
from telesar.hw.config import (
    HEARTBEAT_PERIOD,
    HOST_HEARTBEAT_PERIOD,
    HOST_HEARTBEAT_TIMEOUT,
    HOST_NODE_ID,
    ROBOT_TOML,
    RPDO_DEADLINE,
    VELOCITY_UNITS,
)

EXAMPLE = ROBOT_TOML
PERIODS = {"heartbeat_period": HEARTBEAT_PERIOD, "host_heartbeat_period": HOST_HEARTBEAT_PERIOD}
DATA = Path(__file__).parent / "data"
GOOD_EDS = (DATA / "minimal_drive.eds").read_text()  # 0x1000 only
EDS_60A9 = (DATA / "minimal_drive_60a9.eds").read_text()  # and 0x60A9 (SI unit velocity)


@pytest.fixture(scope="module")
def arm():
    return telesar.load_arm()


def test_frame_lengths_and_loads():
    assert frame_bits(8) == 135 and frame_bits(0) == 55 and frame_bits(4) == 95
    assert 7 <= 1e6 / 1e3 / frame_bits(8) <= 9  # eight-byte frames per ms on 1 Mbit/s
    # Seven drives and the F/T sensor at 1 kHz on one bus: far over.
    assert bus_load(7, True, 1000.0, 1_000_000, **PERIODS) > 2.5
    # Two drives: 705 bits per cycle, their heartbeats and the host's (65 bits each).
    assert bus_load(2, False, 1000.0, 1_000_000, **PERIODS) == pytest.approx(0.7128)
    host = frame_bits(1) / HOST_HEARTBEAT_PERIOD / 1e6
    no_host = bus_load(2, False, 1000.0, 1_000_000, heartbeat_period=0.1, host_heartbeat_period=1e9)
    assert no_host == pytest.approx(0.7063) and host == pytest.approx(0.0065)
    with pytest.raises(ValueError, match="0 to 8 data bytes"):
        frame_bits(9)


def test_example_configuration_loads(arm):
    config = load_config(EXAMPLE, arm)
    assert [j.name for j in config.joints] == arm.joint_names
    assert config.control_rate == 1000.0 and len(config.buses) == 4
    assert max(b.load for b in config.buses.values()) < 0.8
    assert config.ft_sensor.force_id == 0x1A0 and config.ft_sensor.byte_order == "little"
    assert config.joints[3].lower == arm.lower_limits[3]  # from the model by default
    assert config.path == EXAMPLE and config.host_node_id == HOST_NODE_ID
    assert config.host_heartbeat_period == HOST_HEARTBEAT_PERIOD
    assert config.host_heartbeat_timeout == HOST_HEARTBEAT_TIMEOUT
    assert config.rpdo_deadline == RPDO_DEADLINE
    assert all(j.eds is None and j.velocity_unit is None for j in config.joints)


def _edited(tmp_path, old: str, new: str, count: int = 1) -> Path:
    text = EXAMPLE.read_text()
    assert old in text, old
    path = tmp_path / "robot.toml"
    path.write_text(text.replace(old, new, count))
    return path


def _with_safety(tmp_path, body: str) -> Path:
    return _edited(tmp_path, "# [safety]\n", f"[safety]\n{body}\n")


FT_ID = "force_id = 0x1A0"
TOP = "control_rate = 1000.0"
HOST = "host_node_id = 127"


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (TOP, "control_rate = -5.0", r"config.control_rate: must be a rate"),
        (TOP, "", r"config.control_rate: missing"),
        (
            "node_id = 2",
            "node_id = 200",
            r"joints\[1\] \(shoulder_roll\).node_id: must be an integer",
        ),
        ("node_id = 2", "node_id = 1", r"node_id: node 1 is used twice on bus 'can0'"),
        (
            'bus = "can1"\nnode_id = 3',
            'bus = "can9"\nnode_id = 3',
            r"joints\[2\].*bus: must be one of",
        ),
        ("direction = -1", "direction = 0", r"direction: must be \+1 or -1"),
        ("velocity_limit = 2.0", "velocity_limit = nan", r"velocity_limit: must be > 0"),
        ('name = "elbow"', 'name = "knee"', r"joints: names must be the arm's joints in order"),
        (
            "zero_offset = 0.0\nvelocity_limit = 2.5",
            "lower = -3.0\nvelocity_limit = 2.5",
            r"joints\[2\] \(shoulder_yaw\).lower: must be within the model's range",
        ),
        ('byte_order = "little"', 'byte_order = "middle"', r"ft_sensor.byte_order"),
        (FT_ID, "force_id = 0x900", r"ft_sensor.force_id: must be an 11-bit CAN id"),
        ("bitrate = 1000000", "bitrate = 5", r"buses.can0.bitrate: must be an integer bit rate"),
        ("[buses.can0]", "[buses.can0\n", r"cannot read robot configuration"),
        # Unknown keys, at every level, with the nearest known one.
        (TOP, TOP + "\ncontrol_rat = 5", r"^config: unknown key 'control_rat'; did you mean "
         r"'control_rate'\?$"),
        (TOP, TOP + "\nxyzzy = 1", r"config: unknown key 'xyzzy'; known keys: control_rate, "),
        ("bitrate = 1000000", "bitrate = 1000000\nbitrat = 5",
         r"^buses.can0: unknown key 'bitrat'; did you mean 'bitrate'\?$"),
        ('name = "elbow"', 'name = "elbow"\nzero_ofset = 0.0',
         r"^joints\[3\] \(elbow\): unknown key 'zero_ofset'; did you mean 'zero_offset'\?$"),
        ('name = "elbow"', 'name = "elbow"\nvelocity_units = "rpm"',
         r"joints\[3\] \(elbow\): unknown key 'velocity_units'; did you mean 'velocity_unit'"),
        ('byte_order = "little"', 'byte_order = "little"\nforce_scal = 1.0',
         r"^ft_sensor: unknown key 'force_scal'; did you mean 'force_scale'\?$"),
        ("# [safety]\n", "[safety]\nforce_transent = 200.0\n",
         r"^safety: unknown key 'force_transent'; did you mean 'force_transient'\?$"),
        ("# [safety]\n", "safety = 3\n", r"config.safety: must be a table, got 3"),
        # Periods: whole ms in a u16 object.
        ("heartbeat_period = 0.1", "heartbeat_period = 1e9",
         r"config.heartbeat_period: must be whole milliseconds in \[0.001, 65.535\] s "
         r"\(0x1017 is a u16 count of ms\), got 1000000000.0"),
        ("heartbeat_period = 0.1", "heartbeat_period = 0.0105",
         r"config.heartbeat_period: must be whole milliseconds"),
        ("heartbeat_period = 0.1", "heartbeat_period = 0.0", r"config.heartbeat_period: must be"),
        ("host_heartbeat_period = 0.01", "host_heartbeat_period = 0.0005",
         r"config.host_heartbeat_period: must be whole milliseconds"),
        ("host_heartbeat_timeout = 0.05", "host_heartbeat_timeout = 0.015",
         r"config.host_heartbeat_timeout: must be at least 2 x host_heartbeat_period \(0.02 s\)"),
        ("host_heartbeat_timeout = 0.05", "host_heartbeat_timeout = 0.01",
         r"config.host_heartbeat_timeout: must be at least 2 x"),
        ("host_heartbeat_timeout = 0.05", "host_heartbeat_timeout = 70.0",
         r"config.host_heartbeat_timeout: must be whole milliseconds .*0x1016:01"),
        ("rpdo_deadline = 0.01", "rpdo_deadline = 0.001",
         r"config.rpdo_deadline: must be at least 2 control periods \(0.002 s at 1000 Hz\)"),
        ("rpdo_deadline = 0.01", "rpdo_deadline = 100.0",
         r"config.rpdo_deadline: must be whole milliseconds .*0x1400:05"),
        # The host's node id.
        (HOST, "host_node_id = 0", r"config.host_node_id: must be an integer in \[1, 127\]"),
        (HOST, 'host_node_id = "127"', r"config.host_node_id: must be an integer"),
        (HOST, "host_node_id = 4", r"config.host_node_id: 4 is the node id of joint 'elbow' "
         r"on bus 'can1'"),
        # Drive objects: 0x6076 u32 mN m, 0x6071 int16 per mille, 0x6064/0x606C int32.
        ("rated_torque = 0.40", "rated_torque = 0.0001",
         r"joints\[0\] \(shoulder_pitch\).rated_torque: must be in \[0.001, 4294967.295\] N m "
         r"\(0x6076 is a u32 in mN m\)"),
        ("rated_torque = 0.40", "rated_torque = 5e6", r"rated_torque: must be in \[0.001, "),
        ("rated_torque = 0.04", "rated_torque = 0.001",
         r"joints\[4\] \(wrist_roll\).rated_torque: the model's torque limit 4 N m is 40000 per "
         r"mille .* int16 \(at most 32767\): use rated_torque >= 0.002 N m or gear_ratio >= 122.1"),
        ("encoder_counts_per_rev = 4096", "encoder_counts_per_rev = 67108864",
         r"joints\[0\] \(shoulder_pitch\).upper: 3.14\d* rad is .* encoder counts from "
         r"zero_offset 0 rad; position actual 0x6064 is an int32 \(at most 2147483647\)"),
        ("velocity_limit = 2.0", "velocity_limit = 1e5",
         r"joints\[0\] \(shoulder_pitch\).velocity_limit: 100000 rad/s is 6.519e\+09 encoder "
         r"counts/s; velocity actual 0x606C is an int32"),
        # F/T: int16 counts must reach the supervisor's transient force.
        ("force_scale = 0.01", "force_scale = 0.001",
         r"ft_sensor.force_scale: safety.force_transient \d+ N is \d+ counts at 0.001 N per "
         r"count, beyond the sensor's int16 .* use force_scale >= "),
        ("# [safety]\n", "[safety]\nforce_transient = 400.0\n",
         r"ft_sensor.force_scale: safety.force_transient 400 N is 40000 counts"),
        # F/T ids: with each other, a TPDO, SYNC, the host heartbeat.
        (FT_ID, "force_id = 0x1A1",
         r"ft_sensor.torque_id 0x1A1 collides with ft_sensor.force_id on bus can3"),
        (FT_ID, "force_id = 0x187",
         r"^ft_sensor.force_id 0x187 collides with TPDO1 of node 7 \(wrist_yaw\) on bus can3$"),
        (FT_ID, "force_id = 0x080", r"ft_sensor.force_id 0x080 collides with SYNC on bus can3"),
        ("torque_id = 0x1A1", "torque_id = 0x77F",
         r"ft_sensor.torque_id 0x77F collides with the host heartbeat \(host_node_id 127\)"),
        (FT_ID, "force_id = 0x587", r"0x587 collides with SDO \(drive to host\) of node 7"),
        (FT_ID, "force_id = 0x7E5", r"0x7E5 collides with LSS \(master to slave\)"),
        ('bus = "can3"\nforce_id = 0x1A0', 'bus = "can0"\nforce_id = 0x182',
         r"^ft_sensor.force_id 0x182 collides with TPDO1 of node 2 \(shoulder_roll\) on bus "
         r"can0$"),
        # Per-joint velocity unit and EDS.
        ('name = "elbow"', 'name = "elbow"\nvelocity_unit = "rpms"',
         r"joints\[3\] \(elbow\).velocity_unit: must be one of \['rpm', 'rev/s', "),
        ('name = "elbow"', 'name = "elbow"\nvelocity_unit = 5', r"velocity_unit: must be one of"),
        ('name = "elbow"', 'name = "elbow"\neds = 5', r"joints\[3\] \(elbow\).eds: must be a path"),
        ('name = "elbow"', 'name = "elbow"\neds = "drives/none.eds"',
         r"joints\[3\] \(elbow\).eds: no such file: .*drives/none.eds"),
    ],
)  # fmt: skip
def test_bad_configurations_name_the_key(tmp_path, arm, old, new, message):
    with pytest.raises(ValueError, match=message):
        load_config(_edited(tmp_path, old, new), arm)


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("stop_damping = [1.0, 2.0]", r"safety.stop_damping: must be a number >= 0 N m s/rad, or "
         r"an array of 7 \(one per joint\), got \[1.0, 2.0\]"),
        ("stop_damping = -1.0", r"safety.stop_damping: must be a number >= 0"),
        ("stop_damping = [1, 1, 1, 1, 1, 1, true]", r"safety.stop_damping: must be"),
        ("stop_time = 0.0", r"safety.stop_time: must be > 0 s, got 0.0"),
        ('torque_rate_max = "fast"', r"safety.torque_rate_max: must be > 0 N m/s"),
        ("stop_time = 1e7", r"safety: the core refuses the limits: stop_time must be at most "
         r"1e9 control periods"),
        ("force_quasi_static = 300.0",
         r"safety.force_quasi_static: must be <= force_transient \(280 N\), got 300"),
    ],
)  # fmt: skip
def test_bad_safety_values_name_the_key(tmp_path, arm, body, message):
    with pytest.raises(ValueError, match=message):
        load_config(_with_safety(tmp_path, body), arm)


def test_host_heartbeat_within_a_control_period(tmp_path, arm):
    path = _edited(tmp_path, "host_heartbeat_period = 0.01", "host_heartbeat_period = 0.001")
    path.write_text(path.read_text().replace(TOP, "control_rate = 500.0"))
    with pytest.raises(
        ValueError,
        match=r"config.host_heartbeat_period: must be at least one control period "
        r"\(0.002 s at 500 Hz\), got 0.001",
    ):
        load_config(path, arm)


def test_ft_ids_of_other_buses_are_free(tmp_path, arm):
    # 0x181 is TPDO1 of node 1, on can0: free on the sensor's bus can3.
    config = load_config(_edited(tmp_path, FT_ID, "force_id = 0x181"), arm)
    assert config.ft_sensor.force_id == 0x181


@pytest.mark.parametrize("unit", VELOCITY_UNITS)
def test_velocity_units(tmp_path, arm, unit):
    path = _edited(tmp_path, 'name = "elbow"', f'name = "elbow"\nvelocity_unit = "{unit}"')
    config = load_config(path, arm)
    assert config.joints[3].velocity_unit == unit and config.joints[2].velocity_unit is None


def _with_eds(tmp_path, text: str, name: str = "elbow.eds", extra: str = "") -> Path:
    (tmp_path / "drives").mkdir(exist_ok=True)
    (tmp_path / "drives" / name).write_text(text)
    return _edited(tmp_path, 'name = "elbow"', f'name = "elbow"\neds = "drives/{name}"{extra}')


def test_eds_is_parsed_relative_to_the_toml(tmp_path, arm):
    path = _with_eds(tmp_path, GOOD_EDS, extra='\nvelocity_unit = "rpm"')
    config = load_config(path, arm)
    eds = config.joints[3].eds
    assert eds == (tmp_path / "drives" / "elbow.eds").resolve() and eds.is_absolute()
    assert config.joints[2].eds is None
    # An EDS without 0x60A9 (SI unit velocity) needs the unit of 0x606C said.
    with pytest.raises(ValueError, match=r"joints\[3\] \(elbow\).velocity_unit: missing: "
                       r"elbow.eds has no 0x60A9"):  # fmt: skip
        load_config(_with_eds(tmp_path, GOOD_EDS), arm)
    assert load_config(_with_eds(tmp_path, EDS_60A9), arm).joints[3].velocity_unit is None


@pytest.mark.parametrize(
    ("text", "name", "message"),
    [
        ("not an EDS\n[1000\n", "elbow.eds", r"joints\[3\] \(elbow\).eds: cannot parse .*\.eds"),
        ("", "elbow.eds", r"joints\[3\] \(elbow\).eds: .*elbow.eds defines no object"),
        (GOOD_EDS, "elbow.txt", r"joints\[3\] \(elbow\).eds: cannot parse .*elbow.txt"),
    ],
)  # fmt: skip
@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # canopen's logger.warn on ""
def test_broken_eds_is_refused(tmp_path, arm, text, name, message):
    with pytest.raises(ValueError, match=message):
        load_config(_with_eds(tmp_path, text, name), arm)


def test_safety_overrides_reach_the_core_limits(tmp_path, arm):
    defaults = _core.SafetyLimits(arm)
    damping = [1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0]
    body = f"force_transient = 250.0\nfeedback_stale_time = 0.004\nstop_damping = {damping}"
    config = load_config(_with_safety(tmp_path, body), arm)
    assert config.safety.force_transient == 250.0 and config.safety.stop_damping == tuple(damping)
    limits = config.safety_limits(arm)
    assert isinstance(limits, _core.SafetyLimits)
    assert limits.force_transient == 250.0 and limits.stale_time == 0.004
    np.testing.assert_array_equal(limits.stop_damping, damping)
    # The rest: the core's defaults.
    for attr in ("force_quasi_static", "quasi_static_time", "torque_rate_max", "stop_time",
                 "ft_stale_time", "overrun_time"):  # fmt: skip
        assert getattr(limits, attr) == getattr(defaults, attr), attr
    # The joints' limits: the configuration's.
    np.testing.assert_array_equal(limits.q_min, [j.lower for j in config.joints])
    np.testing.assert_array_equal(limits.q_max, [j.upper for j in config.joints])
    np.testing.assert_array_equal(limits.qd_max, [j.velocity_limit for j in config.joints])
    # The supervisor takes them at the control period.
    _core.SafetySupervisor(arm, 1.0 / config.control_rate, limits)
    # Without [safety]: every value is the core's default.
    plain = load_config(EXAMPLE, arm)
    assert plain.safety.force_transient == defaults.force_transient
    assert plain.safety.feedback_stale_time == defaults.stale_time
    assert plain.safety.stop_damping == tuple(defaults.stop_damping)
    # One number for every joint.
    config = load_config(_with_safety(tmp_path, "stop_damping = 5"), arm)
    assert config.safety.stop_damping == (5.0,) * arm.dof


def test_ticks_follow_the_control_rate(tmp_path, arm):
    config = load_config(EXAMPLE, arm)
    assert config.ticks(0.5) == 500 and config.ticks(0.003) == 3 and config.ticks(1e-6) == 1
    slow = load_config(_edited(tmp_path, TOP, "control_rate = 500.0"), arm)
    assert slow.ticks(0.5) == 250 and slow.ticks(0.01) == 5 and slow.ticks(0.001) == 1
    assert slow.ticks(0.003) == 2  # 1.5 ticks rounds to 2


def test_overloaded_bus_is_refused_with_advice(tmp_path, arm):
    text = EXAMPLE.read_text()
    for bus in ("can1", "can2", "can3"):
        text = text.replace(f'bus = "{bus}"', 'bus = "can0"')
    path = tmp_path / "one_bus.toml"
    path.write_text(text)  # node ids stay unique (1..7): only the bandwidth is wrong
    with pytest.raises(
        ValueError,
        match=r"buses.can0: worst-case load 257% exceeds max_load 80%"
        r".*put at most 1 drive\(s\) on this bus at 1000 Hz"
        r", or lower control_rate to 308 Hz",
    ):
        load_config(path, arm)
    # At the advised rate (the heartbeats included), the same wiring is accepted.
    path.write_text(text.replace(TOP, "control_rate = 308.0"))
    assert load_config(path, arm).buses["can0"].load < 0.8


def test_two_bus_tables_on_one_channel_are_refused(tmp_path, arm):
    path = _edited(tmp_path, 'channel = "can1"', 'channel = "can0"')
    with pytest.raises(ValueError, match=r"buses.can1: channel 'can0' \(socketcan\) is "
                       r"buses.can0's too"):  # fmt: skip
        load_config(path, arm)


def test_a_bundled_robot_is_a_configuration_by_name():
    """`--config openarm`: the bundled robots by name, any TOML file by path, else one line."""
    import argparse

    from telesar.hw.config import BUNDLED, config_file

    assert sorted(BUNDLED) == ["openarm", "telesar"]
    assert config_file("openarm") == ROBOT_TOML.parent / "openarm.toml"
    assert config_file(str(ROBOT_TOML)) == ROBOT_TOML
    with pytest.raises(argparse.ArgumentTypeError, match=r"a bundled robot \(openarm, telesar\), "
                       r"got 'openarms' \(does not exist\)"):  # fmt: skip
        config_file("openarms")
