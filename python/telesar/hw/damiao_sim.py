"""One simulated Damiao motor in MIT mode, as the device behaves with its factory defaults.

Frames in, frames out, and the clock is the caller's (t [s], simulated). The motor reads its
shaft from a callback (p [rad], v [rad/s], output side) and hands its torque [N m] to another,
so that it can move a MuJoCo joint. Behaviour and sources (keys of :mod:`telesar.hw.damiao`):

- power-up: disabled (state 0), registers from flash (factory: ESC_ID 1, MST_ID 0, TIMEOUT 0 =
  off, CTRL_MODE 1 = MIT [FW app_config.c; M4310 "MasterID ... 默认为0"]); the position is
  single-turn absolute on the output shaft [M4310 "输出轴单圈绝对位置"]: within [-pi, pi) of the
  saved zero (the interval is an assumption here), counted multi-turn from there;
- it talks only when spoken to: each 8-byte frame whose id's low byte is its ESC_ID gets one
  feedback frame on MST_ID, enabled or not [FW interrupts.c mcan1_receive_irq]; disabled, or for
  another mode's id family, it answers a MIT command without obeying it (state 0 in the reply)
  [FW can_protocol.c CAN_COMMAND_FEEDBACK_ONLY]; other lengths are ignored here;
- enable only without a fault (state < 2); disable keeps a fault's code; clear error returns to
  disabled; set zero makes the present position 0 and saves that zero to flash [FW
  app_commands.c]; leaving the enabled state clears the command;
- communication loss: enabled with TIMEOUT > 0, more than TIMEOUT x 50 us without a frame
  addressed to it (register frames do not count) gives state 0xD, disabled, torque 0, enable
  refused until clear error [FW safety.c, motor_control.c];
- torque: kp (p_des - p) + kd (v_des - v) + t_ff with the command's fields on their grids as the
  motor decodes them, clamped to +-TMAX (the firmware clamps the q current at its own current
  limit; TMAX is the most the feedback can report); the sum is not re-quantised [FW
  prepare_current_controllers]; the feedback reports it on the 12-bit grid, unfiltered (the
  firmware low-passes velocity and torque); other control modes are not modelled (torque 0);
- registers on 0x7FF [FW parameter_protocol.c]: a write is answered with the register's value
  after it (a refused write echoes the old value), a register not modelled here not at all, a
  save only while disabled, with a 4-byte acknowledgement.
"""

from __future__ import annotations

import math
import numbers
import os
import select
import struct
from collections.abc import Callable, Mapping, Sequence

from telesar.data import GEAR_RATIOS
from telesar.hw import damiao as dm
from telesar.hw.fdbus import CAN_SFF_MASK, pack_frame, unpack_frame

TWO_PI = 2.0 * math.pi
TIME_TOLERANCE = 1e-9  # [s] a command exactly TIMEOUT after the last one is still in time
ZERO = dm.MitCommand(0.0, 0.0, 0.0, 0.0, 0.0)
# Gear ratio (register 20, read-only) [FW app_profile.h; SE].
# Factory registers [FW app_config.c app_config_load_defaults]; a DM4340P reads back the same UV,
# OT, OC, ACC, DEC, MAX_SPD and TIMEOUT [OA #146's register dump].
FACTORY = {dm.UV_VALUE: 15.0, 1: 0.0, dm.OT_VALUE: 100.0, dm.OC_VALUE: 0.8, dm.ACC: 2.0,
           dm.DEC: -2.0, dm.MAX_SPD: 600.0, dm.MST_ID: 0, dm.ESC_ID: 1, dm.TIMEOUT: 0,
           dm.CTRL_MODE: dm.MODE_MIT, dm.CAN_BR: 4}  # fmt: skip
