"""CANopen / CiA 402 constants, the default PDO mapping, and expedited SDO frames.

Default PDO mapping set up by the host at start (any CiA 402 drive accepts it):
  RPDO1 (0x200 + node)  controlword 0x6040 (u16), target torque 0x6071 (i16, per mille of 0x6076)
  TPDO1 (0x180 + node)  statusword 0x6041 (u16), torque actual 0x6077 (i16, per mille)
  TPDO2 (0x280 + node)  position actual 0x6064 (i32, increments), velocity actual 0x606C
                        (i32, increments per second)
both TPDOs synchronous (transmission type 1: on every SYNC); modes of operation
0x6060 = 10 (cyclic synchronous torque); heartbeat producer 0x1017.
"""

from __future__ import annotations

import struct

NMT_ID, SYNC_ID = 0x000, 0x080
EMCY_BASE, TPDO1_BASE, RPDO1_BASE, TPDO2_BASE = 0x080, 0x180, 0x200, 0x280
SDO_TX_BASE, SDO_RX_BASE, HEARTBEAT_BASE = 0x580, 0x600, 0x700
NMT_START, NMT_STOP, NMT_PRE_OPERATIONAL = 0x01, 0x02, 0x80
HB_OPERATIONAL, HB_PRE_OPERATIONAL, HB_STOPPED = 0x05, 0x7F, 0x04
CST_MODE = 10

# Controlword commands.
CW_DISABLE_VOLTAGE, CW_QUICK_STOP, CW_SHUTDOWN = 0x0000, 0x0002, 0x0006
CW_SWITCH_ON, CW_ENABLE_OPERATION, CW_FAULT_RESET = 0x0007, 0x000F, 0x0080

# Statusword values of the CiA 402 states (low byte pattern).
SW_SWITCH_ON_DISABLED, SW_READY, SW_SWITCHED_ON = 0x0040, 0x0021, 0x0023
SW_OPERATION_ENABLED, SW_QUICK_STOP, SW_FAULT = 0x0027, 0x0007, 0x0008
SW_FAULT_BIT = 0x0008

# (index, subindex, bits) of each mapped object, in frame order.
DEFAULT_MAPPING = {
    "rpdo1": ((0x6040, 0, 16), (0x6071, 0, 16)),
    "tpdo1": ((0x6041, 0, 16), (0x6077, 0, 16)),
    "tpdo2": ((0x6064, 0, 32), (0x606C, 0, 32)),
}
MAPPING_INDEX = {"rpdo1": 0x1600, "tpdo1": 0x1A00, "tpdo2": 0x1A01}
COMM_INDEX = {"rpdo1": 0x1400, "tpdo1": 0x1800, "tpdo2": 0x1801}
SIGNED = {0x6071, 0x6077, 0x6064, 0x606C}


def entry(index: int, sub: int, bits: int) -> int:
    """A PDO mapping entry: index << 16 | sub << 8 | bits."""
    return (index << 16) | (sub << 8) | bits


def pack_pdo(mapping, values: dict[int, int]) -> bytes:
    """Packs the objects of ``mapping`` from ``values`` (index -> integer), little endian."""
    out = b""
    for index, _, bits in mapping:
        fmt = {16: "h", 32: "i"}[bits] if index in SIGNED else {16: "H", 32: "I"}[bits]
        out += struct.pack("<" + fmt, values[index])
    return out


def unpack_pdo(mapping, data: bytes) -> dict[int, int]:
    """The objects of ``mapping`` from a PDO's data."""
    out, offset = {}, 0
    for index, _, bits in mapping:
        fmt = {16: "h", 32: "i"}[bits] if index in SIGNED else {16: "H", 32: "I"}[bits]
        (out[index],) = struct.unpack_from("<" + fmt, data, offset)
        offset += bits // 8
    if offset != len(data):
        raise ValueError(f"PDO of {len(data)} bytes does not match its mapping ({offset} bytes)")
    return out


def sdo_download(index: int, sub: int, value: int, size: int) -> bytes:
    """Expedited SDO download request of a 1-, 2- or 4-byte value."""
    command = {1: 0x2F, 2: 0x2B, 4: 0x23}[size]
    return struct.pack("<BHB", command, index, sub) + value.to_bytes(4, "little", signed=value < 0)


def sdo_upload(index: int, sub: int) -> bytes:
    """SDO upload (read) request."""
    return struct.pack("<BHBI", 0x40, index, sub, 0)


def sdo_abort(index: int, sub: int, code: int) -> bytes:
    return struct.pack("<BHBI", 0x80, index, sub, code)
