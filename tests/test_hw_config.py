"""Robot configuration (TOML) validation and the CAN bus budget (telesar.hw)."""

from __future__ import annotations

from pathlib import Path

import pytest

import telesar
from telesar.hw import bus_load, frame_bits, load_config
from telesar.hw.config import ROBOT_TOML

EXAMPLE = ROBOT_TOML


@pytest.fixture(scope="module")
def arm():
    return telesar.load_arm()


def test_frame_lengths_and_loads():
    assert frame_bits(8) == 135 and frame_bits(0) == 55 and frame_bits(4) == 95
    assert 7 <= 1e6 / 1e3 / frame_bits(8) <= 9  # eight-byte frames per ms on 1 Mbit/s
    # Seven drives and the F/T sensor at 1 kHz on one bus: far over.
    assert bus_load(7, True, 1000.0, 1_000_000) > 2.5
    assert bus_load(2, False, 1000.0, 1_000_000) == pytest.approx(0.7063)
    with pytest.raises(ValueError, match="0 to 8 data bytes"):
        frame_bits(9)


def test_example_configuration_loads(arm):
    config = load_config(EXAMPLE, arm)
    assert [j.name for j in config.joints] == arm.joint_names
    assert config.control_rate == 1000.0 and len(config.buses) == 4
    assert max(b.load for b in config.buses.values()) < 0.8
    assert config.ft_sensor.force_id == 0x1A0 and config.ft_sensor.byte_order == "little"
    assert config.joints[3].lower == arm.lower_limits[3]  # from the model by default


def _edited(tmp_path, old: str, new: str, count: int = 1) -> Path:
    text = EXAMPLE.read_text()
    assert old in text, old
    path = tmp_path / "robot.toml"
    path.write_text(text.replace(old, new, count))
    return path


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("control_rate = 1000.0", "control_rate = -5.0", r"config.control_rate: must be a rate"),
        ("control_rate = 1000.0", "", r"config.control_rate: missing"),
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
        ("force_id = 0x1A0", "force_id = 0x900", r"ft_sensor.force_id: must be an 11-bit CAN id"),
        ("bitrate = 1000000", "bitrate = 5", r"buses.can0.bitrate: must be an integer bit rate"),
        ("[buses.can0]", "[buses.can0\n", r"cannot read robot configuration"),
    ],
)
def test_bad_configurations_name_the_key(tmp_path, arm, old, new, message):
    with pytest.raises(ValueError, match=message):
        load_config(_edited(tmp_path, old, new), arm)


def test_overloaded_bus_is_refused_with_advice(tmp_path, arm):
    text = EXAMPLE.read_text()
    for bus in ("can1", "can2", "can3"):
        text = text.replace(f'bus = "{bus}"', 'bus = "can0"')
    path = tmp_path / "one_bus.toml"
    path.write_text(text)  # node ids stay unique (1..7): only the bandwidth is wrong
    with pytest.raises(
        ValueError,
        match=r"buses.can0: worst-case load 256% exceeds max_load 80%"
        r".*put at most 1 drive\(s\) on this bus at 1000 Hz"
        r", or lower control_rate to 312 Hz",
    ):
        load_config(path, arm)
    # At a rate the bus can carry, the same wiring is accepted.
    path.write_text(text.replace("control_rate = 1000.0", "control_rate = 250.0"))
    assert load_config(path, arm).buses["can0"].load < 0.8
