"""One simulated CiA 402 servo drive, as a standard device with factory defaults behaves.

The drive knows nothing of telesar's host: it starts with its factory
object dictionary (:data:`FACTORY`: every PDO valid with the CiA 402
predefined mappings, TPDOs event-driven (type 255), velocity in rpm
(0x60A9), no heartbeat, no watchdog, abort connection option 0 (no action),
quick stop option 0) and refuses what a real drive refuses: SDO aborts for
missing objects, read-only writes, wrong sizes, values out of range and PDO
re-mapping outside the CiA 301 procedure (destroy the PDO, sub 0 = 0, the
entries, sub 0 = n, create it). Its watchdogs are the ones the host
configures: the RPDO deadline (0x14xx:05) and the heartbeat consumer (0x1016),
both acting through 0x6007. Frames in, frames out; the clock is the caller's.

Power stage and brake: torque reaches the joint only in "operation enabled",
during a quick stop (the drive's own velocity loop decelerates the motor at
0x6085, then brakes) and while the brake closes after a controlled disable
(the last torque is held for the brake's engage time). A fault, "disable
voltage" or power loss cuts the torque at once: the spring brake then grips
after its engage time.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

from telesar.hw.sim_od import CST, RPM_UNIT, factory, sdo_server

NMT_STOPPED, NMT_OPERATIONAL, NMT_PRE_OPERATIONAL = 0x04, 0x05, 0x7F
VOLTAGE_ENABLED, REMOTE = 0x0010, 0x0200  # statusword bits 4 and 9, set by a powered drive
STILL = 0.01  # [rad/s] a quick stop has ended below this joint speed

# CiA 402 states: statusword pattern.
NOT_READY, SWITCH_ON_DISABLED, READY, SWITCHED_ON = 0x00, 0x40, 0x21, 0x23
OPERATION_ENABLED, QUICK_STOP_ACTIVE, FAULT_REACTION, FAULT = 0x27, 0x07, 0x0F, 0x08


@dataclass
class Motor:
    """What the drive moves: its joint through a gear, and the motor's spring brake."""

    gear_ratio: float  # motor turns per joint turn
    direction: int  # joint sense against the motor's
    counts_per_rev: int  # encoder increments per motor turn
    rated_torque: float  # [N m] motor
    zero_offset: float  # [rad] joint angle at encoder zero (the mounting)
    brake_engage_time: float = 0.02  # [s] from brake command to full grip
    velocity_bandwidth: float = 50.0  # [rad/s] the drive's own velocity loop (quick stop)


