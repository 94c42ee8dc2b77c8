"""CANopen / CiA 402 for the host: ids, the PDO mapping telesar sets up, states, units.

The mapping the host writes at enable (the CiA 301 procedure, through
``canopen``'s PdoMap), every other PDO disabled:
  RPDO1 (0x200 + node, type 1)  controlword 0x6040 (u16), target torque 0x6071 (i16, per mille
                                of 0x6076); event timer = the RPDO deadline (0x1400:05)
  TPDO1 (0x180 + node, type 1)  statusword 0x6041 (u16), torque actual 0x6077 (i16, per mille)
  TPDO2 (0x280 + node, type 1)  position actual 0x6064 (i32, increments), velocity actual
                                0x606C (i32, in the unit of 0x60A9)
States are decoded with the standard masks (canopen's ``State402.SW_MASK``).
"""

from __future__ import annotations

import math
import struct
from pathlib import Path

from canopen.profiles.p402 import State402

import telesar._core as _core

NMT_ID, SYNC_ID, EMCY_BASE, HEARTBEAT_BASE = 0x000, 0x080, 0x080, 0x700
TPDO1_BASE, RPDO1_BASE, TPDO2_BASE, SDO_RX_BASE = 0x180, 0x200, 0x280, 0x600
NMT_OPERATIONAL = 0x05
CST_MODE = 10
CIA402_PROFILE = 402  # 0x1000 bits 0-15
ABORT_CONNECTION_QUICK_STOP = 3  # 0x6007: a lost host makes the drive quick-stop
QUICK_STOP_THEN_DISABLE = 2  # 0x605A: quick-stop ramp, then switch on disabled (brake)
# What the host asks for, best first, if a drive refuses the value (every one ends braked):
ABORT_CONNECTION_CHOICES = (ABORT_CONNECTION_QUICK_STOP, 1)  # quick stop; fault (its reaction)
QUICK_STOP_CHOICES = (QUICK_STOP_THEN_DISABLE, 1)  # quick-stop ramp; slow-down ramp
RTR_NOT_ALLOWED = 1 << 30  # PDO COB-ID bit 30
GENERIC_EDS = Path(__file__).with_name("cia402.eds")

# Controlword commands.
CW_DISABLE_VOLTAGE, CW_SHUTDOWN, CW_SWITCH_ON = 0x0000, 0x0006, 0x0007
CW_FAULT_RESET = 0x0080
# The cycle's two (the core's, telesar/protocol/cia402.hpp, which the C++ host sends): operation
# enabled; disabled, from operation enabled: the drive brakes, then idles (= switch on).
CW_ENABLE_OPERATION = _core.CIA402_ENABLE_OPERATION
CW_DISABLE_OPERATION = _core.CIA402_DISABLE_OPERATION

# (index, subindex, bits) of each mapped object, in frame order.
MAPPING = {
    "rpdo1": ((0x6040, 0, 16), (0x6071, 0, 16)),
    "tpdo1": ((0x6041, 0, 16), (0x6077, 0, 16)),
    "tpdo2": ((0x6064, 0, 32), (0x606C, 0, 32)),
}
RPDO1 = struct.Struct("<Hh")
TPDO1 = struct.Struct("<Hh")
TPDO2 = struct.Struct("<ii")

# 0x60A9 (SI unit velocity): unit byte -> [rad] per unit, time byte -> [s] per unit.
ANGLE_UNITS = {0xB4: 2 * math.pi, 0x10: 1.0, 0x41: math.pi / 180}  # rev, rad, degree
INCREMENTS = 0xB5
TIME_UNITS = {0x03: 1.0, 0x47: 60.0}  # s, min
# The robot TOML's velocity_unit names (for drives without 0x60A9) as 0x60A9 codes.
VELOCITY_UNIT_CODES = {"rpm": 0x00B44700, "rev/s": 0x00B40300, "rad/s": 0x00100300}
VELOCITY_UNIT_CODES["increments/s"] = 0x00B50300


def state(statusword: int) -> str:
    """The CiA 402 state of a statusword (bits 0-3, 5, 6), e.g. 'OPERATION ENABLED'."""
    for name, (mask, value) in State402.SW_MASK.items():
        if statusword & mask == value:
            return name
    return "UNKNOWN"


def velocity_unit(code: int, counts_per_rev: int) -> float:
    """[rad/s of the motor] per unit of 0x606C for a 0x60A9 code (prefix, unit, time, 0).

    Raises ValueError for a code this host does not convert."""
    prefix = struct.unpack("b", bytes([code >> 24 & 0xFF]))[0]
    unit, per = code >> 16 & 0xFF, code >> 8 & 0xFF
    if code & 0xFF or per not in TIME_UNITS or (unit not in ANGLE_UNITS and unit != INCREMENTS):
        raise ValueError(f"0x{code:08X}")
    angle = 2 * math.pi / counts_per_rev if unit == INCREMENTS else ANGLE_UNITS[unit]
    return angle * 10.0**prefix / TIME_UNITS[per]
