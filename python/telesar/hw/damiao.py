"""Damiao MIT-mode CAN protocol (DM-J4310-2EC, DM-J4340-2EC, DM-J8009-2EC): frames, no I/O.

Sources, cited below by key (each number carries one; disagreements are said where they are):
[M4310] dmBots/DM-J4310-2EC, "说明书/DM-J4310-2EC V1.1减速电机说明书V1.0.pdf" (2023-11-16);
[M4340] dmBots/DM-J4340-2EC, "manual/DM-J4340-2EC减速电机说明书V1.0.pdf" (2024-03-14);
[M8009] dmBots/DM-J8009-2EC, "Manual/DM-J8009-2EC减速电机说明书V1.0.pdf";
[OA] enactic/openarm_can: include/openarm/damiao_motor/dm_motor_constants.hpp,
src/openarm/damiao_motor/dm_motor_control.cpp, setup/cli/commands/*.cpp, commit 25f8f44 (#146);
[DMP] cmjang/DM_Control_Python, DM_CAN.py; [JX] jia-xie/python-damiao-driver,
docs/concept/communication-protocol.md and registers.md; [SE] Seeed wiki Damiao_Series.md
(Jessie219-web/wiki-documents); [FW] umeow0716/damiao_firmware, a reconstruction of the V3
motor firmware from its disassembly: app/src/{can_protocol,app_commands,safety,
parameter_protocol,app_config}.c, app/include/app_profile.h, common/src/motor_math.c.

Frames are classical CAN, 11-bit ids, 8 data bytes [M4310]. Commands go to the motor's CAN id
(ESC_ID; +0x100/+0x200/+0x300 for the other modes' frames [M4310, OA]); feedback and register
replies come on its master id (MST_ID) [M4310 "反馈帧ID ... MasterID", JX]; register requests go to
0x7FF [OA, DMP, JX, FW].
"""

from __future__ import annotations

import math
import numbers
import struct
from dataclasses import dataclass

import telesar._core as _core
from telesar.hw.bus_load import frame_bits

# MIT command ranges and bit widths: p 16 bits, v/kp/kd/tau 12 bits, kp [0, 500], kd [0, 5]
# [M4310 p.7 "Kp 的范围为[0,500]，Kd 的范围为[0,5]"; OA pack_mit_control_data; FW can_protocol.c].
# (The core's constants, telesar/protocol/damiao.hpp, which the C++ host uses.)
KP_MAX, KD_MAX = _core.DAMIAO_KP_MAX, _core.DAMIAO_KD_MAX  # [N m/rad], [N m s/rad]
P_BITS, V_BITS, KP_BITS, KD_BITS, T_BITS = _core.DAMIAO_BITS

# Special frames: seven 0xFF then the command byte, on the motor's CAN id [DMP; OA; FW
# can_protocol.c is_special_command]. Clear error 0xFB: [OA clear_error_commands.cpp; JX; FW].
# (Old firmware took enable on id ((mode - 1) << 2) + CAN id [DMP enable_old]: not modelled.)
SPECIAL = {"enable": 0xFC, "disable": 0xFD, "set_zero": 0xFE, "clear_error": 0xFB}

# Register protocol on id 0x7FF: D[0:2] the motor's CAN id (little endian), D[2] the operation,
# D[3] the register id, D[4:8] the value, little endian [OA; DMP; JX; FW parameter_protocol.c].
REGISTER_CAN_ID = 0x7FF
READ, WRITE, SAVE = 0x33, 0x55, 0xAA
# Register ids [OA RID; DMP DM_variable; JX registers.md; FW read_register agree].
UV_VALUE, OT_VALUE, OC_VALUE, ACC, DEC, MAX_SPD = 0, 2, 3, 4, 5, 6
MST_ID, ESC_ID, TIMEOUT, CTRL_MODE, GEAR_RATIO = 7, 8, 9, 10, 20
PMAX, VMAX, TMAX, CAN_BR = 21, 22, 23, 35
# uint32 registers; all others are float32 [OA is_in_ranges; DMP is_in_ranges].
UINT_REGISTERS = frozenset((7, 8, 9, 10, 13, 14, 15, 16, 35, 36))
# Read-only registers [OA motor_read_param_commands.cpp RID_INFO; JX registers.md].
READ_ONLY = frozenset((*range(11, 21), 36, *range(50, 56), 80, 81))
KNOWN_REGISTERS = frozenset((*range(0, 37), *range(50, 56), 80, 81))
# Control modes of register 10 [OA ControlMode; DMP Control_Type; FW motor_types.h].
MODE_MIT, MODE_POS_VEL, MODE_VEL, MODE_POS_FORCE = 1, 2, 3, 4
# CAN timeout register unit: 50 us [JX registers.md; SE "units: 50µs cycles"; FW safety.c counts
# it in the 20 kHz control tick]. The manuals only say "设定周期内" (within the set period) [M4310].
TIMEOUT_TICK = 50e-6  # [s]

