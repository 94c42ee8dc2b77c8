"""Simulated drives in a process of their own, on the wall clock, over socketpairs.

The C++ host's timing work and stall tests need drives that run while the host
does not: this process serves a :class:`telesar.hw.drive_sim.DriveNetwork`
over the drives' ends of socketpairs carrying ``struct can_frame`` (as a
SocketCAN bus would), with the drives' clocks on the wall, and the plant
stepping at each cycle's SYNC or by itself when no SYNC came for two periods.
"""

from __future__ import annotations

import multiprocessing
import os
import select
import signal
import time

from telesar.hw.config import RobotConfig
from telesar.sim.plant import MujocoArm


def _serve(
    config: RobotConfig, plant: MujocoArm, fds: dict[str, int], stop_fd: int, priority: int,
    cpu: int,
) -> None:  # fmt: skip
    from telesar.hw.drive_sim import DriveNetwork, SocketDrives

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent stops us (Ctrl-C is its own)
    # Real drives do not share the host's CPU: the simulated ones may ask for their own.
    if cpu >= 0:
        os.sched_setaffinity(0, {cpu})
    if priority > 0:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        except PermissionError:
            pass  # the drives then run at normal priority: their timing is noisier
    epoch = time.monotonic()
    network = DriveNetwork(config, plant, clock=lambda: time.monotonic() - epoch)
    drives = SocketDrives(network, fds)
    dt, last_step = network.dt, 0.0
    watch = [*fds.values(), stop_fd]
    # On a CPU of their own the drives poll (as a drive's firmware does): a host frame then
    # costs the host no wake-up of a sleeping process (which a CAN controller never needs).
    wait = 0.0 if cpu >= 0 else dt / 4
    while True:
        ready, _, _ = select.select(watch, [], [], wait)
        if stop_fd in ready:
            return
        steps = network.cycles
        drives.serve()
        now = time.monotonic() - epoch
        if network.cycles != steps:
            last_step = now
        elif now - last_step > 2 * dt:  # the host is silent: time goes on
            network.step()
            last_step += dt
        network.timers(now)
        drives._flush()


class DriveProcess:
    """Starts :func:`_serve` in a forked process on ``fds`` (the drives' ends), optionally
    at SCHED_FIFO ``priority`` and pinned to ``cpu`` (then it polls that CPU); ``stop()``."""

    def __init__(
        self, config: RobotConfig, plant: MujocoArm, fds: dict[str, int], priority: int = 0,
        cpu: int = -1,
    ) -> None:  # fmt: skip
        self._stop_r, self._stop_w = os.pipe()
        ctx = multiprocessing.get_context("fork")
        args = (config, plant, fds, self._stop_r, priority, cpu)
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
