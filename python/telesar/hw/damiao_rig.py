"""Simulated Damiao motors on CAN buses over socketpairs, moving the MuJoCo arm (OpenArm).

:class:`DamiaoNetwork` holds one :class:`telesar.hw.damiao_sim.SimulatedDamiaoMotor` per joint
of a configuration, in the state OpenArm ships its motors: ESC_ID, MST_ID and CAN_BR (the
bus's rate) set at OpenArm's set-up and saved to flash, zeroed at the joint's zero
[OpenArm's docs, "1. Motor ID" and "4. Motor Configuration"]; every other register at its
factory value (TIMEOUT 0: off, CTRL_MODE MIT), so the host must configure them. A motor whose
CAN_BR is not its bus's rate hears nothing and says nothing. Each joint's shaft is the plant's
(direction applied); the plant steps with the motors' torques (their 12-bit grids, their
clamps, their watchdogs), no joint has a brake. Until every motor has been enabled once the arm
rests on a stand (the plant's brakes grip: as a user starts a brakeless arm, supported or at
rest); from then on nothing holds it but the motors (disabled or silent, it falls).

:class:`DamiaoRig` carries the frames over ``socketpair(AF_UNIX, SOCK_SEQPACKET)`` as
``struct can_frame`` or, on a CAN FD bus, ``struct canfd_frame`` (:mod:`telesar.hw.fdbus`),
the host's ends as python-can buses (:attr:`DamiaoRig.buses`). ``"lockstep"``: each frame the
host sends is answered at once, and the plant steps one control period when every motor has
had its MIT command (time passes only so, or by :meth:`DamiaoRig.advance`: the host
stalled): every run gives the same numbers. ``"wallclock"``: a thread answers frames on the
wall clock and steps the plant every period whatever the host does; with ``process=True`` in a
forked process of its own instead (as real motors, it then never waits for this process's
GIL: what the C++ host's timing needs; the plant there is the child's copy).
"""

from __future__ import annotations

import multiprocessing
import os
import select
import signal
import socket
import threading
import time

import numpy as np

from telesar.hw import damiao as dm
from telesar.hw.config import RobotConfig
from telesar.hw.damiao_sim import SimulatedDamiaoMotor
from telesar.hw.drive_process import orphan_watch
from telesar.hw.fdbus import FdBus, pack_fd_frame, pack_frame, unpack_fd_frame, unpack_frame
from telesar.sim.plant import MujocoArm

MODES = ("lockstep", "wallclock")


class DamiaoNetwork:
    """The motors of ``config`` around ``plant``. ``saved``: registers by joint name saved over
    the shipped ones; ``zero_error``: [rad] by joint name, how far from the joint's zero the
    motor was zeroed (a stale zero); ``mounted``: the model by joint name where another motor
    than the configured one is mounted. ``lockstep``: the plant steps once every motor has been
    commanded; ``clock``: the motors' clock [s] (default: the plant's time)."""

    def __init__(
        self,
        config: RobotConfig,
        plant: MujocoArm,
        saved: dict | None = None,
        zero_error: dict | None = None,
        mounted: dict | None = None,
        lockstep: bool = True,
        clock=None,
    ) -> None:
        self.config, self.plant, self.dt, self.lockstep = config, plant, plant.dt, lockstep
        self.clock = clock or (lambda: self.time)
        self.time, self.cycles = 0.0, 0
        n = len(config.joints)
        self.joint_tau = np.zeros(n)  # [N m] each motor's torque, at its joint
        self.lose = np.zeros(n, dtype=int)  # feedback frames the bus is to lose, per motor
        self.lost = np.zeros(n, dtype=int)
        self.code = {name: dm.can_br_code(b.bitrate, b.data_bitrate if b.fd else None)
                     for name, b in config.buses.items()}  # fmt: skip
        plant.set_brakes(np.ones(plant.arm.dof, dtype=bool))  # the stand, until all enable
        self.on_stand = True
        self.motors = []
        for i, j in enumerate(config.joints):
            shipped = {dm.ESC_ID: j.can_id, dm.MST_ID: j.master_id, dm.CAN_BR: self.code[j.bus]}
            registers = shipped | (saved or {}).get(j.name, {})
            zero = j.direction * (j.zero_offset + (zero_error or {}).get(j.name, 0.0))
            model = (mounted or {}).get(j.name, j.motor)
            self.motors.append(SimulatedDamiaoMotor(model, self._shaft(i), self._torque(i),
                                                    saved=registers, zero=zero))  # fmt: skip
        self.baud = [m.registers[dm.CAN_BR] for m in self.motors]  # the rate each one runs
        self._index = {(j.bus, j.can_id): i for i, j in enumerate(config.joints)}
        self._commanded: set[int] = set()

    def _shaft(self, i: int):
        d = self.config.joints[i].direction
        return lambda: (d * float(self.plant.data.qpos[i]), d * float(self.plant.data.qvel[i]))

    def _torque(self, i: int):
        d = self.config.joints[i].direction

        def out(tau: float) -> None:
            self.joint_tau[i] = d * tau

        return out

    def receive(self, bus: str, can_id: int, data: bytes) -> list[tuple[int, bytes]]:
        """A frame on ``bus``: every motor on it that runs the bus's rate takes it; their
        answers (id, data), less those the bus is to lose."""
        t, data = self.clock(), bytes(data)
        i = self._index.get((bus, can_id))
        if i is not None and len(data) == 8 and dm.special_command(data) is None:
            self._commanded.add(i)
        out = []
        for k, (m, j) in enumerate(zip(self.motors, self.config.joints, strict=True)):
            if j.bus != bus or self.baud[k] != self.code[bus]:
                continue
            for answer in m.handle(can_id, data, t):
                if self.lose[k] > 0:
                    self.lose[k], self.lost[k] = self.lose[k] - 1, self.lost[k] + 1
                    continue
                out.append(answer)
        if self.lockstep and len(self._commanded) == len(self.motors):
            self.step()
        return out

    def step(self) -> None:
        """One control period of the plant under the motors' torques."""
        t = self.clock()
        for m in self.motors:
            m.step(t)
        if self.on_stand and all(m.enabled for m in self.motors):  # off the stand: no brakes
            self.plant.set_brakes(np.zeros(self.plant.arm.dof, dtype=bool))
            self.on_stand = False
        limits = self.plant.arm.torque_limits
        self.plant.step(np.clip(self.joint_tau, -limits, limits))
        self.time += self.dt
        self.cycles += 1
        self._commanded.clear()

    def advance(self, seconds: float) -> None:
        """Time passes with no frame from the host (the host stalled)."""
        for _ in range(int(round(seconds / self.dt))):
            self.step()

    def motor(self, joint: str) -> SimulatedDamiaoMotor:
        return self.motors[[j.name for j in self.config.joints].index(joint)]