# Feedback state nibble (D[0] >> 4). 0/1 [M4340 "0——失能；1——使能"; OA MotorError]; 8..E [M4310,
# M4340, M8009 故障类型]. The Seeed motorbridge tutorial lists 0..6 instead: not the vendor's.
STATES = {
    0x0: "disabled", 0x1: "enabled", 0x8: "over-voltage", 0x9: "under-voltage",
    0xA: "over-current", 0xB: "MOS over-temperature", 0xC: "rotor over-temperature",
    0xD: "communication lost", 0xE: "overload",
}  # fmt: skip
DISABLED, ENABLED, COMMUNICATION_LOST = 0x0, 0x1, 0xD
FAULT_MIN = 0x8  # codes from here on are faults [OA MOTOR_ERROR_THRESHOLD]


@dataclass(frozen=True)
class MotorLimits:
    """The MIT mapping ranges: position `[-p_max, p_max]` [rad], velocity [rad/s], torque [N m]."""

    p_max: float
    v_max: float
    t_max: float
    name: str = "custom"


# Factory PMAX/VMAX/TMAX [OA MOTOR_LIMIT_PARAMS; FW app_profile.h; JX; SE]. DM4340 V_MAX: 10 in
# [OA since #146 (a DM4340P reads back 10), FW, JX]; 8 in [DMP, SE, OA before #146].
CATALOGUE = {
    "DM-J4310-2EC": MotorLimits(12.5, 30.0, 10.0, "DM-J4310-2EC"),
    "DM-J4340-2EC": MotorLimits(12.5, 10.0, 28.0, "DM-J4340-2EC"),
    "DM-J8009-2EC": MotorLimits(12.5, 45.0, 54.0, "DM-J8009-2EC"),
}


def limits_for(model: str) -> MotorLimits:
    """The factory mapping ranges of a catalogue model."""
    if model not in CATALOGUE:
        raise ValueError(f"model {model!r} is not in the catalogue: {sorted(CATALOGUE)}")
    return CATALOGUE[model]


def _finite(name: str, x: float) -> float:
    if not isinstance(x, numbers.Real) or isinstance(x, bool) or not math.isfinite(x):
        raise ValueError(f"{name} must be a finite number, got {x!r}")
    return float(x)


def _check_map(x_min: float, x_max: float, bits: int) -> int:
    if not (math.isfinite(x_min) and math.isfinite(x_max) and x_max > x_min):
        raise ValueError(f"x_max must exceed x_min (both finite), got [{x_min}, {x_max}]")
    if not isinstance(bits, int) or not 1 <= bits <= 16:
        raise ValueError(f"bits must be an integer in [1, 16], got {bits!r}")
    return (1 << bits) - 1


def float_to_uint(x: float, x_min: float, x_max: float, bits: int) -> int:
    """The host's map: clamp to [x_min, x_max], scale to 2^bits - 1, truncate [OA
    double_to_uint]. ([DMP]'s LIMIT_MIN_MAX does not clamp: a Python no-op.) The core's
    (telesar/protocol/damiao.hpp), which the C++ host runs."""
    _check_map(x_min, x_max, bits)
    return _core.damiao_float_to_uint(_finite("x", x), x_min, x_max, bits)


def uint_to_float(u: int, x_min: float, x_max: float, bits: int) -> float:
    """The inverse map: u / (2^bits - 1) of the range above x_min [OA; DMP; FW]."""
    full = _check_map(x_min, x_max, bits)
    if not isinstance(u, int) or isinstance(u, bool) or not 0 <= u <= full:
        raise ValueError(f"u must be an integer in [0, {full}], got {u!r}")
    return _core.damiao_uint_to_float(u, x_min, x_max, bits)


def step(x_min: float, x_max: float, bits: int) -> float:
    """One quantisation step of a field [unit of x]: (x_max - x_min) / (2^bits - 1)."""
    return (x_max - x_min) / _check_map(x_min, x_max, bits)


