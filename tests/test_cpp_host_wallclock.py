"""The C++ host in its thread against drives in a process of their own (wall clock): the drives
stall (SIGSTOP), the host goes silent; and the host in a process of its own, stopped (SIGSTOP),
against drives in this one. Asserted on what each side must do, not on timing.

Run as a script (``python this_file.py '{"can0": fd, ...}'``), this file is that host process.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import re
import select
import signal
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import telesar
from telesar.hw.can_arm import CanArm
from telesar.hw.config import ROBOT_TOML, load_config
from telesar.hw.cpp_host import STATES, CppHost
from telesar.hw.drive_process import DriveThread
from telesar.hw.fdbus import FdBus, unpack_frame
from telesar.hw.rig import simulated_sockets
from telesar.sim import MujocoArm

FIG4_Q = telesar.keyframe("fig4")
HOST_LOST = {0x8250, 0x8130}  # EMCY: RPDO deadline, host heartbeat lost
# SCHED_FIFO of the host process's C++ thread and of the drives' thread, where granted: on a
# loaded machine a 10 ms RPDO deadline otherwise trips before the host is stopped.
PRIORITY = 50


def _drives_say(host) -> list[dict]:
    """Two cycles (what the drives sent meanwhile, then their answer to a cycle): their state."""
    for _ in range(2):
        host.tick()
        time.sleep(0.05)
    return host.drives()


def _holding(arm: CanArm, fds: dict[str, int]) -> CppHost:
    """The C++ host (impedance, not started) on an enabled CanArm, holding its pose."""
    host = CppHost(arm, fds, "impedance")
    host.set_reference(arm.arm.gravity_torques(arm.q))
    host.post(X_WT0=arm.arm.tool_pose(arm.q), q_joint0=float(arm.q[2]))
    return host


@contextlib.contextmanager
def _running():
    """(plant, CanArm, DriveProcess, CppHost): the C++ host in its thread holding the arm."""
    plant = MujocoArm("ideal")
    plant.reset(FIG4_Q)
    config = load_config(ROBOT_TOML, plant.arm)
    with simulated_sockets(config, plant, "wallclock") as (arm, drives, fds):
        arm.enable()
        arm.read()
        host = _holding(arm, fds)
        host.start()
        try:
            yield plant, arm, drives, host
        finally:
            host.stop()


def test_stalled_drives_are_a_stale_feedback_stop_that_brakes():
    with _running() as (plant, arm, drives, host):
        time.sleep(0.2)
        drives.pause()  # the drives' process stops: no feedback
        time.sleep(0.2)
        drives.resume()
        time.sleep(0.6)  # the rest of the 0.5 s controlled stop, then disabled
        host.stop()
        r = host.records()
        stale_ticks = round(0.003 / arm.dt)  # the supervisor's stale_time at this rate
        # The first tick whose feedback is older than the limit is a stop.
        first = int(np.argmax(r["feedback_age"] > stale_ticks))
        assert r["feedback_age"][first] > stale_ticks and r["state"][first] != 0
        assert "feedback_stale" in host.latched and STATES[int(r["state"][-1])] == "disabled"
        # Once disabled the host only ever sent "disable operation" (0x0007): the drives,
        # running again, are out of operation enabled (their brakes grip).
        assert all(d["statusword"] & 0x6F != 0x27 for d in _drives_say(host))


def test_a_silent_host_makes_the_drives_stop_on_their_own():
    with _running() as (plant, arm, drives, host):
        time.sleep(0.2)
        host.stop()  # the host goes silent: no RPDO, no heartbeat, no SYNC
        time.sleep(0.3)  # > the RPDO deadline (10 ms) and the heartbeat timeout (50 ms)
        drives_now = _drives_say(host)
        codes = {d["emergency_code"] for d in drives_now}
        assert codes & HOST_LOST, codes
        assert all(d["statusword"] & 0x6F != 0x27 for d in drives_now)


class _TracedArm(MujocoArm):
    """The plant, keeping its tool position (3,) [m] after each control period (``trace``)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.trace: list[np.ndarray] = []

    def step(self, tau: np.ndarray) -> None:
        super().step(tau)
        self.trace.append(self.tool_position())


