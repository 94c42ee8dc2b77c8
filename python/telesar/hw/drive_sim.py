"""Simulated CiA 402 drives and a wrist F/T sensor on python-can buses, driving the MuJoCo arm.

Hardware in the loop without hardware: one thread answers on every bus of a
robot configuration as the real nodes would. Each drive has the CiA 402 state
machine (controlword/statusword), an object dictionary written by expedited
SDO (PDO mappings, mode of operation, heartbeat time; rated torque read
back), NMT, PDOs on SYNC, a heartbeat and EMCY messages. The plant advances
one control period on each cycle's first SYNC (lockstep), with each drive's
target torque when its operation is enabled and zero otherwise; while no drive
is enabled the brakes hold the arm. Each drive
has its own watchdog: no RPDO for ``rpdo_timeout_cycles`` SYNCs, or no SYNC
for ``sync_timeout`` seconds of wall time (default 0.1 s: a Python host
may pause for tens of ms), faults it (EMCY 0x8250 / 0x8240)
and turns its torque off. Faults can be injected: kill a drive, EMCY.
"""

from __future__ import annotations

import struct
import threading
import time

import can
import numpy as np

from telesar.hw import cia402 as co
from telesar.hw.config import RobotConfig
from telesar.sim.plant import MujocoArm


class _Drive:
    """One CiA 402 node: state machine, object dictionary, watchdog."""

    def __init__(self, joint, index: int) -> None:
        self.joint, self.index, self.node = joint, index, joint.node_id
        self.nmt = co.HB_PRE_OPERATIONAL
        self.status = co.SW_SWITCH_ON_DISABLED
        self.controlword = 0
        self.target = 0  # per mille
        self.alive = True
        self.rpdo_age = 0  # SYNCs since the last RPDO
        self.od = {
            (0x6076, 0): int(round(joint.rated_torque * 1000)),  # [mN m]
            (0x6060, 0): 0,
            (0x1017, 0): 100,
        }
        self.mapping = {name: list(m) for name, m in co.DEFAULT_MAPPING.items()}

    @property
    def enabled(self) -> bool:
        return self.nmt == co.HB_OPERATIONAL and self.status == co.SW_OPERATION_ENABLED

    def command(self, cw: int) -> None:
        """CiA 402 transitions on a new controlword."""
        rising_reset = cw & co.CW_FAULT_RESET and not self.controlword & co.CW_FAULT_RESET
        self.controlword = cw
        s = self.status
        if s == co.SW_FAULT:
            if rising_reset:
                self.status = co.SW_SWITCH_ON_DISABLED
            return
        low = cw & 0x000F
        if low & 0x2 == 0:  # disable voltage
            self.status = co.SW_SWITCH_ON_DISABLED
        elif low & 0x4 == 0:  # quick stop
            self.status = (
                co.SW_QUICK_STOP if s == co.SW_OPERATION_ENABLED else co.SW_SWITCH_ON_DISABLED
            )
        elif low == co.CW_SHUTDOWN:
            self.status = co.SW_READY
        elif low == co.CW_SWITCH_ON and s in (co.SW_READY, co.SW_OPERATION_ENABLED):
            self.status = co.SW_SWITCHED_ON
        elif low == co.CW_ENABLE_OPERATION and s in (co.SW_SWITCHED_ON, co.SW_OPERATION_ENABLED):
            self.status = co.SW_OPERATION_ENABLED if self.od[(0x6060, 0)] == co.CST_MODE else s
        if self.status == co.SW_QUICK_STOP:
            self.status = (
                co.SW_SWITCH_ON_DISABLED
            )  # the quick-stop ramp of a torque drive is immediate

    def sdo(self, data: bytes) -> bytes:
        """An expedited SDO server."""
        command, index, sub = struct.unpack_from("<BHB", data)
        if command == 0x40 and index == 0x6041:
            return struct.pack("<BHBI", 0x4B, index, sub, self.status)
        if command == 0x40:
            if (index, sub) not in self.od and index not in co.MAPPING_INDEX.values():
                return co.sdo_abort(index, sub, 0x06020000)  # object does not exist
            value = (
                self._mapping_read(index, sub)
                if index in co.MAPPING_INDEX.values()
                else self.od[(index, sub)]
            )
            return struct.pack("<BHBI", 0x43, index, sub, value & 0xFFFFFFFF)
        if command in (0x23, 0x2B, 0x2F):
            value = int.from_bytes(data[4:8], "little")
            if index in co.MAPPING_INDEX.values():
                self._mapping_write(index, sub, value)
            elif index == 0x6040:
                self.command(value)
            else:
                self.od[(index, sub)] = value
            return struct.pack("<BHBI", 0x60, index, sub, 0)
        return co.sdo_abort(index, sub, 0x05040001)  # command not valid

    def _pdo_name(self, index: int) -> str:
        return next(n for n, i in co.MAPPING_INDEX.items() if i == index)

    def _mapping_read(self, index: int, sub: int) -> int:
        m = self.mapping[self._pdo_name(index)]
        return len(m) if sub == 0 else co.entry(*m[sub - 1])

    def _mapping_write(self, index: int, sub: int, value: int) -> None:
        m = self.mapping[self._pdo_name(index)]
        if sub == 0:
            del m[value:]
        else:
            obj = ((value >> 16) & 0xFFFF, (value >> 8) & 0xFF, value & 0xFF)
            if sub <= len(m):
                m[sub - 1] = obj
            else:
                m.append(obj)


