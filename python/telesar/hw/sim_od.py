"""The simulated drive's object dictionary: factory defaults, the SDO server, PDO rules.

What a standard drive (CiA 301 / CiA 402) accepts and refuses over SDO:
expedited transfers of objects up to 4 bytes; aborts for a missing object
or sub-index, a read-only write, a size that does not match the object's
type, a value out of range, and PDO changes outside the CiA 301 procedure
(a valid PDO's COB-ID and mapping are locked; entries only while sub 0 is 0;
sub 0 = n checks that the n entries exist, are mappable and fit 64 bits).
"""

from __future__ import annotations

import struct

ABORT = {
    "toggle": 0x05030000,
    "command": 0x05040001,
    "write_only": 0x06010001,
    "read_only": 0x06010002,
    "no_object": 0x06020000,
    "not_mappable": 0x06040041,
    "pdo_length": 0x06040042,
    "length": 0x06070010,
    "no_sub": 0x06090011,
    "range": 0x06090030,
    "state": 0x08000022,
}
TYPES = {"u8": "<B", "u16": "<H", "u32": "<I", "i8": "<b", "i16": "<h", "i32": "<i"}
RPM_UNIT = 0x00B44700  # 0x60A9: revolutions per minute
CST, SUPPORTED_MODES = 10, 0x3AD  # 0x6502 bits: pp, pv, tq, hm, csp, csv, cst
PDO_NOT_VALID = 1 << 31
# Mappable objects and their sizes [bits].
BITS = {0x6040: 16, 0x6041: 16, 0x6060: 8, 0x6061: 8, 0x6064: 32, 0x606C: 32, 0x60FF: 32}
BITS |= {0x6071: 16, 0x6077: 16, 0x603F: 16}


def factory(node: int, rated_mNm: int, counts_per_rev: int) -> dict[tuple[int, int], list]:
    """(index, sub) -> [value, type, access] of a drive fresh from the factory."""
    od: dict[tuple[int, int], list] = {}

    def put(index, sub, value, kind, access="rw"):
        od[(index, sub)] = [value, kind, access]

    put(0x1000, 0, 0x00020192, "u32", "ro")  # CiA 402 servo drive
    put(0x1001, 0, 0, "u8", "ro")
    put(0x1016, 0, 1, "u8", "ro")
    put(0x1016, 1, 0, "u32")
    put(0x1017, 0, 0, "u16")
    put(0x1018, 0, 4, "u8", "ro")
    for sub, value in enumerate((0x00000ABC, 0x402, 1, 12345), start=1):
        put(0x1018, sub, value, "u32", "ro")
    rpdo = ((0x6040,), (0x6040, 0x6060), (0x6040, 0x60FF), (0x6040, 0x6071))
    tpdo = ((0x6041,), (0x6041, 0x6061), (0x6041, 0x6064), (0x6041, 0x606C))
    for k in range(4):
        for comm, mapping, base, objs, highest in (
            (0x1400, 0x1600, 0x200, rpdo[k], 5),
            (0x1800, 0x1A00, 0x180, tpdo[k], 6),
        ):
            put(comm + k, 0, highest, "u8", "ro")
            put(comm + k, 1, base + 0x100 * k + node, "u32")
            put(comm + k, 2, 255, "u8")
            put(comm + k, 3, 0, "u16")
            put(comm + k, 5, 0, "u16")
            if highest == 6:
                put(comm + k, 6, 0, "u8")
            put(mapping + k, 0, len(objs), "u8")
            for sub in range(1, 9):
                obj = objs[sub - 1] if sub <= len(objs) else 0
                put(mapping + k, sub, obj << 16 | BITS[obj] if obj else 0, "u32")
    for index, value, kind, access in (
        (0x6007, 0, "i16", "rw"),  # abort connection: no action
        (0x603F, 0, "u16", "ro"),
        (0x6040, 0, "u16", "rw"),
        (0x6041, 0, "u16", "ro"),
        (0x605A, 0, "i16", "rw"),  # quick stop: disable drive function
        (0x6060, 0, "i8", "rw"),
        (0x6061, 0, "i8", "ro"),
        (0x6064, 0, "i32", "ro"),
        (0x606C, 0, "i32", "ro"),
        (0x60FF, 0, "i32", "rw"),
        (0x6071, 0, "i16", "rw"),
        (0x6072, 3000, "u16", "rw"),  # [per mille] max torque
        (0x6076, rated_mNm, "u32", "ro"),  # [mN m] motor rated torque
        (0x6077, 0, "i16", "ro"),
        (0x6085, 10000, "u32", "rw"),  # [rpm/s] quick stop deceleration (motor)
        (0x60A9, RPM_UNIT, "u32", "rw"),
        (0x6502, SUPPORTED_MODES, "u32", "ro"),
    ):
        put(index, 0, value, kind, access)
    put(0x608F, 0, 2, "u8", "ro")
    put(0x608F, 1, counts_per_rev, "u32", "ro")
    put(0x608F, 2, 1, "u32", "ro")
    return od