# What a write accepts [FW write_register]. CAN_BR: [0, 11] there, [0, 9] in [OA], [0, 4] in [JX].
ACCEPTS: dict[int, Callable[[float], bool]] = {
    dm.UV_VALUE: lambda x: x > 10.0, 1: lambda x: x >= 0.0,
    dm.OT_VALUE: lambda x: 80.0 <= x < 200.0, dm.OC_VALUE: lambda x: 0.0 < x < 1.0,
    dm.ACC: lambda x: x > 0.0, dm.DEC: lambda x: x < 0.0, dm.MAX_SPD: lambda x: x > 0.0,
    dm.MST_ID: lambda x: True, dm.ESC_ID: lambda x: True, dm.TIMEOUT: lambda x: True,
    dm.CTRL_MODE: lambda x: 1 <= x <= 4, dm.PMAX: lambda x: x > 0.0, dm.VMAX: lambda x: x > 0.0,
    dm.TMAX: lambda x: x > 0.0, dm.CAN_BR: lambda x: x <= 11,
}  # fmt: skip
Shaft = Callable[[], tuple[float, float]]


def motor_float_to_uint(x: float, x_min: float, x_max: float, bits: int) -> int:
    """The motor's own map for feedback: no clamp, truncation toward zero, the low bits kept
    [FW motor_math.c: it "extrapolates outside the configured range ... does not clamp"], so a
    position past P_MAX wraps to the other end of the range."""
    full = (1 << bits) - 1
    return math.trunc((x - x_min) * full / (x_max - x_min)) & full


def encode_feedback(can_id: int, state: int, p: float, v: float, tau: float, t_mos: float,
                    t_rotor: float, limits: dm.MotorLimits) -> bytes:  # fmt: skip
    """The motor's feedback bytes: D[0] = ID | ERR << 4 (the id's low byte, not masked to 4 bits
    [FW encode_feedback]; [M4310]'s "取CAN_ID 的低8位" cannot fit a nibble), POS 16 bits, VEL and
    T 12 bits, T_MOS and T_Rotor [degC, a byte each, truncated]."""
    L = limits
    pu = motor_float_to_uint(p, -L.p_max, L.p_max, dm.P_BITS)
    vu = motor_float_to_uint(v, -L.v_max, L.v_max, dm.V_BITS)
    tu = motor_float_to_uint(tau, -L.t_max, L.t_max, dm.T_BITS)
    d0 = ((can_id & 0xFF) | (state & 0xF) << 4) & 0xFF
    temps = (math.trunc(t_mos) & 0xFF, math.trunc(t_rotor) & 0xFF)
    return bytes((d0, pu >> 8, pu & 0xFF, vu >> 4, (vu & 0xF) << 4 | tu >> 8, tu & 0xFF, *temps))


