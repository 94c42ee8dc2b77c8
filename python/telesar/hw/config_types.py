"""The robot configuration's records: a bus, a joint's drive, the F/T sensor (SI units).

Read and checked by :mod:`telesar.hw.config`; apart, so that the checks of what fits the wire
(:mod:`telesar.hw.config_wire`) need not import the reader."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class BusConfig:
    name: str
    interface: str  # python-can interface ("socketcan", "pcan", "virtual", ...)
    channel: str
    bitrate: int  # [bit/s]
    max_load: float
    load: float  # worst-case fraction, computed
    protocol: str = "cia402"  # or "damiao"
    fd: bool = False  # CAN FD (damiao buses)
    data_bitrate: int | None = None  # [bit/s] CAN FD data phase


@dataclass(frozen=True)
class JointConfig:
    name: str
    node_id: int  # CANopen node 1..127
    bus: str
    gear_ratio: float  # motor turns per joint turn
    encoder_counts_per_rev: int  # of the motor
    rated_torque: float  # [N m] motor rated torque (0x6076); target torque in per mille of it
    direction: int  # +1 or -1: joint sense against the motor's
    zero_offset: float  # [rad] joint angle at encoder count 0
    lower: float  # [rad]
    upper: float  # [rad]
    velocity_limit: float  # [rad/s]
    eds: Path | None = None  # absolute path of the drive's EDS/DCF file
    velocity_unit: str | None = None  # unit of 0x606C; None: read 0x60A9 from the drive


@dataclass(frozen=True)
class FTConfig:
    bus: str
    force_id: int  # CAN id of the force frame (3 x int16, fx fy fz)
    torque_id: int  # CAN id of the torque frame (3 x int16, tx ty tz)
    force_scale: float  # [N per count]
    torque_scale: float  # [N m per count]
    byte_order: str  # "little" or "big"