class SimulatedArm:
    """The drives and F/T sensor of ``config`` on virtual buses, moving ``plant``.

    Channels are ``channel_prefix + bus name``; the host's CanArm opens the same.
    """

    def __init__(
        self,
        config: RobotConfig,
        plant: MujocoArm,
        channel_prefix: str = "telesar-",
        rpdo_timeout_cycles: int = 5,
        sync_timeout: float = 0.1,
    ) -> None:
        self.config, self.plant = config, plant
        self.buses = {
            name: can.Bus(interface="virtual", channel=channel_prefix + name)
            for name in config.buses
        }
        self.drives = [_Drive(j, i) for i, j in enumerate(config.joints)]
        self.rpdo_timeout_cycles, self.sync_timeout = rpdo_timeout_cycles, sync_timeout
        self._first_bus = config.joints[0].bus
        self._last_sync = time.monotonic()
        self._last_heartbeat = 0.0
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self.cycles = 0
        self._thread = threading.Thread(target=self._run, daemon=True)
        self.channels = {name: channel_prefix + name for name in config.buses}

    # Lifecycle and fault injection.
    def start(self) -> SimulatedArm:
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        for bus in self.buses.values():
            bus.shutdown()

    def kill(self, joint: str) -> None:
        """The drive of ``joint`` goes silent (power lost)."""
        self._drive(joint).alive = False

    def emergency(self, joint: str, code: int = 0x2310) -> None:
        """The drive of ``joint`` reports EMCY ``code`` (default: over-current) and faults."""
        with self._lock:
            self._fault(self._drive(joint), code)

    def _drive(self, joint: str) -> _Drive:
        return next(d for d in self.drives if d.joint.name == joint)

    def _fault(self, d: _Drive, code: int) -> None:
        d.status, d.target = co.SW_FAULT, 0
        self._send(d.joint.bus, co.EMCY_BASE + d.node, struct.pack("<HB5x", code, 0x01))

    def _send(self, bus: str, can_id: int, data: bytes) -> None:
        self.buses[bus].send(can.Message(arbitration_id=can_id, data=data, is_extended_id=False))

    # The node behaviour.
    def _run(self) -> None:
        while not self._stop.is_set():
            idle = True
            for name, bus in self.buses.items():
                msg = bus.recv(timeout=0)
                if msg is not None:
                    idle = False
                    with self._lock:
                        self._handle(name, msg)
            with self._lock:
                self._watchdogs()
            if idle:
                time.sleep(1e-4)

    def _handle(self, bus: str, msg: can.Message) -> None:
        cid, data = msg.arbitration_id, bytes(msg.data)
        nodes = {d.node: d for d in self.drives if d.joint.bus == bus and d.alive}
        if cid == co.NMT_ID and len(data) == 2:
            for d in nodes.values():
                if data[1] in (0, d.node):
                    d.nmt = {
                        co.NMT_START: co.HB_OPERATIONAL,
                        co.NMT_STOP: co.HB_STOPPED,
                        co.NMT_PRE_OPERATIONAL: co.HB_PRE_OPERATIONAL,
                    }.get(data[0], d.nmt)
        elif cid == co.SYNC_ID:
            self._sync(bus, nodes)
        elif co.SDO_RX_BASE < cid <= co.SDO_RX_BASE + 127 and cid - co.SDO_RX_BASE in nodes:
            d = nodes[cid - co.SDO_RX_BASE]
            self._send(bus, co.SDO_TX_BASE + d.node, d.sdo(data))
        elif co.RPDO1_BASE < cid <= co.RPDO1_BASE + 127 and cid - co.RPDO1_BASE in nodes:
            d = nodes[cid - co.RPDO1_BASE]
            if d.nmt == co.HB_OPERATIONAL:
                values = co.unpack_pdo(d.mapping["rpdo1"], data)
                d.command(values.get(0x6040, d.controlword))
                d.target, d.rpdo_age = values.get(0x6071, 0), 0

    def _sync(self, bus: str, nodes: dict[int, _Drive]) -> None:
        self._last_sync = time.monotonic()
        if bus == self._first_bus:
            self._step_plant()
        for d in nodes.values():
            if d.nmt != co.HB_OPERATIONAL:
                continue
            d.rpdo_age += 1
            if d.enabled and d.rpdo_age > self.rpdo_timeout_cycles:
                self._fault(d, 0x8250)  # RPDO timeout
            j, i = d.joint, d.index
            counts_per_rad = j.gear_ratio * j.encoder_counts_per_rev / (2 * np.pi) * j.direction
            q, qd = self.plant.data.qpos[i], self.plant.data.qvel[i]
            tau = self.plant.data.actuator_force[i]
            values = {
                0x6041: d.status,
                0x6077: int(round(tau / (j.gear_ratio * j.rated_torque) * 1000 * j.direction)),
                0x6064: int(round((q - j.zero_offset) * counts_per_rad)),
                0x606C: int(round(qd * counts_per_rad)),
            }
            self._send(bus, co.TPDO1_BASE + d.node, co.pack_pdo(d.mapping["tpdo1"], values))
            self._send(bus, co.TPDO2_BASE + d.node, co.pack_pdo(d.mapping["tpdo2"], values))
        ft = self.config.ft_sensor
        if ft is not None and ft.bus == bus:
            if not any(d.alive and d.enabled for d in self.drives):
                # The brakes hold the arm: their torque is what gravity needs.
                limits = self.plant.arm.torque_limits
                hold = self.plant.arm.gravity_torques(self.plant.data.qpos)
                self.plant.data.ctrl[:] = np.clip(hold, -limits, limits)
            reading = self.plant.read().wrench_S
            order = "<" if ft.byte_order == "little" else ">"
            to_counts = lambda v, s: np.clip(np.round(v / s), -32768, 32767).astype(int)  # noqa: E731
            self._send(
                bus, ft.force_id, struct.pack(order + "3h", *to_counts(reading[:3], ft.force_scale))
            )
            self._send(
                bus,
                ft.torque_id,
                struct.pack(order + "3h", *to_counts(reading[3:], ft.torque_scale)),
            )

    def _step_plant(self) -> None:
        """One control period with the enabled drives' torques; with none enabled the
        brakes hold the arm and no time passes."""
        if not any(d.alive and d.enabled for d in self.drives):
            return
        tau = np.zeros(self.plant.arm.dof)
        for d in self.drives:
            if d.alive and d.enabled:
                j = d.joint
                tau[d.index] = d.target / 1000.0 * j.rated_torque * j.gear_ratio * j.direction
        limits = self.plant.arm.torque_limits
        self.plant.step(np.clip(tau, -limits, limits))
        self.cycles += 1

    def _watchdogs(self) -> None:
        now = time.monotonic()
        stalled = now - self._last_sync > self.sync_timeout
        beat = now - self._last_heartbeat >= self.config.heartbeat_period
        for d in self.drives:
            if not d.alive:
                continue
            if stalled and d.enabled:
                self._fault(d, 0x8240)  # SYNC timeout: the host stopped
            if beat:
                self._send(d.joint.bus, co.HEARTBEAT_BASE + d.node, bytes([d.nmt]))
        if beat:
            self._last_heartbeat = now
