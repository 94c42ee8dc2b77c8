"""Simulated CiA 402 drives and a wrist F/T sensor on CAN buses, moving the MuJoCo arm.

Hardware in the loop without hardware. :class:`DriveNetwork` holds one
:class:`telesar.hw.sim_drive.SimDrive` per joint of a robot configuration
(standard devices with factory defaults: the host must configure them), the
F/T sensor, and the plant; frames go in, frames come out. The plant advances
one control period at the first bus's SYNC of each cycle, with each drive's
torque (its power stage, quick stop and brake included) and each joint's
brake gripping (MuJoCo joint friction at the brake's holding torque); the
drives sample their feedback after it, at their own bus's SYNC.

Two transports: :class:`SimulatedArm` in ``"lockstep"`` mode hands the host
python-can buses that deliver each frame to the drives at once, with time
advancing only by SYNC (or :meth:`SimulatedArm.advance`: the host stalled),
so every run gives identical numbers under any machine load; in
``"wallclock"`` mode the drives run in a thread on python-can virtual buses
with their clocks on the wall (timing work), and the plant runs on by itself
while the host is silent.
"""

from __future__ import annotations

import collections
import os
import threading
import time

import can
import numpy as np

import telesar._core as _core
from telesar.hw.bus_load import frame_bits
from telesar.hw.config import RobotConfig
from telesar.hw.sim_drive import Motor, SimDrive
from telesar.sim.plant import MujocoArm

BRAKE_ENGAGE_TIME = 0.02  # [s] spring brake: command to full grip


class DriveNetwork:
    """The nodes of ``config`` around ``plant``: ``receive`` frames, collect ``outbox``."""

    def __init__(
        self,
        config: RobotConfig,
        plant: MujocoArm,
        brake_engage_time: float = BRAKE_ENGAGE_TIME,
        clock=None,
    ) -> None:
        self.config, self.plant, self.dt = config, plant, plant.dt
        self.clock = clock or (lambda: self.time)  # the drives' clock [s]: simulated by default
        inertia = np.diag(plant.arm.mass_matrix(plant.data.qpos))  # the drives' auto-tuning
        self.drives = [
            SimDrive(
                j.node_id,
                Motor(
                    j.gear_ratio,
                    j.direction,
                    j.encoder_counts_per_rev,
                    j.rated_torque,
                    j.zero_offset,
                    brake_engage_time,
                ),
                float(inertia[i]),
                self.dt,
            )
            for i, j in enumerate(config.joints)
        ]
        self.bus_of = [j.bus for j in config.joints]
        self.first_bus = next(iter(config.buses))
        self.time, self.cycles = 0.0, 0
        self.ft_alive = True
        self.outbox: list[tuple[str, int, bytes]] = []
        self.bits: collections.Counter[str] = collections.Counter()  # bits sent per bus
        self._collect()

    # Frames.
    def receive(self, bus: str, can_id: int, data: bytes) -> None:
        self.bits[bus] += frame_bits(len(data))
        here = [d for d, b in zip(self.drives, self.bus_of, strict=True) if b == bus]
        if can_id == 0x000 and len(data) == 2:
            for d in here:
                if d.powered and data[1] in (0, d.node):
                    d.nmt_command(data[0])
        elif can_id == 0x080 and len(data) == 0:
            if bus == self.first_bus:
                self.step()
            for d in here:
                d.sync()
            self._ft(bus)
        else:
            for d in here:
                d.receive(can_id, data)
        self._collect()

    def _collect(self) -> None:
        for d, bus in zip(self.drives, self.bus_of, strict=True):
            for can_id, data in d.outbox:
                self.outbox.append((bus, can_id, data))
                self.bits[bus] += frame_bits(len(data))
            d.outbox.clear()

    def take(self) -> list[tuple[str, int, bytes]]:
        out, self.outbox = self.outbox, []
        return out

    def _ft(self, bus: str) -> None:
        ft = self.config.ft_sensor
        if ft is None or ft.bus != bus or not self.ft_alive:
            return
        reading = self.plant.read().wrench_S
        big = ft.byte_order != "little"
        for can_id, values, scale in (
            (ft.force_id, reading[:3], ft.force_scale),
            (ft.torque_id, reading[3:], ft.torque_scale),
        ):
            counts = np.clip(np.round(values / scale), -32768, 32767).astype(int)
            # The sensor's counts in the frame layout the hosts decode (the core's codec).
            self.outbox.append((bus, can_id, _core.encode_ft_frame(counts.tolist(), big)))
            self.bits[bus] += frame_bits(6)

    # Time.
    def timers(self, now: float) -> None:
        for d in self.drives:
            d.timers(now)
        self._collect()

    def step(self) -> None:
        """One control period of the plant with the drives' torques and brakes."""
        now = self.clock()
        self.timers(now)
        data = self.plant.data
        tau = np.array(
            [d.output(float(data.qpos[i]), float(data.qvel[i])) for i, d in enumerate(self.drives)]
        )
        self.plant.set_brakes(np.array([d.braked(now) for d in self.drives]))
        limits = self.plant.arm.torque_limits
        self.plant.step(np.clip(tau, -limits, limits))
        self.time += self.dt
        self.cycles += 1
        for i, d in enumerate(self.drives):
            d.q, d.qd = float(data.qpos[i]), float(data.qvel[i])
        self._collect()

    def advance(self, seconds: float) -> None:
        """Time passes with no frame from the host (the host stalled)."""
        for _ in range(int(round(seconds / self.dt))):
            self.step()

    # Fault injection.
    def drive(self, joint: str) -> SimDrive:
        names = [j.name for j in self.config.joints]
        return self.drives[names.index(joint)]