def torque_step(limits: MotorLimits) -> float:
    """The torque quantum [N m] of a model: 2 T_MAX over 12 bits (DM-J4310-2EC: 4.9 mN m)."""
    return step(-limits.t_max, limits.t_max, T_BITS)


@dataclass(frozen=True)
class MitCommand:
    """One MIT command: p [rad], v [rad/s], kp [N m/rad], kd [N m s/rad], tau [N m]."""

    p: float
    v: float
    kp: float
    kd: float
    tau: float


def _fields(limits: MotorLimits) -> tuple[tuple[str, float, float, int, str], ...]:
    L = limits
    return (("p", -L.p_max, L.p_max, P_BITS, "rad"), ("v", -L.v_max, L.v_max, V_BITS, "rad/s"),
            ("kp", 0.0, KP_MAX, KP_BITS, "N m/rad"), ("kd", 0.0, KD_MAX, KD_BITS, "N m s/rad"),
            ("tau", -L.t_max, L.t_max, T_BITS, "N m"))  # fmt: skip


def encode_mit(p: float, v: float, kp: float, kd: float, tau: float, limits: MotorLimits) -> bytes:
    """The 8 data bytes of a MIT command: `p[15:8] p[7:0] v[11:4] v[3:0]|kp[11:8] kp[7:0]
    kd[11:4] kd[3:0]|t[11:8] t[7:0]` [M4310 p.7 "MIT 模式下控制帧"; OA]. A value outside its
    range is refused, not clamped: the motor would obey a different command."""
    values = []
    for (name, lo, hi, _, unit), x in zip(_fields(limits), (p, v, kp, kd, tau), strict=True):
        x = _finite(name, x)
        if not lo <= x <= hi:
            raise ValueError(f"{name} = {x} {unit} is outside [{lo}, {hi}] ({limits.name})")
        values.append(x)
    return _checked(_core.damiao_encode_mit(*values, *_ranges(limits)))


def _ranges(limits: MotorLimits) -> tuple[float, float, float]:
    return limits.p_max, limits.v_max, limits.t_max


def _checked(data: bytes) -> bytes:
    """A MIT command's bytes, refused if they are a special frame's."""
    # The motor tests for a special frame first [FW decode_command]: this would not be a command.
    if special_command(data) is not None:
        raise ValueError(f"these bytes are the {special_command(data)} frame, not a MIT command")
    return data


def torque_code(tau: float, limits: MotorLimits) -> int:
    """The 12-bit code of the grid point nearest tau [N m] (within +-T_MAX, finite, else
    ValueError): half a step at most from tau, where float_to_uint's truncation is a step."""
    return _core.damiao_torque_code(_in_range(tau, limits), *_ranges(limits))


def _in_range(tau: float, limits: MotorLimits) -> float:
    x = _finite("tau", tau)
    if not -limits.t_max <= x <= limits.t_max:
        raise ValueError(f"tau = {x} N m is outside +-{limits.t_max} N m ({limits.name})")
    return x


def encode_torque(tau: float, limits: MotorLimits) -> bytes:
    """A pure-torque MIT command: kp = kd = 0, p = v = 0 (no effect without gains), t_ff the
    grid point nearest tau [N m] (:func:`torque_code`); the C++ host's bytes."""
    return _checked(_core.damiao_encode_torque(_in_range(tau, limits), *_ranges(limits)))


def decode_mit(data: bytes, limits: MotorLimits) -> MitCommand:
    """A MIT command as the motor reads it (the inverse of encode_mit, on its grid)."""
    if len(data) != 8:
        raise ValueError(f"a MIT command has 8 data bytes, got {len(data)}")
    return MitCommand(*_core.damiao_decode_mit(bytes(data), *_ranges(limits)))


@dataclass(frozen=True)
class Feedback:
    """One feedback frame: state code (its meaning in .meaning), p [rad], v [rad/s], tau [N m],
    t_mos (driver MOSFETs) and t_rotor (coil) [degC], [M4310 p.6-7 "反馈帧"]."""

    motor_id: int  # D[0] low nibble: the CAN id's low 4 bits (ids above 15 alias the state [FW])
    state: int
    p: float
    v: float
    tau: float
    t_mos: int
    t_rotor: int

    @property
    def meaning(self) -> str:
        return STATES.get(self.state, f"unknown state {self.state:#x}")

    @property
    def fault(self) -> bool:
        return self.state >= FAULT_MIN