class SimulatedDamiaoMotor:
    """A Damiao motor on a CAN bus: ``handle`` takes a frame, ``step`` a control period.

    ``shaft`` is read at power-up too. ``saved``: registers saved to flash before (e.g. the ids
    set at commissioning); ``zero`` [rad]: the shaft angle of the saved encoder zero; ``t_mos``,
    ``t_rotor`` [degC]: what the feedback reports."""

    def __init__(self, model: str, shaft: Shaft, torque: Callable[[float], object], *,
                 saved: Mapping[int, int | float] | None = None, zero: float = 0.0,
                 t_mos: float = 25.0, t_rotor: float = 25.0) -> None:  # fmt: skip
        limits = dm.limits_for(model)
        self.model, self._shaft, self._torque_out = model, shaft, torque
        self.t_mos, self.t_rotor = _finite("t_mos", t_mos), _finite("t_rotor", t_rotor)
        self.registers = {**FACTORY, dm.GEAR_RATIO: GEAR_RATIOS[model], dm.PMAX: limits.p_max,
                          dm.VMAX: limits.v_max, dm.TMAX: limits.t_max}  # fmt: skip
        for rid, value in (saved or {}).items():
            kind = int if rid in dm.UINT_REGISTERS else numbers.Real
            if rid not in ACCEPTS or not isinstance(value, kind) or not ACCEPTS[rid](value):
                raise ValueError(f"saved register {rid!r} = {value!r} is not one a motor accepts")
            self._write(rid, value)
        self.flash, self.flash_zero = dict(self.registers), _finite("zero", zero)
        self.now, self.powered, self.state = 0.0, False, dm.DISABLED
        self.power_on(0.0)

    @property
    def limits(self) -> dm.MotorLimits:
        """The mapping ranges in force (registers PMAX, VMAX, TMAX)."""
        r = self.registers
        return dm.MotorLimits(r[dm.PMAX], r[dm.VMAX], r[dm.TMAX], self.model)

    @property
    def enabled(self) -> bool:
        return self.powered and self.state == dm.ENABLED

    def position(self, q: float) -> float:
        """The position [rad] the motor reports with its shaft at q [rad]."""
        return q - self.zero - TWO_PI * self.turns

    # Power.
    def power_on(self, t: float) -> None:
        """Power-up at t [s]: registers from flash, disabled, the position single-turn."""
        self._clock(t)
        self.powered, self.registers = True, dict(self.flash)
        self.state, self.command, self.torque = dm.DISABLED, ZERO, 0.0
        self.zero, self._seen = self.flash_zero, self.now
        q, _ = self._read_shaft()
        self.turns = math.floor((q - self.zero + math.pi) / TWO_PI)

    def power_off(self) -> None:
        """Power gone: silent, no torque; registers not saved are lost at the next power_on."""
        self.powered, self.state, self.command, self.torque = False, dm.DISABLED, ZERO, 0.0

    # Frames in.
    def handle(self, can_id: int, data: bytes, t: float) -> list[tuple[int, bytes]]:
        """A frame on the bus at t [s] (11-bit id, data bytes): the motor's replies (id, data)."""
        if not isinstance(can_id, int) or not 0 <= can_id <= 0x7FF:
            raise ValueError(f"can_id must be an 11-bit id in [0, 0x7FF], got {can_id!r}")
        data = bytes(data)
        self._clock(t)
        if not self.powered:
            return []
        if can_id & 0xFF == self.registers[dm.ESC_ID] & 0xFF:  # the filter's low byte [FW]
            return self._command(can_id, data)
        if can_id == dm.REGISTER_CAN_ID:
            return self._register(data)
        return []

    def _command(self, can_id: int, data: bytes) -> list[tuple[int, bytes]]:
        if len(data) != 8:
            return []
        if self.state < dm.FAULT_MIN:  # a latched fault keeps its age [FW safety.c]
            self._seen = self.now
        special = dm.special_command(data)
        if special == "enable":
            if self.state <= dm.ENABLED:  # refused with a fault latched [FW app_commands.c]
                self.state = dm.ENABLED
        elif special == "disable":
            self.state = dm.DISABLED if self.state == dm.ENABLED else self.state
            self._stop()
        elif special == "clear_error":
            self.state = dm.DISABLED
            self._stop()
        elif special == "set_zero":
            q, _ = self._read_shaft()
            self.zero = self.flash_zero = q
            self.turns = 0
            c = self.command
            self.command = dm.MitCommand(0.0, c.v, c.kp, c.kd, c.tau)
        elif can_id >> 8 == 0 and self.enabled and self.registers[dm.CTRL_MODE] == dm.MODE_MIT:
            self.command = dm.decode_mit(data, self.limits)
        return [self._feedback()]

    def _register(self, data: bytes) -> list[tuple[int, bytes]]:
        r = self.registers
        if len(data) != 8 or data[0] | data[1] << 8 != r[dm.ESC_ID]:
            return []
        op, rid = data[2], data[3]
        if op == dm.WRITE and rid in ACCEPTS:
            value = dm.register_value(rid, data[4:])
            if ACCEPTS[rid](value):
                self._write(rid, value)
        if op in (dm.READ, dm.WRITE) and rid in r:
            value = dm.register_bytes(rid, r[rid])
            return [(r[dm.MST_ID], struct.pack("<HBB", r[dm.ESC_ID], op, rid) + value)]
        if op == dm.SAVE and not self.enabled:
            self.flash = dict(r)
            return [(r[dm.MST_ID], struct.pack("<HBB", r[dm.ESC_ID], dm.SAVE, 0x01))]
        return []

    def _write(self, rid: int, value: int | float) -> None:
        if rid in (dm.MST_ID, dm.ESC_ID):
            value = int(value) & 0x7FF  # the firmware keeps the word AND 0x7FF
        elif rid in dm.UINT_REGISTERS:
            value = int(value)
        else:
            value = struct.unpack("<f", struct.pack("<f", value))[0]
        if rid == dm.CTRL_MODE and value != self.registers[rid]:
            self.command = ZERO  # a new mode starts from a cleared command [FW write_register]
        self.registers[rid] = value

    # Time and torque.
    def step(self, t: float) -> float:
        """The torque [N m] for the period from t [s], also handed to the torque callback."""
        self._clock(t)
        tau = 0.0
        if self.enabled and self.registers[dm.CTRL_MODE] == dm.MODE_MIT:
            q, v = self._read_shaft()
            c, t_max = self.command, self.limits.t_max
            tau = c.kp * (c.p - self.position(q)) + c.kd * (c.v - v) + c.tau
            tau = min(max(tau, -t_max), t_max)
        self.torque = tau
        self._torque_out(tau)
        return tau

    def _clock(self, t: float) -> None:
        """The motor's clock reaches t [s]: the communication-loss watchdog."""
        if not isinstance(t, numbers.Real) or not math.isfinite(t) or t < self.now:
            raise ValueError(f"t must be a finite time not before {self.now} s, got {t!r}")
        self.now = float(t)
        timeout = self.registers[dm.TIMEOUT] * dm.TIMEOUT_TICK
        if self.enabled and timeout > 0 and self.now - self._seen > timeout + TIME_TOLERANCE:
            self.state = dm.COMMUNICATION_LOST
            self._stop()

    def _stop(self) -> None:
        self.command, self.torque = ZERO, 0.0

    # Frames out.
    def _read_shaft(self) -> tuple[float, float]:
        q, v = self._shaft()
        return _finite("the shaft callback's p", q), _finite("the shaft callback's v", v)

    def _feedback(self) -> tuple[int, bytes]:
        q, v = self._read_shaft()
        r = self.registers
        data = encode_feedback(r[dm.ESC_ID], self.state, self.position(q), v, self.torque,
                               self.t_mos, self.t_rotor, self.limits)  # fmt: skip
        return r[dm.MST_ID], data


def _finite(name: str, x: float) -> float:
    if not isinstance(x, numbers.Real) or not math.isfinite(x):
        raise ValueError(f"{name} must be a finite number, got {x!r}")
    return float(x)


def serve(fd: int, motors: Sequence[SimulatedDamiaoMotor], t: float) -> int:
    """Deliver every frame waiting on ``fd`` (struct can_frame, as :mod:`telesar.hw.fdbus`) to
    every motor at t [s] and write their replies back; the number of frames read. Extended,
    remote and error frames are not Damiao's: skipped. (Replies are not fed to the other
    motors, as a real bus would: give each motor a master id no motor listens on.)"""
    count = 0
    while select.select([fd], [], [], 0)[0]:
        raw = os.read(fd, 72)
        if not raw:
            break
        count += 1
        frame = unpack_frame(raw)
        if frame is None or frame[2]:
            continue
        for motor in motors:
            for can_id, data in motor.handle(frame[0] & CAN_SFF_MASK, frame[1], t):
                os.write(fd, pack_frame(can_id, data))
    return count