class DamiaoRig:
    """The network over socketpairs; ``buses``: the host's python-can buses (FdBus)."""

    def __init__(self, config: RobotConfig, plant: MujocoArm, mode: str = "lockstep",
                 process: bool = False, **network) -> None:  # fmt: skip
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        if process and mode != "wallclock":
            raise ValueError("process=True runs the motors on the wall clock: mode='wallclock'")
        self.mode, self.config = mode, config
        epoch = time.monotonic()
        wall = (lambda: time.monotonic() - epoch) if mode == "wallclock" else None
        self.network = DamiaoNetwork(config, plant, lockstep=mode == "lockstep", clock=wall,
                                     **network)  # fmt: skip
        self._pairs = {n: socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
                       for n in config.buses}  # fmt: skip
        self.fds = {n: p[1].fileno() for n, p in self._pairs.items()}  # the motors' ends
        self.host_fds = {n: p[0].fileno() for n, p in self._pairs.items()}  # the C++ host's
        for fd in self.fds.values():
            os.set_blocking(fd, False)
        serve = self.serve if mode == "lockstep" else None
        self.buses = {n: FdBus(p[0].fileno(), n, on_send=serve) for n, p in self._pairs.items()}
        self._lock, self._stop = threading.RLock(), threading.Event()
        self.malformed = 0  # messages that were neither frame
        self._thread = threading.Thread(target=self._run, args=(wall,), daemon=True)
        self._process = None
        if process:
            self._stop_r, self._stop_w = os.pipe()
            ctx = multiprocessing.get_context("fork")
            self._process = ctx.Process(target=self._child, args=(wall,), daemon=True)
            self._process.start()
        elif mode == "wallclock":
            self._thread.start()

    @property
    def time(self) -> float:
        """[s] the plant's time."""
        return self.network.time

    @property
    def plant(self) -> MujocoArm:
        return self.network.plant

    def serve(self) -> int:
        """Delivers every pending frame, writes the motors' answers; how many frames."""
        count = 0
        with self._lock:
            for name, fd in self.fds.items():
                fd_bus = self.config.buses[name].fd
                while True:
                    try:
                        raw = os.read(fd, 72)
                    except (BlockingIOError, InterruptedError):
                        break
                    frame = unpack_fd_frame(raw) or unpack_frame(raw)
                    if frame is None or frame[2]:  # not a frame; extended, RTR or error
                        self.malformed += frame is None
                        continue
                    count += 1
                    for can_id, data in self.network.receive(name, frame[0], frame[1]):
                        out = pack_fd_frame(can_id, data) if fd_bus else pack_frame(can_id, data)
                        os.write(fd, out)
        return count

    def _child(self, wall) -> None:
        """The forked motors: :meth:`_run` until the parent writes to the stop pipe or dies."""
        stop_fd = orphan_watch(self._stop_r, self._stop_w)
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent stops us (Ctrl-C is its own)
        self._run(wall, stop_fd)

    def _run(self, wall, stop_fd: int | None = None) -> None:
        """Wallclock: frames as they come, the plant stepped every period on the wall."""
        net, last = self.network, wall()
        watch = list(self.fds.values()) + ([] if stop_fd is None else [stop_fd])
        while not self._stop.is_set():
            if stop_fd in select.select(watch, [], [], 1e-4)[0]:
                return
            self.serve()
            with self._lock:
                while wall() - last >= net.dt:
                    net.step()
                    last += net.dt

    # Fault injection (not into a forked process's motors).
    def _here(self) -> None:
        if self._process is not None:
            raise RuntimeError("the motors run in a process of their own (process=True)")

    def advance(self, seconds: float) -> None:
        """Lockstep: ``seconds`` pass with the host silent (a host stall)."""
        self._here()
        with self._lock:
            self.network.advance(seconds)

    def kill(self, joint: str) -> None:
        """The motor of ``joint`` loses power: silent, no torque."""
        self._here()
        with self._lock:
            self.network.motor(joint).power_off()

    def lose(self, joint: str, frames: int = 1) -> None:
        """The bus loses the next ``frames`` answers of ``joint``'s motor."""
        self._here()
        with self._lock:
            self.network.lose[[j.name for j in self.config.joints].index(joint)] += frames

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        if self._process is not None:
            if self._process.is_alive():
                os.write(self._stop_w, b"x")
                self._process.join(timeout=5.0)
                if self._process.is_alive():
                    self._process.kill()
            os.close(self._stop_r)
            os.close(self._stop_w)
            self._process = None
        for bus in self.buses.values():
            bus.shutdown()
        for a, b in self._pairs.values():
            a.close()
            b.close()
