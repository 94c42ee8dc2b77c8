"""The real arm over CANopen: CiA 402 drives (cyclic synchronous torque) and a CAN F/T sensor.

The arm interface of :class:`telesar.sim.MujocoArm` (read, write, enable,
brake) over python-can, with python-canopen for everything but the cycle.
:meth:`enable` sets every drive up by SDO (:mod:`telesar.hw.drive_setup`),
starts it (NMT) and walks the CiA 402 state machine to "switched on"; the
first :meth:`write` enables operation together with its torque. Each cycle,
:meth:`write` sends every drive's RPDO1 (controlword, target torque in per
mille), the host's heartbeat when due, then one SYNC per bus, from this
thread: if the host stalls, nothing is sent and the drives' own watchdogs
(RPDO deadline, heartbeat consumer) quick-stop and brake. :meth:`brake`
takes the drives out of "operation enabled" (they close their brakes) and
keeps the cycle going so that the held arm is still read. :meth:`read`
decodes the TPDOs and F/T frames itself (a lean path for the configured
PDOs) and hands heartbeats, EMCY and SDO to canopen's consumers.
"""

from __future__ import annotations

import contextlib
import time

import can
import canopen
import numpy as np

import telesar._core as _core
from telesar.arm import ArmReading
from telesar.hw import cia402 as co
from telesar.hw.config import RobotConfig
from telesar.hw.drive_setup import DriveError, emcy_text, set_up, switch_on
from telesar.model import ArmModel

HEARTBEAT_LOST_AFTER = 3.0  # heartbeat periods without a heartbeat
# What an errno of opening a SocketCAN bus means, and what to do ({channel}, {bitrate}).
OPEN_ERRORS = {
    97: "this machine's kernel has no SocketCAN",
    19: "is the adapter plugged in and its link up? ip link set {channel} up type can "
    "bitrate {bitrate}",
}


class BusUnavailable(OSError):
    """A bus of the configuration cannot be opened (no adapter, driver or permission)."""


def open_buses(
    config: RobotConfig, interface: str | None = None, channels: dict[str, str] | None = None
) -> dict[str, can.BusABC]:
    """Every bus of ``config`` by name (``interface``, ``channels``: python-can overrides).
    On a failure, closes those opened and raises BusUnavailable naming the bus, the
    interface and channel tried and why."""
    buses: dict[str, can.BusABC] = {}
    for name, b in config.buses.items():
        kind, channel = interface or b.interface, (channels or {}).get(name, b.channel)
        try:
            fd = {"fd": True, "data_bitrate": b.data_bitrate} if b.fd else {}
            buses[name] = can.Bus(interface=kind, channel=channel, bitrate=b.bitrate, **fd)
        except (OSError, can.CanError, ImportError, ValueError) as error:
            for bus in buses.values():
                bus.shutdown()
            why = OPEN_ERRORS.get(getattr(error, "errno", None), "")
            why = why.format(channel=channel, bitrate=b.bitrate)
            raise BusUnavailable(
                f"bus {name}: cannot open CAN interface {kind!r}, channel {channel!r}: "
                f"{error}{f' ({why})' if why else ''}"
            ) from error
    return buses


