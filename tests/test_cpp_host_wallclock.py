"""The C++ host in its thread against drives in a process of their own (wall clock): the drives
stall (SIGSTOP), the host goes silent. Asserted on what each side must do, not on timing."""

from __future__ import annotations

import contextlib
import time

import numpy as np

import telesar
from telesar.hw.config import ROBOT_TOML, load_config
from telesar.hw.cpp_host import STATES, CppHost
from telesar.hw.rig import simulated_sockets
from telesar.sim import MujocoArm

FIG4_Q = telesar.keyframe("fig4")


def _drives_say(host) -> list[dict]:
    """Two cycles (what the drives sent meanwhile, then their answer to a cycle): their state."""
    for _ in range(2):
        host.tick()
        time.sleep(0.05)
    return host.drives()


@contextlib.contextmanager
def _running():
    """(plant, CanArm, DriveProcess, CppHost): the C++ host in its thread holding the arm."""
    plant = MujocoArm("ideal")
    plant.reset(FIG4_Q)
    config = load_config(ROBOT_TOML, plant.arm)
    with simulated_sockets(config, plant, "wallclock") as (arm, drives, fds):
        arm.enable()
        arm.read()
        host = CppHost(arm, fds, "impedance")
        host.set_reference(plant.arm.gravity_torques(arm.q))
        host.post(x0=plant.arm.tool_pose(arm.q), q_joint0=float(arm.q[2]))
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
        assert codes & {0x8250, 0x8130}, codes  # RPDO deadline or host heartbeat lost
        assert all(d["statusword"] & 0x6F != 0x27 for d in drives_now)