@contextlib.contextmanager
def _host_process(fds: dict[str, int]):
    """The child process running this file on the host's ends ``fds``, once it said "running"
    (its C++ host holds the arm); killed on the way out, stopped or not."""
    child = subprocess.Popen(
        [sys.executable, __file__, json.dumps(fds)],
        pass_fds=tuple(fds.values()), stdin=subprocess.PIPE, stdout=subprocess.PIPE,
    )  # fmt: skip
    try:
        ready, _, _ = select.select([child.stdout], [], [], 60.0)  # imports and SDO set-up
        assert ready and child.stdout.readline() == b"running\n", "the host did not start"
        yield child
    finally:
        child.kill()
        child.wait()
        child.stdin.close()
        child.stdout.close()


def _emergencies(fds: dict[str, int]) -> dict[int, set[int]]:
    """The EMCY codes waiting on the host's ends ``fds`` (what it did not read), by node."""
    out: dict[int, set[int]] = {}
    for fd in fds.values():
        os.set_blocking(fd, False)
        with contextlib.suppress(BlockingIOError):
            while frame := unpack_frame(os.read(fd, 72)):
                can_id, data, _ = frame
                if 0x080 < can_id < 0x100 and len(data) == 8:
                    out.setdefault(can_id - 0x080, set()).add(struct.unpack_from("<H", data)[0])
    return out


def test_a_stopped_host_process_makes_the_drives_brake_within_5_mm():
    plant = _TracedArm("ideal")
    plant.reset(FIG4_Q)
    config = load_config(ROBOT_TOML, plant.arm)
    pairs = {n: socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET) for n in config.buses}
    host_fds = {n: p[0].fileno() for n, p in pairs.items()}
    drive_fds = {n: p[1].fileno() for n, p in pairs.items()}
    try:
        with (
            DriveThread(config, plant, drive_fds, PRIORITY) as drives,
            _host_process(host_fds) as child,
        ):
            time.sleep(0.2)  # the host holds the arm
            held = [d.statusword & 0x6F == 0x27 for d in drives.network.drives]
            stalled_from = len(plant.trace)
            os.kill(child.pid, signal.SIGSTOP)  # no RPDO, no heartbeat, no SYNC from now on
            assert os.WIFSTOPPED(os.waitpid(child.pid, os.WUNTRACED)[1])
            time.sleep(0.5)  # > the RPDO deadline (10 ms) and the heartbeat timeout (50 ms)
            drives.stop()
            assert drives.error is None and drives.alive is False
        # Every drive was enabled when the host stopped; then each, on its own: EMCY on the
        # bus, out of operation enabled, its brake gripping; the tool within 5 mm throughout.
        assert all(held), held
        sent = _emergencies(host_fds)
        for d in drives.network.drives:
            assert sent.get(d.node, set()) & HOST_LOST, (d.node, sent)
            assert d.statusword & 0x6F != 0x27, hex(d.statusword)
        assert plant.brakes.all(), plant.brakes
        x_stop = plant.trace[stalled_from - 1]
        moved = np.linalg.norm(np.array(plant.trace[stalled_from:]) - x_stop, axis=1)
        assert len(moved) * plant.dt >= 0.25 and moved.max() <= 0.005, moved.max()
    finally:
        for a, b in pairs.values():
            a.close()
            b.close()


def _host_main(fds: dict[str, int]) -> None:
    """The host's process: a CanArm on FdBus over ``fds`` (the host's ends), enabled, then the
    C++ host in its thread holding the arm; "running" on stdout, then on until killed (or
    stdin closes: the test process is gone)."""
    model = MujocoArm("ideal")  # the arm's models only: the plant is the test process's
    config = load_config(ROBOT_TOML, model.arm)
    buses = {name: FdBus(fd, name) for name, fd in fds.items()}
    arm = CanArm(config, model.arm, model.wrist_sensor, buses=buses)
    arm.enable()
    arm.read()
    host = _holding(arm, fds)
    host.start(priority=PRIORITY)
    print("running", flush=True)
    sys.stdin.buffer.read()
    host.stop()
    arm.close()