class CanArm:
    """Args:
    config: the robot configuration; model: the arm (joint order and limits);
    wrist_sensor: its model, for controllers that compensate the hand;
    interface, channels: python-can overrides (channels: bus name -> channel);
    buses: ready python-can buses by name instead (e.g. simulated drives');
    clock: [s] the host's clock (the simulated drives' in lockstep);
    feedback_timeout: [s] how long read() waits for a cycle's frames.
    """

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
        sdo_timeout: float = 0.5,
    ) -> None:
        self.config, self.arm, self.wrist_sensor = config, model, wrist_sensor
        self.dt, self.clock = 1.0 / config.control_rate, clock
        self.feedback_timeout = feedback_timeout
        self.buses = buses or open_buses(config, interface, channels)
        self.networks = {name: canopen.Network(bus) for name, bus in self.buses.items()}
        self.joints = config.joints
        self.nodes = []
        for i, j in enumerate(self.joints):
            od = canopen.objectdictionary.import_od(str(j.eds or co.GENERIC_EDS), j.node_id)
            node = canopen.RemoteNode(j.node_id, od)
            self.networks[j.bus].add_node(node)
            node.sdo.RESPONSE_TIMEOUT = sdo_timeout
            self.networks[j.bus].subscribe(co.HEARTBEAT_BASE + j.node_id, self._heartbeat(i))
            self.nodes.append(node)
        n = len(self.joints)
        self.units = [None] * n
        self._tpdo = {}  # (bus, COB-ID) -> (joint, 1 or 2)
        for i, j in enumerate(self.joints):
            self._tpdo[(j.bus, co.TPDO1_BASE + j.node_id)] = (i, 1)
            self._tpdo[(j.bus, co.TPDO2_BASE + j.node_id)] = (i, 2)
        self.q, self.qd, self.tau = np.zeros(n), np.zeros(n), np.zeros(n)
        self.status = np.zeros(n, dtype=int)
        self.wrench_S = np.zeros(6)
        self._fresh = np.zeros((n, 2), dtype=bool)  # TPDO1, TPDO2 of this cycle
        self._ft_fresh = np.zeros(2, dtype=bool)
        self._age = np.zeros(n, dtype=int)
        self._ft_age = 0
        self._heard = np.zeros(n)  # [s] host clock at each drive's last heartbeat
        self._nmt = np.full(n, -1)  # NMT state of each drive's last heartbeat
        self.enabled, self.braked, self.cycle, self._enabled_at = False, True, 0, 0
        self._notifiers: list[can.Notifier] = []
        self._by_sdo: set[int] = set()  # drives braked by SDO in this stop
        self._beat_every = config.ticks(config.host_heartbeat_period)
        self.malformed = 0  # frames of a wrong length, ignored

    # Frames in.
    def _heartbeat(self, i: int):
        def on_heartbeat(can_id: int, data: bytearray, timestamp: float) -> None:
            if len(data) >= 1:
                self._heard[i], self._nmt[i] = self.clock(), data[0] & 0x7F

        return on_heartbeat

    def _drain(self, deadline: float, until=lambda: False) -> None:
        """Handles received frames until ``until()`` holds or the (wall) deadline passes,
        then whatever else is already queued (heartbeats, EMCY), so that faults are current."""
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
        ft = self.config.ft_sensor
        tpdo = self._tpdo.get((bus, cid))
        if ft is not None and bus == ft.bus and cid in (ft.force_id, ft.torque_id):
            if len(data) != 6:
                self.malformed += 1
                return
            big = ft.byte_order != "little"
            if cid == ft.force_id:
                self.wrench_S[:3] = _core.ft_frame(data, ft.force_scale, big)
                self._ft_fresh[0] = True
            else:
                self.wrench_S[3:] = _core.ft_frame(data, ft.torque_scale, big)
                self._ft_fresh[1] = True
        elif tpdo is not None:
            i, k = tpdo
            frame, units = (co.TPDO1 if k == 1 else co.TPDO2), self.units[i]
            if len(data) != frame.size or units is None:
                self.malformed += len(data) != frame.size
                return
            # The core's codec (telesar/protocol/cia402.hpp), as the C++ host decodes it.
            if k == 1:
                self.status[i], self.tau[i] = _core.cia402_tpdo1(data, units.nm_per_mille)
            else:
                self.q[i], self.qd[i] = _core.cia402_tpdo2(
                    data, units.rad_per_count, units.rad_s_per_unit, self.joints[i].zero_offset
                )
            self._fresh[i, k - 1] = True
        elif (cid & 0x780 == co.EMCY_BASE and cid != co.SYNC_ID and len(data) != 8) or (
            cid & 0x780 == co.HEARTBEAT_BASE and len(data) != 1
        ):
            self.malformed += 1
        else:
            self.networks[bus].notify(cid, data, msg.timestamp)

    # Set-up.
    def enable(self) -> None:
        """Set-up of every drive, NMT start, the state machine to "switched on" and one
        cycle with the brakes holding; the first write() then enables operation.

        Raises DriveError (a RuntimeError) naming the drive and the object."""
        with self.configuring():
            for i, (node, j) in enumerate(zip(self.nodes, self.joints, strict=True)):
                self.units[i] = set_up(node, i, j, self.config)
            for node in self.nodes:
                node.nmt.send_command(0x01)  # operational
            for node, j in zip(self.nodes, self.joints, strict=True):
                switch_on(node, j)
                node.emcy.active.clear()  # what the drive reported before its reset
        self._heard[:] = self.clock()
        self._nmt[:] = co.NMT_OPERATIONAL
        self.braked, self.enabled = True, False
        self._cycle(co.CW_SWITCH_ON, np.zeros(len(self.joints)))
        self.enabled, self.braked, self._enabled_at = True, False, self.cycle

    @contextlib.contextmanager
    def configuring(self):
        """canopen's receive threads for SDO work (``nodes[i].sdo``) outside the cycle;
        the cycle's own receive loop takes over again on the way out."""
        self._stop_listening()
        self._notifiers = [
            can.Notifier(self.buses[name], net.listeners, timeout=0.01)
            for name, net in self.networks.items()
        ]
        try:
            yield self
        finally:
            self._stop_listening()

    def _stop_listening(self) -> None:
        for notifier in self._notifiers:
            notifier.stop(timeout=1.0)
        self._notifiers = []

    # The cycle.
    def _cycle(self, controlword: int, tau: np.ndarray) -> None:
        for i, j in enumerate(self.joints):
            rpdo = _core.cia402_rpdo1(controlword, float(tau[i]), self.units[i].nm_per_mille)
            self._send(j.bus, co.RPDO1_BASE + j.node_id, rpdo)
        if self.cycle % self._beat_every == 0:
            for name in self.buses:
                self._send(name, co.HEARTBEAT_BASE + self.config.host_node_id, b"\x05")
        self._fresh[:] = False
        self._ft_fresh[:] = False
        for name in self.buses:
            self._send(name, co.SYNC_ID, b"")
        self.cycle += 1

    def write(self, tau: np.ndarray) -> None:
        """Target torques (dof,) [N m] for the next cycle, then SYNC on every bus.

        Raises ValueError, sending nothing, for non-finite or out-of-limit torques, and
        RuntimeError while the drives are disabled (after brake(): enable() again)."""
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (len(self.joints),) or not np.all(np.isfinite(tau)):
            raise ValueError(f"tau must be finite with shape ({len(self.joints)},)")
        if np.any(np.abs(tau) > self.arm.torque_limits * (1 + 1e-12)):
            raise ValueError("tau exceeds the torque limits")
        if not self.enabled:
            raise RuntimeError("the drives are disabled: enable() before writing torques")
        self._cycle(co.CW_ENABLE_OPERATION, tau)

    step = write  # the name the simulated loop uses

    def brake(self) -> None:
        """Drives out of "operation enabled": each closes its brake while holding its last
        torque, then idles. The cycle goes on (SYNC), so read() still sees the arm. A drive
        whose NMT state is not operational (it ignores PDOs) gets the controlword by SDO."""
        if not self.braked:
            self._by_sdo = set()
        self.enabled, self.braked = False, True
        for i, j in enumerate(self.joints):
            if self._nmt[i] != co.NMT_OPERATIONAL and i not in self._by_sdo:
                self._by_sdo.add(i)
                request = _core.cia402_controlword_sdo(co.CW_DISABLE_OPERATION)  # the host's bytes
                self._send(j.bus, co.SDO_RX_BASE + j.node_id, request)
        self._cycle(co.CW_DISABLE_OPERATION, np.zeros(len(self.joints)))

    def read(self) -> ArmReading:
        """The feedback the last SYNC triggered (waits up to feedback_timeout)."""
        need_ft = self.config.ft_sensor is not None
        self._drain(
            time.monotonic() + self.feedback_timeout,
            lambda: self._fresh.all() and (self._ft_fresh.all() or not need_ft),
        )
        self._age = np.where(self._fresh.all(axis=1), 0, self._age + 1)
        self._ft_age = 0 if self._ft_fresh.all() else self._ft_age + 1
        return ArmReading(
            self.cycle * self.dt,
            self.q.copy(),
            self.qd.copy(),
            self.wrench_S.copy(),
            self.tau.copy(),
            frozenset(name for name, _ in self.faults()),
            int(self._age.max()),
            self._ft_age if need_ft else -1,
        )

    def faults(self) -> list[tuple[str, str]]:
        """(fault name, what and which drive) reported by the bus now."""
        out = []
        lost = self.clock() - self._heard > HEARTBEAT_LOST_AFTER * self.config.heartbeat_period
        answered = self.cycle > self._enabled_at + 1
        for i, j in enumerate(self.joints):
            if lost[i]:
                out.append(("heartbeat_lost", f"{j.name}: no heartbeat"))
            if self._nmt[i] != co.NMT_OPERATIONAL:
                what = "boot-up (rebooted)" if self._nmt[i] == 0 else f"NMT state {self._nmt[i]}"
                out.append(("node_state", f"{j.name}: {what}"))
            for e in self.nodes[i].emcy.active:
                out.append(("emergency", f"{j.name}: EMCY {emcy_text(e.code)}"))
            # The core's rule (telesar/protocol/cia402.hpp), the C++ host's.
            if _core.cia402_drive_fault(int(self.status[i]), self.enabled and answered):
                state = co.state(int(self.status[i]))
                out.append(("drive_fault", f"{j.name}: {state} (0x{int(self.status[i]):04X})"))
        return out

    def emergencies(self) -> list[str]:
        """Every EMCY received (joint: code), resets included."""
        return [
            f"{j.name}: 0x{e.code:04X}"
            for node, j in zip(self.nodes, self.joints, strict=True)
            for e in node.emcy.log
        ]

    def close(self) -> None:
        self._stop_listening()
        for bus in self.buses.values():
            with contextlib.suppress(Exception):
                bus.shutdown()

    def _send(self, bus: str, can_id: int, data: bytes) -> None:
        self.buses[bus].send(can.Message(arbitration_id=can_id, data=data, is_extended_id=False))


__all__ = ["BusUnavailable", "CanArm", "DriveError", "open_buses"]