def decode_feedback(data: bytes, limits: MotorLimits) -> Feedback:
    """A feedback frame's fields [M4310 "ID|ERR<<4 POS[15:8] POS[7:0] VEL[11:4] VEL[3:0]|T[11:8]
    T[7:0] T_MOS T_Rotor"; OA parse_motor_state_data]. Register replies share the master id:
    the host must know which it asked for."""
    if len(data) != 8:
        raise ValueError(f"a feedback frame has 8 data bytes, got {len(data)}")
    return Feedback(*_core.damiao_decode_feedback(bytes(data), *_ranges(limits)))


def special_frame(name: str) -> bytes:
    """The 8 data bytes of a special frame: "enable", "disable", "set_zero", "clear_error"."""
    if name not in SPECIAL:
        raise ValueError(f"name must be one of {sorted(SPECIAL)}, got {name!r}")
    return b"\xff" * 7 + bytes((SPECIAL[name],))


def special_command(data: bytes) -> str | None:
    """The special frame's name if data is one (length 8, seven 0xFF, a known last byte)."""
    if len(data) != 8 or data[:7] != b"\xff" * 7:
        return None
    return next((name for name, code in SPECIAL.items() if code == data[7]), None)


def _can_id(can_id: int) -> int:
    if not isinstance(can_id, int) or not 0 <= can_id <= 0x7FF:
        raise ValueError(f"can_id must be an 11-bit id in [0, 0x7FF], got {can_id!r}")
    return can_id


def _rid(rid: int) -> int:
    if rid not in KNOWN_REGISTERS:
        raise ValueError(f"rid {rid!r} is not a documented register")
    return rid


def register_bytes(rid: int, value: int | float) -> bytes:
    """A register value on the wire: uint32 or float32, little endian [DMP; OA]."""
    if _rid(rid) in UINT_REGISTERS:
        if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value < 2**32:
            raise ValueError(f"register {rid} holds a uint32, got {value!r}")
        return struct.pack("<I", value)
    x = _finite("value", value)
    if abs(x) > 3.4028234663852886e38:
        raise ValueError(f"register {rid} holds a float32, {x} is beyond its range")
    return struct.pack("<f", x)


def register_value(rid: int, raw: bytes) -> int | float:
    """The value of 4 register bytes (uint32 or float32 by the register)."""
    if len(raw) != 4:
        raise ValueError(f"a register value has 4 bytes, got {len(raw)}")
    return struct.unpack("<I" if _rid(rid) in UINT_REGISTERS else "<f", bytes(raw))[0]


def read_register(can_id: int, rid: int) -> bytes:
    """Data of a read request (to REGISTER_CAN_ID): id L, id H, 0x33, rid, 0, 0, 0, 0."""
    return struct.pack("<HBB4x", _can_id(can_id), READ, _rid(rid))


def write_register(can_id: int, rid: int, value: int | float) -> bytes:
    """Data of a write request (RAM only until save); read-only registers are refused."""
    if _rid(rid) in READ_ONLY:
        raise ValueError(f"register {rid} is read-only")
    return struct.pack("<HBB", _can_id(can_id), WRITE, rid) + register_bytes(rid, value)


def save_registers(can_id: int) -> bytes:
    """Data of a save-to-flash request: id L, id H, 0xAA, then 0 [DMP] (0x01 in [JX]; the motor
    ignores `D[3]` [FW]). The motor saves only while disabled [FW; DMP disables first]."""
    return struct.pack("<HBB4x", _can_id(can_id), SAVE, 0)


@dataclass(frozen=True)
class RegisterReply:
    """A register reply on the master id: the motor's CAN id, operation, register, value (the
    register's value after the operation; None for a save's 4-byte acknowledgement [FW])."""

    can_id: int
    op: int
    rid: int
    value: int | float | None


def decode_register_reply(data: bytes) -> RegisterReply:
    """Reply layout: id L, id H, op (0x33/0x55), rid, value LE [OA parse_motor_param_data; FW]."""
    if len(data) >= 4 and data[2] == SAVE:
        return RegisterReply(data[0] | data[1] << 8, SAVE, data[3], None)
    if len(data) != 8 or data[2] not in (READ, WRITE):
        raise ValueError(f"not a register reply: {bytes(data).hex(' ')}")
    value = register_value(data[3], data[4:])
    return RegisterReply(data[0] | data[1] << 8, data[2], data[3], value)


