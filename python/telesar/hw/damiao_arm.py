"""The arm on Damiao motors in MIT mode (OpenArm): pure torque over python-can, no brakes.

The arm interface of :class:`telesar.sim.MujocoArm` (read, write, enable, brake) for a
configuration whose buses are ``protocol = "damiao"`` (telesar.hw.config_damiao). Set-up
(:meth:`set_up`, by the register protocol on 0x7FF, one request at a time): each motor's
PMAX/VMAX/TMAX must be its configured model's and are refused otherwise; CTRL_MODE is set to
MIT, TIMEOUT to the configured watchdog, the error cleared; then the zero check: the first
feedback position (direction and zero_offset applied) must lie within the joint's limits (and
a margin, telesar.hw.damiao_checks), or the set-up refuses naming the joint and how to
re-zero: the motors count one turn about their saved zero at power-up [M4310], so a stale
zero, or a joint moved half a turn unpowered, reads a position that would drive it into its
stop.
:meth:`enable` enables each motor and sends it its holding torque at once (an enabled motor
never idles at zero torque). Each cycle :meth:`write` sends every motor one MIT frame, kp = kd
= 0 and t_ff on the nearest step of its 12-bit grid; each motor answers with one feedback frame
(it speaks only when spoken to), which :meth:`read` decodes; a motor that did not answer its
command ages the reading (``feedback_age``, counted in ``missed``). Faults are the feedback's
state (communication lost, over-temperature ...), reported as ``drive_fault``.

Stops without brakes (OpenArm's motors have none): :meth:`brake` holds the arm where the stop
found it, gravity of the last reading, a spring to that pose (:data:`HOLD_DEFLECTION`) and
damping (``stop_damping`` of [safety]), every cycle it is called, the motors enabled; that is
the category 0 stop of this backend, and the end of the supervisor's category 1 stop. It lasts
as long as the host runs: :meth:`close` disables the motors, and a host that dies leaves them
to their TIMEOUT, after which they give zero torque: either way the arm drops, as OpenArm does
when its power or host is gone.
"""

from __future__ import annotations

import contextlib
import time

import can
import numpy as np

import telesar._core as _core
from telesar.arm import ArmReading
from telesar.hw import damiao as dm
from telesar.hw.can_arm import open_buses
from telesar.hw.config import RobotConfig
from telesar.hw.damiao_checks import MotorError, check_model, check_zero, silent
from telesar.model import ArmModel

REPLY_TIMEOUT = 0.1  # [s] wall time a motor has to answer a register request or special frame
# The hold of a stop springs each joint back to where the stop found it, its whole torque limit
# at this deflection [rad] (a brake's slip torque, in the same spirit): without the spring the
# arm would creep under the torque grid's rounding and the feedback's truncation.
HOLD_DEFLECTION = 0.5