class _LockstepBus(can.BusABC):
    """The host's side of one bus: a sent frame reaches the drives at once; their answers
    wait here. ``recv`` blocks (for canopen's notifier during set-up) only if asked to."""

    def __init__(self, rig: SimulatedArm, name: str) -> None:
        self.rig, self.name = rig, name
        self.queue: collections.deque[can.Message] = collections.deque()
        self.ready = threading.Condition()
        self.channel_info = f"lockstep:{name}"
        super().__init__(channel=name)

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        self.rig.deliver(self.name, msg.arbitration_id, bytes(msg.data))

    def _recv_internal(self, timeout: float | None):
        with self.ready:
            if not self.queue and timeout:
                self.ready.wait(timeout)
            return (self.queue.popleft() if self.queue else None), False

    def put(self, msg: can.Message) -> None:
        with self.ready:
            self.queue.append(msg)
            self.ready.notify_all()

    def shutdown(self) -> None:
        super().shutdown()


class SimulatedArm:
    """The drives and F/T sensor of ``config`` moving ``plant``; see the module docstring.

    ``buses`` are the host's python-can buses (lockstep); in wallclock mode pass
    ``"virtual"`` and ``channels`` to :class:`telesar.hw.can_arm.CanArm`.
    """

    def __init__(
        self,
        config: RobotConfig,
        plant: MujocoArm,
        mode: str = "lockstep",
        channel_prefix: str = "telesar-",
        brake_engage_time: float = BRAKE_ENGAGE_TIME,
    ) -> None:
        if mode not in ("lockstep", "wallclock"):
            raise ValueError(f"mode must be 'lockstep' or 'wallclock', got {mode!r}")
        self.config, self.plant, self.mode = config, plant, mode
        self._epoch = time.monotonic()
        wall = (lambda: time.monotonic() - self._epoch) if mode == "wallclock" else None
        self.network = DriveNetwork(config, plant, brake_engage_time, wall)
        self._last_step = 0.0  # [s] wall time of the last plant step (wallclock mode)
        self.drives = self.network.drives
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.channels = {name: channel_prefix + name for name in config.buses}
        if mode == "lockstep":
            self.buses = {name: _LockstepBus(self, name) for name in config.buses}
        else:
            self.buses = {
                name: can.Bus(interface="virtual", channel=ch) for name, ch in self.channels.items()
            }
            self._thread = threading.Thread(target=self._run, daemon=True)
        self._flush()

    @property
    def time(self) -> float:
        """[s] the drives' clock."""
        return self.network.time

    @property
    def cycles(self) -> int:
        return self.network.cycles

    def start(self) -> SimulatedArm:
        if self.mode == "wallclock":
            self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        if self.mode == "wallclock" and self._thread.is_alive():
            self._thread.join(timeout=2.0)
        for bus in self.buses.values():
            bus.shutdown()

    # Frames.
    def deliver(self, bus: str, can_id: int, data: bytes) -> None:
        with self._lock:
            if can_id == 0x080 and bus == self.network.first_bus:
                self._last_step = time.monotonic() - self._epoch
            self.network.receive(bus, can_id, data)
            self._flush()

    def _flush(self) -> None:
        for bus, can_id, data in self.network.take():
            msg = can.Message(
                arbitration_id=can_id, data=data, is_extended_id=False, timestamp=self.time
            )
            if self.mode == "lockstep":
                self.buses[bus].put(msg)
            else:
                self.buses[bus].send(msg)

    def _run(self) -> None:
        """Wallclock mode: frames as they come; timers on the wall; the plant runs on by
        itself when no SYNC came for two periods."""
        net = self.network
        while not self._stop.is_set():
            idle = True
            for name, bus in self.buses.items():
                msg = bus.recv(timeout=0)
                if msg is not None:
                    idle = False
                    self.deliver(name, msg.arbitration_id, bytes(msg.data))
            with self._lock:
                now = time.monotonic() - self._epoch
                if now - self._last_step > 2 * net.dt:
                    net.step()
                    self._last_step += net.dt
                net.timers(now)
                self._flush()
            if idle:
                time.sleep(1e-4)

    # Fault injection (thread-safe).
    def advance(self, seconds: float) -> None:
        """Lockstep: ``seconds`` pass with the host silent (a host stall)."""
        with self._lock:
            self.network.advance(seconds)
            self._flush()

    def kill(self, joint: str) -> None:
        """The drive of ``joint`` loses power: silent, torque off, its brake drops."""
        with self._lock:
            self.network.drive(joint).power_loss()

    def reboot(self, joint: str) -> None:
        """The drive of ``joint`` restarts: boot-up message, factory settings."""
        with self._lock:
            d = self.network.drive(joint)
            d.power_loss()
            d.power_on()
            self.network._collect()
            self._flush()

    def emergency(self, joint: str, code: int = 0x2310) -> None:
        """The drive of ``joint`` reports EMCY ``code`` (default: over-current) and faults."""
        with self._lock:
            self.network.drive(joint).fault(code)
            self.network._collect()
            self._flush()

    def nmt(self, joint: str, command: int) -> None:
        """The drive of ``joint`` changes NMT state by itself (e.g. 0x80: pre-operational)."""
        with self._lock:
            self.network.drive(joint).nmt_command(command)
            self.network._collect()
            self._flush()

    def kill_ft(self) -> None:
        """The wrist F/T sensor stops sending."""
        with self._lock:
            self.network.ft_alive = False

    def bus_load(self, bus: str, seconds: float) -> float:
        """Fraction of ``bus`` used over the last ``seconds`` of frames counted (see reset)."""
        return self.network.bits[bus] / (self.config.buses[bus].bitrate * seconds)

    def reset_bus_load(self) -> None:
        self.network.bits.clear()