class SimDrive:
    """A CiA 402 node. ``handle`` takes a frame, ``cycle`` one period of the drive's clock."""

    def __init__(self, node: int, motor: Motor, inertia: float, dt: float) -> None:
        self.node, self.motor = node, motor
        self.inertia, self._dt = inertia, dt  # [kg m^2] joint side (the drive's tuning); [s] cycle
        self.q = self.qd = self.now = 0.0
        self.unsupported: dict[int, set[int]] = {}  # index -> values this model refuses
        self.power_on()

    # Power and NMT.
    def power_on(self) -> None:
        """Power-up (or NMT reset): factory object dictionary, boot-up message."""
        self.powered = True
        m = self.motor
        self.od = factory(self.node, round(m.rated_torque * 1000), m.counts_per_rev)
        self.nmt, self.state = NMT_PRE_OPERATIONAL, SWITCH_ON_DISABLED
        self.controlword, self.target, self.outbox = 0, 0, [(0x700 + self.node, b"\x00")]
        self.torque = 0.0  # [N m] joint torque applied now
        self.brake_since: float | None = self.now - m.brake_engage_time  # None: released
        self.hold_until = -1.0  # [s] a closing brake: the last torque held until then
        self.quick_stop: dict | None = None
        self.rpdo_seen: dict[int, float] = {}
        self.consumer_seen: float | None = None
        self.last_heartbeat = self.now
        self.sent: dict[int, bytes] = {}
        self.sync_count = 0
        self.emcy_active: set[int] = set()

    def value(self, index: int, sub: int = 0) -> int:
        return self.od[(index, sub)][0]

    def optional(self, index: int, sub: int = 0) -> int:
        """The value of an object a drive model may lack (0 then: the function is off)."""
        entry = self.od.get((index, sub))
        return 0 if entry is None else entry[0]

    @property
    def statusword(self) -> int:
        return self.state | VOLTAGE_ENABLED | REMOTE

    def _emcy(self, code: int) -> None:
        self.emcy_active.add(code)
        self.od[(0x1001, 0)][0] = 0x01 if code else 0
        self.outbox.append((0x080 + self.node, struct.pack("<HB5x", code, 0x01 if code else 0)))

    def fault(self, code: int) -> None:
        """A drive error: EMCY, fault state, torque off, the brake drops."""
        self._emcy(code)
        self.od[(0x603F, 0)][0] = code
        if self.state != FAULT:
            self.state = FAULT
            self._power_off(self.now)

    def _power_off(self, now: float) -> None:
        self.torque, self.quick_stop, self.hold_until = 0.0, None, -1.0
        if self.brake_since is None:
            self.brake_since = now

    def _close_brake(self, now: float) -> None:
        """A controlled disable: the brake closes while the last torque holds the joint."""
        self.quick_stop = None
        if self.brake_since is None:
            self.brake_since, self.hold_until = now, now + self.motor.brake_engage_time

    def nmt_command(self, command: int) -> None:
        if command == 0x01:
            self.nmt = NMT_OPERATIONAL
        elif command == 0x02:
            self.nmt = NMT_STOPPED
            self._abort_connection()
        elif command == 0x80:
            self.nmt = NMT_PRE_OPERATIONAL
        elif command in (0x81, 0x82):  # reset node / communication
            self._power_off(self.now)
            self.power_on()

    # CiA 402 state machine.
    def command(self, cw: int) -> None:
        reset_edge = cw & 0x80 and not self.controlword & 0x80
        self.controlword = cw
        s = self.state
        if s in (FAULT, FAULT_REACTION):
            if reset_edge and s == FAULT:
                self.state = SWITCH_ON_DISABLED
                self.od[(0x603F, 0)][0] = 0
                self.emcy_active.clear()
                self._emcy(0x0000)  # error reset / no error
            return
        if cw & 0x02 == 0:  # disable voltage: transitions 7, 9, 10, 12
            if s == OPERATION_ENABLED or s == QUICK_STOP_ACTIVE:
                self._power_off(self.now)
            self.state = SWITCH_ON_DISABLED
        elif cw & 0x04 == 0:  # quick stop: 7, 10, 11
            if s == OPERATION_ENABLED:
                self._begin_quick_stop()
            elif s != QUICK_STOP_ACTIVE:
                self.state = SWITCH_ON_DISABLED
        elif cw & 0x0F == 0x06:  # shutdown: 2, 6, 8
            if s == OPERATION_ENABLED:
                self._close_brake(self.now)
            if s in (SWITCH_ON_DISABLED, SWITCHED_ON, OPERATION_ENABLED):
                self.state = READY
        elif cw & 0x0F == 0x07:  # switch on 3, disable operation 5
            if s == OPERATION_ENABLED:
                self._close_brake(self.now)
            if s in (READY, OPERATION_ENABLED):
                self.state = SWITCHED_ON
        elif cw & 0x0F == 0x0F:  # enable operation 4 (3 + 4 from ready), 16
            enabled_ok = self.value(0x6061) == CST
            if s == READY:
                self.state = OPERATION_ENABLED if enabled_ok else SWITCHED_ON
            elif s == SWITCHED_ON and enabled_ok:
                self.state = OPERATION_ENABLED
            elif s == QUICK_STOP_ACTIVE and self.value(0x605A) in (5, 6, 7, 8):
                self.state = OPERATION_ENABLED
            if self.state == OPERATION_ENABLED:
                self.brake_since, self.hold_until, self.quick_stop = None, -1.0, None

    def _begin_quick_stop(self) -> None:
        option = self.value(0x605A)
        self.state = QUICK_STOP_ACTIVE
        if option == 0 or option not in (1, 2, 3, 5, 6, 7):
            self._power_off(self.now)
            self.state = SWITCH_ON_DISABLED
            return
        m = self.motor
        decel = self.value(0x6085) * 2 * math.pi / 60 / m.gear_ratio  # [rad/s^2] joint
        self.quick_stop = {"decel": max(decel, 1e-3), "integral": self.torque, "v_ref": None}

    def _abort_connection(self) -> None:
        """0x6007: what a lost host (heartbeat, RPDO deadline, NMT stop) makes the drive do."""
        option = self.value(0x6007)
        if option == 1:
            self.fault(0x8100)
        elif option == 2 and self.state != FAULT:
            self.command(0x00)
        elif option == 3 and self.state == OPERATION_ENABLED:
            self._begin_quick_stop()

    # Frames in.
    def written(self, index: int, sub: int, value: int) -> None:
        """What an accepted SDO write does beyond storing the value."""
        if index == 0x6040:
            self.command(value)
        elif index == 0x6060:
            self.od[(0x6061, 0)][0] = value  # the mode display follows
        elif index == 0x1016:
            self.consumer_seen = None  # consumption starts with the next heartbeat

    def receive(self, can_id: int, data: bytes) -> None:
        if not self.powered:
            return
        if can_id == 0x600 + self.node:
            self.outbox.append((0x580 + self.node, sdo_server(self, data)))
            return
        consumer = self.optional(0x1016, 1)
        if consumer and can_id == 0x700 + (consumer >> 16 & 0x7F) and len(data) == 1:
            self.consumer_seen = self.now
            return
        if self.nmt != NMT_OPERATIONAL:
            return
        for k in range(4):
            cob = self.value(0x1400 + k, 1)
            if cob & (1 << 31) or cob & 0x7FF != can_id:
                continue
            mapping = [self.value(0x1600 + k, s) for s in range(1, self.value(0x1600 + k) + 1)]
            if sum(e & 0xFF for e in mapping) != 8 * len(data):
                self._emcy(0x8210)  # PDO not processed: length error
                return
            self.rpdo_seen[k] = self.now
            offset = 0
            for e in mapping:
                index, bits = e >> 16, e & 0xFF
                signed = index in (0x6071, 0x60FF, 0x6060)
                value = int.from_bytes(data[offset : offset + bits // 8], "little", signed=signed)
                offset += bits // 8
                if index == 0x6040:
                    self.command(value)
                elif index == 0x6071:
                    self.target = value
                elif index == 0x6060:
                    self.od[(0x6060, 0)][0] = self.od[(0x6061, 0)][0] = value

    def sync(self) -> None:
        """A SYNC: synchronous TPDOs (types 1..240) every n-th SYNC, sampled now."""
        if not self.powered or self.nmt != NMT_OPERATIONAL:
            return
        self.sync_count += 1
        for k in range(4):
            kind = self.value(0x1800 + k, 2)
            if 1 <= kind <= 240 and self.sync_count % kind == 0:
                self._send_tpdo(k)

    # Frames out.
    def _object(self, index: int) -> int:
        m = self.motor
        counts_per_rad = m.gear_ratio * m.counts_per_rev / (2 * math.pi) * m.direction
        if index == 0x6041:
            return self.statusword
        if index == 0x6064:
            return _i32(round((self.q - m.zero_offset) * counts_per_rad))
        if index == 0x606C:
            return _i32(round(self.qd * m.gear_ratio * m.direction / velocity_unit(self)))
        if index == 0x6077:
            return _i16(round(self.torque / (m.rated_torque * m.gear_ratio * m.direction) * 1000))
        return self.od[(index, 0)][0]

    def _tpdo(self, k: int) -> tuple[int, bytes] | None:
        cob = self.value(0x1800 + k, 1)
        if cob & (1 << 31):
            return None
        out = b""
        for s in range(1, self.value(0x1A00 + k) + 1):
            e = self.value(0x1A00 + k, s)
            bits, value = e & 0xFF, self._object(e >> 16)
            out += (value & ((1 << bits) - 1)).to_bytes(bits // 8, "little")
        return cob & 0x7FF, out

    def _send_tpdo(self, k: int) -> None:
        frame = self._tpdo(k)
        if frame is not None:
            self.outbox.append(frame)
            self.sent[k] = frame[1]

    def timers(self, now: float) -> None:
        """The drive's clock reached ``now`` [s]: heartbeat, watchdogs, event-driven TPDOs."""
        self.now = now
        if not self.powered:
            return
        self._timers(now)
        if self.nmt == NMT_OPERATIONAL:
            for k in range(4):
                if self.value(0x1800 + k, 2) >= 254:
                    frame = self._tpdo(k)
                    if frame is not None and self.sent.get(k) != frame[1]:
                        self._send_tpdo(k)

    def output(self, q: float, qd: float) -> float:
        """The joint torque [N m] for the coming period, with the joint at q [rad], qd [rad/s]."""
        self.q, self.qd = q, qd
        if not self.powered:
            return 0.0
        m = self.motor
        limit = self.value(0x6072) / 1000 * m.rated_torque * m.gear_ratio
        if self.state == OPERATION_ENABLED:
            self.torque = self.target / 1000 * m.rated_torque * m.gear_ratio * m.direction
        elif self.quick_stop is not None:
            self._quick_stop_step(qd, limit)
        elif self.now >= self.hold_until:
            self.torque = 0.0
        self.torque = max(-limit, min(limit, self.torque))
        return self.torque

    def power_loss(self) -> None:
        """Power gone: silent on the bus, torque off, the spring brake drops."""
        self._power_off(self.now)
        self.powered = False

    def braked(self, now: float) -> bool:
        """The brake grips (commanded at least its engage time ago)."""
        since = self.brake_since
        return since is not None and now >= since + self.motor.brake_engage_time

    def _quick_stop_step(self, qd: float, limit: float) -> None:
        """The drive's velocity loop brings the joint to rest at the quick-stop deceleration."""
        qs, dt = self.quick_stop, self._dt
        if qs["v_ref"] is None:
            qs["v_ref"] = qd
        v = qs["v_ref"]
        qs["v_ref"] = math.copysign(max(abs(v) - qs["decel"] * dt, 0.0), v)
        bw, inertia = self.motor.velocity_bandwidth, self.inertia
        error = qs["v_ref"] - qd
        qs["integral"] = max(-limit, min(limit, qs["integral"] + inertia * bw**2 / 4 * error * dt))
        self.torque = qs["integral"] + inertia * bw * error
        if qs["v_ref"] == 0.0 and abs(qd) < STILL:
            option = self.value(0x605A)
            self._close_brake(self.now)
            if option in (1, 2, 3):
                self.state = SWITCH_ON_DISABLED

    def _timers(self, now: float) -> None:
        period = self.value(0x1017) / 1000
        if period > 0 and now - self.last_heartbeat >= period - 1e-9:
            self.last_heartbeat = now
            self.outbox.append((0x700 + self.node, bytes([self.nmt])))
        consumer = self.optional(0x1016, 1)
        timeout = (consumer & 0xFFFF) / 1000
        if timeout > 0 and self.consumer_seen is not None and now - self.consumer_seen > timeout:
            self.consumer_seen = None
            self._emcy(0x8130)  # heartbeat consumer: the host is lost
            self._abort_connection()
        for k, seen in list(self.rpdo_seen.items()):
            deadline = self.optional(0x1400 + k, 5) / 1000
            if deadline > 0 and self.nmt == NMT_OPERATIONAL and now - seen > deadline:
                del self.rpdo_seen[k]
                self._emcy(0x8250)  # RPDO timeout
                self._abort_connection()


def velocity_unit(drive: SimDrive) -> float:
    """[rad/s of the motor] per unit of 0x606C, from 0x60A9 (prefix, unit, time)."""
    code = drive.od.get((0x60A9, 0), [RPM_UNIT])[0]  # without 0x60A9: rpm, fixed
    prefix = struct.unpack("b", bytes([code >> 24 & 0xFF]))[0]
    unit, per = code >> 16 & 0xFF, code >> 8 & 0xFF
    counts = drive.motor.counts_per_rev
    angle = {0xB4: 2 * math.pi, 0x10: 1.0, 0x41: math.pi / 180, 0xB5: 2 * math.pi / counts}[unit]
    return angle * 10.0**prefix / {0x03: 1.0, 0x47: 60.0}[per]


def _i32(v: int) -> int:
    return max(-(2**31), min(2**31 - 1, v))


def _i16(v: int) -> int:
    return max(-32768, min(32767, v))