# CAN_BR (register 35) codes by bit rate [bit/s]: classical CAN, and CAN FD by its data rate
# [OA setup/cli/commands/change_motor_baudrate_commands.cpp BAUDRATE_MAP; OpenArm's docs,
# "4. Motor Configuration"]. A motor takes a new rate at its next power-up [OA ibid.].
CAN_BR_CLASSIC = {125_000: 0, 200_000: 1, 250_000: 2, 500_000: 3, 1_000_000: 4}
CAN_BR_FD = {2_000_000: 5, 2_500_000: 6, 3_200_000: 7, 4_000_000: 8, 5_000_000: 9,
             8_000_000: 10, 10_000_000: 11}  # fmt: skip


def can_br_code(bitrate: int, data_bitrate: int | None = None) -> int:
    """The CAN_BR code of a bus: classical at ``bitrate``, or CAN FD at ``data_bitrate``."""
    table, rate = (CAN_BR_CLASSIC, bitrate) if data_bitrate is None else (CAN_BR_FD, data_bitrate)
    if rate not in table:
        raise ValueError(f"a Damiao motor has no CAN_BR code for {rate} bit/s: {sorted(table)}")
    return table[rate]


def timeout_ticks(seconds: float) -> int:
    """The CAN timeout register value for a communication-loss timeout [s] (0 = off)."""
    s = _finite("seconds", seconds)
    if not 0.0 <= s <= (2**32 - 1) * TIMEOUT_TICK:
        raise ValueError(f"seconds must be in [0, {(2**32 - 1) * TIMEOUT_TICK:.0f}], got {s}")
    return round(s / TIMEOUT_TICK)


# CAN FD, 11-bit id, bit-rate switch, worst-case stuffing (ISO 11898-1:2015). At the nominal rate:
# SOF, id, RRS, IDE, FDF, res, BRS (17 bits, up to 4 stuff bits), CRC delimiter, ACK, ACK
# delimiter, EOF, intermission (13). At the data rate: ESI, DLC (5), the data, the rest of the
# dynamic stuff bits (floor((22 + 8 n - 1) / 4) in all), stuff count (4), CRC (17 up to 16 bytes,
# else 21) and its fixed stuff bits (one per 4 bits: 6 or 7).
FD_LENGTHS = (*range(9), 12, 16, 20, 24, 32, 48, 64)
FD_NOMINAL_BITS = 17 + 4 + 13


def fd_frame_time(n_bytes: int, bitrate: float, data_bitrate: float) -> float:
    """Worst-case duration [s] of a CAN FD data frame (bitrates [bit/s]); 56.6 us for 8 bytes
    at 1 and 5 Mbit/s."""
    if n_bytes not in FD_LENGTHS:
        raise ValueError(f"n_bytes must be a CAN FD length {FD_LENGTHS}, got {n_bytes!r}")
    crc = 17 if n_bytes <= 16 else 21
    data_bits = 5 + 8 * n_bytes + (21 + 8 * n_bytes) // 4 - 4 + 4 + crc + math.ceil((4 + crc) / 4)
    return FD_NOMINAL_BITS / bitrate + data_bits / data_bitrate


def mit_bus_load(n_motors: int, rate: float, bitrate: float = 1e6,
                 data_bitrate: float | None = None) -> float:  # fmt: skip
    """Worst-case bus load of n_motors in MIT mode at rate [Hz]: per cycle and motor one command
    and one feedback, 8 bytes each. Classic CAN (data_bitrate None): frame_bits(8) = 135 bits
    each (telesar.hw.bus_load); CAN FD: fd_frame_time(8, bitrate, data_bitrate)."""
    if not isinstance(n_motors, int) or n_motors < 0:
        raise ValueError(f"n_motors must be a non-negative integer, got {n_motors!r}")
    rates = (("rate", rate), ("bitrate", bitrate), ("data_bitrate", data_bitrate))
    for name, x in rates if data_bitrate is not None else rates[:2]:
        if _finite(name, x) <= 0:
            raise ValueError(f"{name} must be positive, got {x}")
    if data_bitrate is None:
        return 2 * n_motors * rate * frame_bits(8) / bitrate
    return 2 * n_motors * rate * fd_frame_time(8, bitrate, data_bitrate)
