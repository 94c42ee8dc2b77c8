"""The real arm over CANopen: CiA 402 drives (cyclic synchronous torque) and a CAN F/T sensor.

The arm interface of :class:`telesar.sim.MujocoArm` (read, write, enable,
stop), over python-can. At :meth:`enable` the host sets up every drive by SDO
(the default PDO mapping of :mod:`telesar.hw.cia402`, mode 10, heartbeat
time), checks its rated torque against the configuration, starts it (NMT)
and walks the CiA 402 state machine to operation enabled. Each cycle,
:meth:`write` sends every drive's RPDO (controlword, target torque in per
mille of rated torque) and then one SYNC per bus, from this thread: if the
host stalls, nothing is sent and the drives' own watchdogs act (no kernel
periodic sending). :meth:`read` collects the TPDOs and F/T frames the SYNC
triggered and reports faults: heartbeat lost, EMCY, drive fault, and the
feedback's age in cycles.
"""

from __future__ import annotations

import struct
import time

import can
import numpy as np

from telesar.hw import cia402 as co
from telesar.hw.config import RobotConfig
from telesar.model import ArmModel
from telesar.sim.plant import ArmReading

HEARTBEAT_LOST_AFTER = 3.0  # heartbeat periods without a heartbeat


class CanArm:
    """Args:
    config: the robot configuration; model: the arm (joint order and limits);
    wrist_sensor: its model, for controllers that compensate the hand;
    interface, channels: python-can overrides (channels: bus name -> channel);
    feedback_timeout: [s] how long read() waits for a cycle's frames.
    """

    def __init__(
        self,
        config: RobotConfig,
        model: ArmModel,
        wrist_sensor=None,
        interface: str | None = None,
        channels: dict[str, str] | None = None,
        feedback_timeout: float = 0.02,
        sdo_timeout: float = 0.5,
    ) -> None:
        self.config, self.arm, self.wrist_sensor = config, model, wrist_sensor
        self.dt = 1.0 / config.control_rate
        self.feedback_timeout, self.sdo_timeout = feedback_timeout, sdo_timeout
        channels = channels or {}
        self.buses = {
            name: can.Bus(
                interface=interface or b.interface,
                channel=channels.get(name, b.channel),
                bitrate=b.bitrate,
            )
            for name, b in config.buses.items()
        }
        self.joints = config.joints
        n = len(self.joints)
        self._cpr = np.array(
            [
                j.gear_ratio * j.encoder_counts_per_rev / (2 * np.pi) * j.direction
                for j in self.joints
            ]
        )
        self._torque_unit = np.array(
            [j.gear_ratio * j.rated_torque * j.direction / 1000.0 for j in self.joints]
        )  # [N m per per mille]
        self._zero = np.array([j.zero_offset for j in self.joints])
        self.q, self.qd, self.tau = np.zeros(n), np.zeros(n), np.zeros(n)
        self.status = np.zeros(n, dtype=int)
        self.wrench_S = np.zeros(6)
        self._fresh = np.zeros((n, 2), dtype=bool)  # TPDO1, TPDO2 of this cycle
        self._ft_fresh = np.zeros(2, dtype=bool)
        self._age = np.zeros(n, dtype=int)
        self._heartbeat = np.full(n, time.monotonic())
        self._emcy: set[str] = set()
        self._sdo_reply: dict[int, bytes] = {}
        self._node_index = {(j.bus, j.node_id): i for i, j in enumerate(self.joints)}
        self.enabled, self.cycle, self._enabled_at = False, 0, 0
        self.malformed = 0  # frames of a wrong length, ignored

    # Frames in.
    def _drain(self, deadline: float, until=lambda: False) -> None:
        """Handles received frames until ``until()`` holds or the deadline passes, then
        whatever else is already queued (heartbeats, EMCY), so that faults are current."""
        while True:
            got = False
            for name, bus in self.buses.items():
                msg = bus.recv(timeout=0)
                if msg is not None:
                    got = True
                    self._handle(name, msg)
            if (until() or time.monotonic() > deadline) and not got:
                return
            if not got:
                time.sleep(5e-5)

    def _handle(self, bus: str, msg: can.Message) -> None:
        cid, data = msg.arbitration_id, bytes(msg.data)
        kind, node = cid & 0x780, cid & 0x07F
        i = self._node_index.get((bus, node))
        ft = self.config.ft_sensor
        if ft is not None and bus == ft.bus and cid in (ft.force_id, ft.torque_id):
            if len(data) != 6:
                self.malformed += 1
                return
            order = "<" if ft.byte_order == "little" else ">"
            counts = np.array(struct.unpack(order + "3h", data[:6]), dtype=float)
            if cid == ft.force_id:
                self.wrench_S[:3], self._ft_fresh[0] = counts * ft.force_scale, True
            else:
                self.wrench_S[3:], self._ft_fresh[1] = counts * ft.torque_scale, True
        elif i is None:
            return
        elif kind in (co.TPDO1_BASE, co.TPDO2_BASE) and len(data) != (
            4 if kind == co.TPDO1_BASE else 8
        ):
            self.malformed += 1
        elif kind == co.TPDO1_BASE and len(data) == 4:
            values = co.unpack_pdo(co.DEFAULT_MAPPING["tpdo1"], data)
            self.status[i] = values[0x6041]
            self.tau[i] = values[0x6077] * self._torque_unit[i]
            self._fresh[i, 0] = True
        elif kind == co.TPDO2_BASE and len(data) == 8:
            values = co.unpack_pdo(co.DEFAULT_MAPPING["tpdo2"], data)
            self.q[i] = values[0x6064] / self._cpr[i] + self._zero[i]
            self.qd[i] = values[0x606C] / self._cpr[i]
            self._fresh[i, 1] = True
        elif kind == co.HEARTBEAT_BASE:
            self._heartbeat[i] = time.monotonic()
        elif kind == co.EMCY_BASE and len(data) >= 2:
            self._emcy.add(f"{self.joints[i].name}: 0x{struct.unpack('<H', data[:2])[0]:04X}")
        elif kind == co.SDO_TX_BASE:
            self._sdo_reply[i] = data

    # Set-up by SDO.
    def _sdo(self, i: int, request: bytes) -> bytes:
        j = self.joints[i]
        self._sdo_reply.pop(i, None)
        self._send(j.bus, co.SDO_RX_BASE + j.node_id, request)
        self._drain(time.monotonic() + self.sdo_timeout, lambda: i in self._sdo_reply)
        reply = self._sdo_reply.pop(i, None)
        if reply is None:
            raise RuntimeError(
                f"drive '{j.name}' (node {j.node_id} on {j.bus}) does not answer SDO"
            )
        if reply[0] == 0x80:
            code = struct.unpack_from("<I", reply, 4)[0]
            raise RuntimeError(
                f"drive '{j.name}' refused SDO 0x{request[2] << 8 | request[1]:04X}: "
                f"abort 0x{code:08X}"
            )
        return reply

    def _setup(self, i: int) -> None:
        """The default PDO mapping, CST mode and heartbeat; the rated torque checked."""
        for pdo, entries in co.DEFAULT_MAPPING.items():
            index = co.MAPPING_INDEX[pdo]
            self._sdo(i, co.sdo_download(index, 0, 0, 1))
            for sub, e in enumerate(entries, start=1):
                self._sdo(i, co.sdo_download(index, sub, co.entry(*e), 4))
            self._sdo(i, co.sdo_download(index, 0, len(entries), 1))
        self._sdo(i, co.sdo_download(0x6060, 0, co.CST_MODE, 1))
        self._sdo(i, co.sdo_download(0x1017, 0, int(self.config.heartbeat_period * 1000), 2))
        rated = struct.unpack_from("<I", self._sdo(i, co.sdo_upload(0x6076, 0)), 4)[0] / 1000.0
        j = self.joints[i]
        if abs(rated - j.rated_torque) > 0.01 * j.rated_torque:
            raise RuntimeError(
                f"drive '{j.name}': rated torque 0x6076 is {rated} N m, "
                f"the configuration says {j.rated_torque} N m"
            )

    # The arm interface.
    def enable(self) -> None:
        """Set-up, NMT start and the CiA 402 state machine to switched on; the first
        write() then enables operation together with its torque."""
        for i in range(len(self.joints)):
            self._setup(i)
        for name in self.buses:
            self._send(name, co.NMT_ID, bytes([co.NMT_START, 0]))
        for i in range(len(self.joints)):
            for cw in (co.CW_FAULT_RESET, co.CW_SHUTDOWN, co.CW_SWITCH_ON):
                self._sdo(i, co.sdo_download(0x6040, 0, cw, 2))
            status = struct.unpack_from("<H", self._sdo(i, co.sdo_upload(0x6041, 0)), 4)[0]
            if status != co.SW_SWITCHED_ON:
                raise RuntimeError(
                    f"drive '{self.joints[i].name}' did not switch on: statusword 0x{status:04X}"
                )
        # One SYNC with torque off (the brakes hold): the feedback for the first read.
        self._heartbeat[:] = time.monotonic()
        self.write(np.zeros(len(self.joints)))
        self.enabled, self._enabled_at = True, self.cycle

    def write(self, tau: np.ndarray) -> None:
        """Target torques (dof,) [N m] for the next cycle, then SYNC on every bus.

        Raises ValueError, sending nothing, for non-finite or out-of-limit torques.
        """
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (len(self.joints),) or not np.all(np.isfinite(tau)):
            raise ValueError(f"tau must be finite with shape ({len(self.joints)},)")
        if np.any(np.abs(tau) > self.arm.torque_limits * (1 + 1e-12)):
            raise ValueError("tau exceeds the torque limits")
        per_mille = np.clip(np.round(tau / self._torque_unit), -32768, 32767).astype(int)
        cw = co.CW_ENABLE_OPERATION if self.enabled else co.CW_SWITCH_ON
        for j, pm in zip(self.joints, per_mille, strict=True):
            data = co.pack_pdo(co.DEFAULT_MAPPING["rpdo1"], {0x6040: cw, 0x6071: int(pm)})
            self._send(j.bus, co.RPDO1_BASE + j.node_id, data)
        self._fresh[:] = False
        self._ft_fresh[:] = False
        for name in self.buses:
            self._send(name, co.SYNC_ID, b"")
        self.cycle += 1

    step = write  # the name the simulated loop uses

    def read(self) -> ArmReading:
        """The feedback the last SYNC triggered (waits up to feedback_timeout)."""
        need_ft = self.config.ft_sensor is not None
        self._drain(
            time.monotonic() + self.feedback_timeout,
            lambda: self._fresh.all() and (self._ft_fresh.all() or not need_ft),
        )
        self._age = np.where(self._fresh.all(axis=1), 0, self._age + 1)
        faults = set()
        if np.any(
            time.monotonic() - self._heartbeat > HEARTBEAT_LOST_AFTER * self.config.heartbeat_period
        ):
            faults.add("heartbeat_lost")
        if self._emcy:
            faults.add("emergency")
        # A fault bit, or a drive not in operation once the first enabling write is answered.
        not_enabled = (self.status & 0x6F) != co.SW_OPERATION_ENABLED
        waiting = self.cycle <= self._enabled_at + 1
        if np.any(self.status & co.SW_FAULT_BIT) or (
            self.enabled and not waiting and np.any(not_enabled)
        ):
            faults.add("drive_fault")
        age = int(self._age.max()) + (0 if self._ft_fresh.all() or not need_ft else 1)
        return ArmReading(
            self.cycle * self.dt,
            self.q.copy(),
            self.qd.copy(),
            self.wrench_S.copy(),
            self.tau.copy(),
            frozenset(faults),
            age,
        )

    def stop(self) -> None:
        """Quick stop: zero torque with the quick-stop controlword, then drives disabled."""
        self.enabled = False
        for j in self.joints:
            data = co.pack_pdo(co.DEFAULT_MAPPING["rpdo1"], {0x6040: co.CW_QUICK_STOP, 0x6071: 0})
            self._send(j.bus, co.RPDO1_BASE + j.node_id, data)
        for name in self.buses:
            self._send(name, co.SYNC_ID, b"")

    def emergencies(self) -> list[str]:
        """EMCY messages received (joint: error code)."""
        return sorted(self._emcy)

    def close(self) -> None:
        for bus in self.buses.values():
            bus.shutdown()

    def _send(self, bus: str, can_id: int, data: bytes) -> None:
        self.buses[bus].send(can.Message(arbitration_id=can_id, data=data, is_extended_id=False))
