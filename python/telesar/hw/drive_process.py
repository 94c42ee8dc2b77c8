"""Simulated drives on the wall clock over socketpairs: in a process of their own, or in a
thread of this one.

The C++ host's timing work and stall tests need drives that run while the host
does not: :func:`serve` serves a :class:`telesar.hw.drive_sim.DriveNetwork`
over the drives' ends of socketpairs carrying ``struct can_frame`` (as a
SocketCAN bus would), with the drives' clocks on the wall, and the plant
stepping at each cycle's SYNC or by itself when no SYNC came for two periods.
:class:`DriveProcess` runs it in a forked process (the host then runs here);
:class:`DriveThread` in a thread of this process (the plant stays readable here
while the host runs in another process, one that may be stopped).
"""

from __future__ import annotations

import multiprocessing
import os
import select
import signal
import threading
import time
from typing import TYPE_CHECKING

from telesar.hw.config import RobotConfig
from telesar.sim.plant import MujocoArm

if TYPE_CHECKING:
    from telesar.hw.drive_sim import SocketDrives


def wallclock_drives(config: RobotConfig, plant: MujocoArm, fds: dict[str, int]) -> SocketDrives:
    """The drives of ``config`` moving ``plant`` on ``fds`` (the drives' ends by bus), their
    clock on the wall [s] from now."""
    from telesar.hw.drive_sim import DriveNetwork, SocketDrives

    epoch = time.monotonic()
    network = DriveNetwork(config, plant, clock=lambda: time.monotonic() - epoch)
    return SocketDrives(network, fds)


def serve(drives: SocketDrives, stop_fd: int, poll: bool = False) -> None:
    """Serves ``drives`` (:func:`wallclock_drives`) until ``stop_fd`` is readable: frames as
    they come, the drives' timers, the plant at each SYNC or by itself when no SYNC came for
    two periods. ``poll``: never sleep (on a CPU of its own), else wait up to dt / 4."""
    network = drives.network
    dt = network.dt
    last_step = network.clock()  # [s] drives' clock of the last plant step
    watch = [*drives.fds.values(), stop_fd]
    # On a CPU of their own the drives poll (as a drive's firmware does): a host frame then
    # costs the host no wake-up of a sleeping process (which a CAN controller never needs).
    wait = 0.0 if poll else dt / 4
    while True:
        ready, _, _ = select.select(watch, [], [], wait)
        if stop_fd in ready:
            return
        steps = network.cycles
        drives.serve()
        now = network.clock()
        if network.cycles != steps:
            last_step = now
        elif now - last_step > 2 * dt:  # the host is silent: time goes on
            network.step()
            last_step += dt
        network.timers(now)
        drives._flush()


def orphan_watch(read_fd: int, write_fd: int) -> int:
    """In a forked child: closes its copy of the parent's end of the stop pipe and returns the
    end to watch, which then reads as readable (end of file) when the parent writes to it or
    dies, even by SIGKILL: the child never outlives it."""
    os.close(write_fd)
    return read_fd


def _fifo(priority: int) -> bool:
    """SCHED_FIFO at ``priority`` (> 0) for the calling thread; False if refused (the drives
    then run at normal priority: their timing is noisier)."""
    if priority <= 0:
        return False
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except PermissionError:
        return False
    return True


def _serve(
    config: RobotConfig, plant: MujocoArm, fds: dict[str, int], stop: tuple[int, int],
    priority: int, cpu: int,
) -> None:  # fmt: skip
    """The drive process: :func:`serve` at SCHED_FIFO ``priority``, on ``cpu``, if given, until
    the parent writes to the ``stop`` pipe (read end, write end) or dies."""
    stop_fd = orphan_watch(*stop)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent stops us (Ctrl-C is its own)
    # Real drives do not share the host's CPU: the simulated ones may ask for their own.
    if cpu >= 0:
        os.sched_setaffinity(0, {cpu})
    _fifo(priority)
    serve(wallclock_drives(config, plant, fds), stop_fd, poll=cpu >= 0)


class DriveProcess:
    """Starts :func:`_serve` in a forked process on ``fds`` (the drives' ends), optionally
    at SCHED_FIFO ``priority`` and pinned to ``cpu`` (then it polls that CPU); ``stop()``."""

    def __init__(
        self, config: RobotConfig, plant: MujocoArm, fds: dict[str, int], priority: int = 0,
        cpu: int = -1,
    ) -> None:  # fmt: skip
        self._stop_r, self._stop_w = os.pipe()
        ctx = multiprocessing.get_context("fork")
        args = (config, plant, fds, (self._stop_r, self._stop_w), priority, cpu)
        self.process = ctx.Process(target=_serve, args=args, daemon=True)

    def start(self) -> DriveProcess:
        self.process.start()
        return self

    def pause(self) -> None:
        """SIGSTOP: the drives' process stalls (its frames stop)."""
        os.kill(self.process.pid, signal.SIGSTOP)

    def resume(self) -> None:
        os.kill(self.process.pid, signal.SIGCONT)

    def stop(self) -> None:
        if self.process.is_alive():
            self.resume()
            os.write(self._stop_w, b"x")
            self.process.join(timeout=5.0)
            if self.process.is_alive():
                self.process.kill()
        os.close(self._stop_r)
        os.close(self._stop_w)


class DriveThread:
    """:func:`serve` in a thread of this process on ``fds`` (the drives' ends), optionally at
    SCHED_FIFO ``priority`` (``realtime``: granted): ``drives`` (a SocketDrives) and its
    ``network`` and plant stay here, for a host in another process. Read them while the
    thread runs only for what one attribute read gives (a drive's statusword); the rest after
    :meth:`stop`. ``error``: what ended the thread, if not stop."""

    def __init__(
        self, config: RobotConfig, plant: MujocoArm, fds: dict[str, int], priority: int = 0
    ) -> None:
        self.drives = wallclock_drives(config, plant, fds)
        self.network = self.drives.network
        self.priority, self.realtime = priority, False
        self.error: Exception | None = None
        self._stop_r, self._stop_w = os.pipe()
        self._stopped = False
        self._thread = threading.Thread(target=self._run, name="drives", daemon=True)

    def _run(self) -> None:
        try:
            self.realtime = _fifo(self.priority)
            serve(self.drives, self._stop_r)
        except Exception as e:  # kept for the caller (the drives stopped answering)
            self.error = e

    def start(self) -> DriveThread:
        self._thread.start()
        return self

    @property
    def alive(self) -> bool:
        return self._thread.is_alive()

    def stop(self) -> None:
        """Stops and joins the thread (no-op once stopped)."""
        if self._stopped:
            return
        if self._thread.is_alive():
            os.write(self._stop_w, b"x")
            self._thread.join(timeout=5.0)
        os.close(self._stop_r)
        os.close(self._stop_w)
        self._stopped = True

    def __enter__(self) -> DriveThread:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()