class DamiaoArm:
    """Args as :class:`telesar.hw.can_arm.CanArm`'s: config, model, wrist_sensor (None: the
    Damiao buses carry no F/T sensor: a model without a hand, the wrench zero),
    interface/channels overrides or ready ``buses``, ``clock`` [s], ``feedback_timeout`` [s]
    per read, ``reply_timeout`` [s] per set-up reply."""

    def __init__(
        self,
        config: RobotConfig,
        model: ArmModel,
        wrist_sensor=None,
        interface: str | None = None,
        channels: dict[str, str] | None = None,
        buses: dict[str, can.BusABC] | None = None,
        clock=time.monotonic,
        feedback_timeout: float = 0.02,
        reply_timeout: float = REPLY_TIMEOUT,
    ) -> None:
        if config.protocol != "damiao":
            raise ValueError(f"{config.path}: its buses speak {config.protocol}, not damiao")
        self.config, self.arm, self.clock = config, model, clock
        # No F/T sensor on a Damiao bus: the wrench reads zero, through a sensor model without
        # a hand (so the controllers run, without force feedback; force limits never fire).
        self.wrist_sensor = _core.WristSensor() if wrist_sensor is None else wrist_sensor
        self.dt, self.joints = 1.0 / config.control_rate, config.joints
        self.feedback_timeout, self.reply_timeout = feedback_timeout, reply_timeout
        self.buses = buses or open_buses(config, interface, channels)
        self.limits = [j.limits for j in self.joints]
        self._index = {(j.bus, j.master_id): i for i, j in enumerate(self.joints)}
        n = len(self.joints)
        self.q, self.qd, self.tau = np.zeros(n), np.zeros(n), np.zeros(n)  # [rad, rad/s, N m]
        self.status = np.full(n, -1)  # state code of each motor's last feedback; -1: none yet
        self.temperatures = np.zeros((n, 2))  # [degC] MOSFETs, rotor
        self.sent = np.zeros(n)  # [N m] joint torques of the last cycle, on the motors' grids
        self.missed = np.zeros(n, dtype=int)  # cycles a motor left its command unanswered
        self._fresh, self._age = np.zeros(n, dtype=bool), np.zeros(n, dtype=int)
        self._replies: dict[tuple[int, int], int | float] = {}  # (joint, register) -> value
        self._waiting: frozenset[tuple[int, int]] = frozenset()  # requests awaiting a reply
        self._counted = True  # the last cycle's silent motors are counted in missed
        self.damping = np.broadcast_to(config.safety_limits(model).stop_damping, (n,)).copy()
        self.enabled = self.holding = False
        self.q_hold = np.zeros(n)  # [rad] the pose a stop holds (latched as it begins)
        self.cycle, self._enabled_at = 0, 0
        self.malformed = self.unexpected = 0  # frames of a wrong length; frames for no one

    # Frames.
    def _send(self, bus: str, can_id: int, data: bytes) -> None:
        fd = self.config.buses[bus].fd
        msg = can.Message(arbitration_id=can_id, data=data, is_extended_id=False, is_fd=fd,
                          bitrate_switch=fd)  # fmt: skip
        self.buses[bus].send(msg)

    def _drain(self, timeout: float, until) -> bool:
        """Handles frames until ``until()`` or ``timeout`` [s, wall] passes; ``until()``."""
        deadline = time.monotonic() + timeout
        while True:
            got = False
            for name, bus in self.buses.items():
                msg = bus.recv(timeout=0)
                if msg is not None:
                    got = True
                    self._handle(name, msg)
            if until() or (time.monotonic() > deadline and not got):
                return until()
            if not got:
                time.sleep(5e-5)

    def _take_pending(self) -> None:
        """Handles what has arrived already, so that it is not taken for an answer to what is
        sent next (a Damiao answer carries no sequence number)."""
        self._drain(0.0, lambda: False)

    def _handle(self, bus: str, msg: can.Message) -> None:
        i = self._index.get((bus, msg.arbitration_id))
        if i is None or msg.is_extended_id or msg.is_remote_frame or msg.is_error_frame:
            self.unexpected += 1
            return
        data, j = bytes(msg.data), self.joints[i]
        if len(data) != 8:
            self.malformed += 1
            return
        # A register reply names the motor and the register it answers [OA; FW].
        if data[2] in (dm.READ, dm.WRITE) and data[0] | data[1] << 8 == j.can_id:
            if (i, data[3]) in self._waiting:
                self._replies[i, data[3]] = dm.decode_register_reply(data).value
                return
        if data[0] & 0xF != j.can_id & 0xF:  # feedback carries the id's low nibble
            self.unexpected += 1
            return
        fb = dm.decode_feedback(data, self.limits[i])
        self.q[i] = j.direction * fb.p + j.zero_offset
        self.qd[i], self.tau[i] = j.direction * fb.v, j.direction * fb.tau
        self.status[i], self.temperatures[i] = fb.state, (fb.t_mos, fb.t_rotor)
        self._fresh[i] = True

    def _register(self, i: int, request: bytes, rid: int) -> int | float:
        """Sends a register request for joint i, returns the value the motor answers."""
        self._take_pending()
        self._waiting = frozenset({(i, rid)})
        self._replies.pop((i, rid), None)
        self._send(self.joints[i].bus, dm.REGISTER_CAN_ID, request)
        try:
            if not self._drain(self.reply_timeout, lambda: (i, rid) in self._replies):
                raise silent(self.joints[i], self._bus(i), f"register {rid}")
        finally:
            self._waiting = frozenset()
        return self._replies[i, rid]

    def _special(self, i: int, name: str) -> int:
        """Sends a special frame to joint i's motor; the state code of its answer."""
        self._take_pending()
        self._fresh[i] = False
        self._send(self.joints[i].bus, self.joints[i].can_id, dm.special_frame(name))
        if not self._drain(self.reply_timeout, lambda: bool(self._fresh[i])):
            raise silent(self.joints[i], self._bus(i), f"the {name} frame")
        return int(self.status[i])

    def _bus(self, i: int):
        return self.config.buses[self.joints[i].bus]

    # Set-up.
    def set_up(self, which: list[int] | None = None) -> None:
        """Registers, clear error and the zero check of the motors ``which`` (default all),
        left disabled. Raises MotorError naming the joint."""
        which = list(range(len(self.joints))) if which is None else which
        for i in which:
            j = self.joints[i]
            read = {rid: self._register(i, dm.read_register(j.can_id, rid), rid)
                    for rid in (dm.PMAX, dm.VMAX, dm.TMAX, dm.CTRL_MODE)}  # fmt: skip
            check_model(j, (read[dm.PMAX], read[dm.VMAX], read[dm.TMAX]))
            for rid, value in (
                (dm.CTRL_MODE, dm.MODE_MIT),
                (dm.TIMEOUT, dm.timeout_ticks(j.timeout)),
            ):
                if self._register(i, dm.write_register(j.can_id, rid, value), rid) != value:
                    raise MotorError(f"{j.name}: the motor refused register {rid} = {value}")
            state = self._special(i, "clear_error")
            if state != dm.DISABLED:
                raise MotorError(f"{j.name}: still {dm.STATES.get(state, state)} after clear error")
        # The zero check, before any motor is enabled: a wrong reading would drive into a stop.
        for i in which:
            check_zero(self.joints[i], float(self.q[i]), self.config.path.name)

    def enable(self) -> None:
        """Set-up of the motors not enabled, then each enabled and sent its holding torque
        (gravity of its reading, damping) at once. Raises MotorError naming the joint."""
        self._take_pending()
        self._count_missed()
        todo = [i for i in range(len(self.joints)) if self.status[i] != dm.ENABLED]
        self.set_up(todo)
        self.q_hold = self.q.copy()
        hold = self._holding_torque()
        for i in todo:
            state = self._special(i, "enable")
            if state != dm.ENABLED:
                raise MotorError(f"{self.joints[i].name}: did not enable: {dm.STATES.get(state)}")
            self._fresh[i] = False  # its answer to the command is this cycle's feedback
            self._command(i, hold[i])
        self._cycle(hold, skip=set(todo))
        self.enabled, self.holding, self._enabled_at = True, False, self.cycle

    # The cycle.
    def _command(self, i: int, tau: float) -> None:
        j = self.joints[i]
        data = dm.encode_torque(j.direction * tau, self.limits[i])
        t_max, code = self.limits[i].t_max, dm.torque_code(j.direction * tau, self.limits[i])
        self.sent[i] = j.direction * dm.uint_to_float(code, -t_max, t_max, dm.T_BITS)
        self._send(j.bus, j.can_id, data)

    def _cycle(self, tau: np.ndarray, skip: set[int] = frozenset()) -> None:
        """One MIT frame per motor (those in ``skip`` were sent theirs already)."""
        if not skip:
            self._take_pending()
        self._count_missed()
        for i in range(len(self.joints)):
            if i not in skip:
                self._fresh[i] = False
                self._command(i, float(tau[i]))
        self.cycle += 1
        self._counted = False

    def _count_missed(self) -> None:
        if not self._counted:
            self.missed += ~self._fresh
            self._counted = True

    def _holding_torque(self) -> np.ndarray:
        """(dof,) [N m] gravity of the last reading, a spring to the held pose (``q_hold``,
        latched where the hold began), minus damping, within the torque limits."""
        limits = self.arm.torque_limits
        spring = limits / HOLD_DEFLECTION * (self.q_hold - self.q)
        tau = self.arm.gravity_torques(self.q) + spring - self.damping * self.qd
        return np.clip(np.nan_to_num(tau), -limits, limits)

    def write(self, tau: np.ndarray) -> None:
        """Torques (dof,) [N m] for the next cycle. Raises ValueError, sending nothing, for
        non-finite or out-of-limit torques; RuntimeError unless enabled (after brake():
        enable() again)."""
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (len(self.joints),) or not np.all(np.isfinite(tau)):
            raise ValueError(f"tau must be finite with shape ({len(self.joints)},)")
        if np.any(np.abs(tau) > self.arm.torque_limits * (1 + 1e-12)):
            raise ValueError("tau exceeds the torque limits")
        if not self.enabled:
            raise RuntimeError("the motors are not enabled: enable() before writing torques")
        self._cycle(tau)

    step = write  # the name the simulated loop uses

    def brake(self) -> None:
        """The stop of brakeless motors: they stay enabled and hold the arm where the first
        call found it (gravity, spring, damping), one cycle per call (see the module docstring)."""
        if not self.holding:
            self._take_pending()
            self.q_hold = self.q.copy()
        self.enabled, self.holding = False, True
        self._cycle(self._holding_torque())

    def read(self) -> ArmReading:
        """The feedback of the last cycle's commands (waits up to feedback_timeout)."""
        self._drain(self.feedback_timeout, lambda: bool(self._fresh.all()))
        self._count_missed()
        self._age = np.where(self._fresh, 0, self._age + 1)
        n = len(self.joints)
        return ArmReading(self.cycle * self.dt, self.q.copy(), self.qd.copy(), np.zeros(6),
                          self.tau.copy(), frozenset(f for f, _ in self.faults()),
                          int(self._age.max()) if n else 0, -1)  # fmt: skip

    def faults(self) -> list[tuple[str, str]]:
        """(fault name, what and which motor) from the motors' last feedback."""
        out = []
        answered = self.cycle > self._enabled_at
        for i, j in enumerate(self.joints):
            s, expect = int(self.status[i]), (self.enabled or self.holding) and answered
            # The core's rule (telesar/protocol/damiao.hpp), the C++ host's; no answer yet: s < 0.
            if not (expect if s < 0 else _core.damiao_drive_fault(s, expect)):
                continue
            what = dm.STATES.get(s, f"unknown state {s:#x}")
            why = "" if s >= dm.FAULT_MIN else ", not enabled"
            out.append(("drive_fault", f"{j.name}: {what}{why} (state {s:#x})"))
        return out

    def state_text(self, i: int, code: int | None = None) -> str:
        """The motor's last state (or the state ``code`` another host decoded) as ``hw check``
        prints it."""
        s = int(self.status[i] if code is None else code)
        return "no answer" if s < 0 else f"0x{s:X} ({dm.STATES.get(s, 'unknown')})"

    def emergencies(self) -> list[str]:
        """Damiao motors send no emergency messages: their faults are in the feedback."""
        return []

    def close(self) -> None:
        """Disables every motor (the arm, unsupported, drops) and closes the buses."""
        for j in self.joints:
            if self.enabled or self.holding:
                with contextlib.suppress(Exception):
                    self._send(j.bus, j.can_id, dm.special_frame("disable"))
        self.enabled = self.holding = False
        for bus in self.buses.values():
            with contextlib.suppress(Exception):
                bus.shutdown()


__all__ = ["DamiaoArm", "MotorError"]