if __name__ == "__main__":
    _host_main(json.loads(sys.argv[1]))


# A parent that starts the simulated drives in a forked process, prints that process's pid
# and waits: SIGKILLed, it can close nothing.
_PARENT = """
import sys, time
from telesar.hw.config import ROBOT_TOML, load_config
from telesar.hw.drive_process import DriveProcess
from telesar.hw.rig import simulated_sockets
from telesar.sim import MujocoArm
plant = MujocoArm("ideal")
with simulated_sockets(load_config(ROBOT_TOML, plant.arm), plant, "wallclock") as (arm, drives, _):
    print(drives.process.pid, flush=True)
    time.sleep(60)
"""


def _gone(pid: int) -> bool:
    """The process has exited (a zombie, not yet reaped by its new parent, counts as gone)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except FileNotFoundError:
        return True
    return "\nState:\tZ" in status


def test_the_drives_process_dies_with_its_parent_killed():
    """SIGKILL of a `--sim wallclock` host: its simulated drives' process sees the stop pipe's
    end of file and exits (it spun at 40-60 % CPU forever before)."""
    parent = subprocess.Popen([sys.executable, "-c", _PARENT], stdout=subprocess.PIPE, text=True)
    try:
        child = int(parent.stdout.readline())
        assert not _gone(child)
        parent.kill()
        parent.wait(timeout=10)
        deadline = time.monotonic() + 10.0
        while not _gone(child):
            assert time.monotonic() < deadline, "the drives' process outlived its parent"
            time.sleep(0.01)
    finally:
        parent.kill()
        parent.wait()
        parent.stdout.close()


def test_a_stop_on_the_wall_clock_names_the_drive_and_its_emcy_code(capsys):
    """On the arm (the host's thread, drives on their own clock), as in lockstep: the fault's
    report names the joint whose drive sent the EMCY and its code, from the tick's record."""
    from telesar.hw.run_cpp import _Watch

    plant = MujocoArm("ideal")
    plant.reset(FIG4_Q)
    # Nothing is sent between the set-up and the host's start: on a loaded machine that gap may
    # outlast the drives' RPDO deadline and heartbeat timeout, a fault of its own before the EMCY
    # this test raises. Both wide here (the EMCY stops the arm whenever it comes).
    config = dataclasses.replace(load_config(ROBOT_TOML, plant.arm), rpdo_deadline=2.0,
                                 host_heartbeat_timeout=2.0)  # fmt: skip
    pairs = {n: socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET) for n in config.buses}
    try:
        with DriveThread(config, plant, {n: p[1].fileno() for n, p in pairs.items()}) as drives:
            buses = {n: FdBus(p[0].fileno(), n) for n, p in pairs.items()}
            arm = CanArm(config, plant.arm, plant.wrist_sensor, buses=buses)
            arm.enable()
            arm.read()
            host = _holding(arm, {n: p[0].fileno() for n, p in pairs.items()})
            watch = _Watch(host, arm, None)
            host.start()
            time.sleep(0.05)
            drives.drives.emergency("elbow")
            deadline = time.monotonic() + 5.0
            while watch.latched == 0:  # the watch reads the records while the thread runs
                assert time.monotonic() < deadline, "no fault latched"
                time.sleep(0.01)
                watch.take()
            host.stop()
            arm.close()
    finally:
        for a, b in pairs.values():
            a.close()
            b.close()
    out = capsys.readouterr().out
    assert re.search(r"tick \d+ \([\d.]+ s\): emergency\n  elbow: EMCY 0x2310 \(Current\)", out), (
        out
    )