class SocketDrives:
    """A :class:`DriveNetwork` served over file descriptors carrying ``struct can_frame``
    (the drives' ends of socketpairs, or of anything with message boundaries), one per bus.

    Lockstep: :meth:`serve` reads every pending frame, delivers it, writes the answers back
    and returns. Frames of one host cycle are delivered as a host writes them on parallel
    buses: every bus's frames before its SYNC, then the SYNCs in bus order (the plant steps
    at the first bus's SYNC, with every drive's new command). Works from any process that
    holds the descriptors. A frame for a host whose queue is full is lost (``dropped``), as a
    SocketCAN socket's full receive queue drops it: the drives go on. Fault injection:
    :meth:`kill`, :meth:`reboot`, :meth:`emergency`, :meth:`nmt`, :meth:`kill_ft` (as
    :class:`SimulatedArm`'s).
    """

    def __init__(self, network: DriveNetwork, fds: dict[str, int]) -> None:
        from telesar.hw.fdbus import pack_frame, unpack_frame

        if set(fds) != set(network.config.buses):
            buses = list(network.config.buses)
            raise ValueError(f"fds must name every bus {buses}, got {list(fds)}")
        self.network, self.fds = network, dict(fds)
        self._pack, self._unpack = pack_frame, unpack_frame
        self._lock = threading.RLock()
        self.malformed = 0  # messages that were not a struct can_frame
        self.dropped = 0  # frames the host's full receive queue lost (as SocketCAN drops them)
        for fd in self.fds.values():
            os.set_blocking(fd, False)
        self._flush()

    @property
    def time(self) -> float:
        """[s] the drives' clock."""
        return self.network.time

    @property
    def plant(self) -> MujocoArm:
        return self.network.plant

    def advance(self, seconds: float) -> None:
        """Lockstep: ``seconds`` pass with the host silent (a host stall)."""
        self._inject(lambda: self.network.advance(seconds))

    def _read(self, fd: int) -> list[tuple[int, bytes]]:
        frames = []
        while True:
            try:
                raw = os.read(fd, 72)
            except (BlockingIOError, InterruptedError):
                return frames
            if not raw:
                return frames
            frame = self._unpack(raw)
            if frame is None or frame[2]:  # not a frame, or extended / RTR / error
                self.malformed += frame is None
                continue
            frames.append((frame[0], frame[1]))

    def serve(self) -> int:
        """Delivers every pending frame and writes the drives' answers; returns how many."""
        with self._lock:
            # Each bus's frames split at its SYNCs: round k is every bus's k-th segment.
            rounds: list[list[tuple[str, int, bytes]]] = []
            syncs: list[list[str]] = []
            for name, fd in self.fds.items():
                k = 0
                for can_id, data in self._read(fd):
                    while len(rounds) <= k:
                        rounds.append([])
                        syncs.append([])
                    if can_id == 0x080 and not data:
                        syncs[k].append(name)
                        k += 1
                    else:
                        rounds[k].append((name, can_id, data))
            n = 0
            for frames, synced in zip(rounds, syncs, strict=True):
                for name, can_id, data in frames:
                    self.network.receive(name, can_id, data)
                for name in sorted(synced, key=list(self.fds).index):
                    self.network.receive(name, 0x080, b"")
                n += len(frames) + len(synced)
                self._flush()
            return n

    def _flush(self) -> None:
        for bus, can_id, data in self.network.take():
            try:
                os.write(self.fds[bus], self._pack(can_id, data))
            except BlockingIOError:  # the host's queue is full (it does not read): lost
                self.dropped += 1

    # Fault injection.
    def _inject(self, fn) -> None:
        with self._lock:
            fn()
            self.network._collect()
            self._flush()

    def kill(self, joint: str) -> None:
        """The drive of ``joint`` loses power: silent, torque off, its brake drops."""
        self._inject(self.network.drive(joint).power_loss)

    def reboot(self, joint: str) -> None:
        """The drive of ``joint`` restarts: boot-up message, factory settings."""
        d = self.network.drive(joint)
        self._inject(lambda: (d.power_loss(), d.power_on()))

    def emergency(self, joint: str, code: int = 0x2310) -> None:
        """The drive of ``joint`` reports EMCY ``code`` (default: over-current) and faults."""
        self._inject(lambda: self.network.drive(joint).fault(code))

    def nmt(self, joint: str, command: int) -> None:
        """The drive of ``joint`` changes NMT state by itself (e.g. 0x80: pre-operational)."""
        self._inject(lambda: self.network.drive(joint).nmt_command(command))

    def kill_ft(self) -> None:
        """The wrist F/T sensor stops sending."""
        with self._lock:
            self.network.ft_alive = False