BITS = {0x6040: 16, 0x6041: 16, 0x6060: 8, 0x6061: 8, 0x6064: 32, 0x606C: 32, 0x60FF: 32}
BITS |= {0x6071: 16, 0x6077: 16, 0x603F: 16}


def _abort(index: int, sub: int, code: int) -> bytes:
    return struct.pack("<BHBI", 0x80, index, sub, code)


def _pdo_of(index: int) -> tuple[int, int] | None:
    """(communication index, mapping index) of a PDO parameter index."""
    for comm, mapping in ((0x1400, 0x1600), (0x1800, 0x1A00)):
        for k in range(4):
            if index in (comm + k, mapping + k):
                return comm + k, mapping + k
    return None


def _check_write(od: dict, index: int, sub: int, value: int) -> str | None:
    """The CiA 301 / 402 rules a write must pass: an abort name, or None."""
    pdo = _pdo_of(index)
    if pdo is not None:
        comm, mapping = pdo
        valid = not od[(comm, 1)][0] & PDO_NOT_VALID
        if index == comm and sub == 1 and valid and value & PDO_NOT_VALID == 0:
            if (value ^ od[(comm, 1)][0]) & 0x3FFFFFFF:
                return "range"  # a valid PDO's COB-ID is locked
        if index == mapping and valid:
            return "range"  # mapping of a valid PDO
        if index == mapping and sub >= 1 and od[(mapping, 0)][0] != 0:
            return "range"  # entries only while the mapping is disabled
        if index == mapping and sub == 0:
            if value > 8:
                return "range"
            bits = 0
            for s in range(1, value + 1):
                obj = od[(mapping, s)][0] >> 16
                if obj not in BITS or (od[(mapping, s)][0] & 0xFF) != BITS[obj]:
                    return "not_mappable"
                bits += BITS[obj]
            if bits > 64:
                return "pdo_length"
        if index == mapping and sub >= 1 and value and (value >> 16) not in BITS:
            return "not_mappable"
        if index == comm and sub == 2 and not (value <= 240 or value >= 252):
            return "range"
    if index == 0x6060 and not (0 < value <= 10 and SUPPORTED_MODES >> (value - 1) & 1):
        return "range"
    if index in (0x6007, 0x605A) and not -32768 <= value <= 32767:
        return "range"
    if index == 0x6007 and not 0 <= value <= 3:
        return "range"
    if index == 0x605A and value not in (0, 1, 2, 3, 5, 6, 7):
        return "range"
    return None


def sdo_server(drive, data: bytes) -> bytes:
    """The reply of ``drive`` (its ``od`` and hooks) to one SDO request (8 bytes)."""
    if len(data) != 8:
        return _abort(0, 0, ABORT["command"])
    command, index, sub = struct.unpack_from("<BHB", data)
    od = drive.od
    if (index, sub) not in od:
        exists = any(i == index for i, _ in od)
        return _abort(index, sub, ABORT["no_sub" if exists else "no_object"])
    value, kind, access = od[(index, sub)]
    fmt = TYPES[kind]
    size = struct.calcsize(fmt)
    if command == 0x40:  # upload
        if access == "wo":
            return _abort(index, sub, ABORT["write_only"])
        if index == 0x6041:
            value = drive.statusword
        raw = struct.pack(fmt, value).ljust(4, b"\0")
        return struct.pack("<BHB", 0x43 | (4 - size) << 2, index, sub) + raw
    if command & 0xE0 != 0x20:  # only expedited downloads: every object is <= 4 bytes
        return _abort(index, sub, ABORT["command"])
    if access == "ro":
        return _abort(index, sub, ABORT["read_only"])
    if not command & 0x02:  # segmented initiate: not for objects this small
        return _abort(index, sub, ABORT["command"])
    given = 4 - (command >> 2 & 0x3) if command & 0x01 else 4
    if given != size:
        return _abort(index, sub, ABORT["length"])
    (new,) = struct.unpack(fmt, data[4 : 4 + size])
    problem = _check_write(od, index, sub, new & 0xFFFFFFFF if kind == "u32" else new)
    if new in drive.unsupported.get(index, ()):
        problem = "range"  # a value this drive model does not implement
    if problem is not None:
        return _abort(index, sub, ABORT[problem])
    od[(index, sub)][0] = new
    drive.written(index, sub, new)
    return struct.pack("<BHBI", 0x60, index, sub, 0)
