"""The C++ CAN host (telesar._core.CanHost via CppHost) on simulated drives over socketpairs.

Set-up by CanArm (python-canopen SDO) over FdBus, then the C++ host takes over on the
same descriptors; lockstep: the test serves the drives between ticks (deterministic)."""

from __future__ import annotations

import contextlib
import os
import socket
import struct
import subprocess
import time

import numpy as np
import pytest
from cpp_programs import program

import telesar
from telesar import _core
from telesar.control import GravityCompensation
from telesar.hw.can_arm import CanArm
from telesar.hw.config import ROBOT_TOML, load_config
from telesar.hw.cpp_host import STATES, CppHost, fault_names
from telesar.hw.drive_sim import DriveNetwork, SocketDrives
from telesar.hw.fdbus import CAN_ERR_FLAG, FdBus, pack_frame
from telesar.sim import ClosedLoop, MujocoArm

FIG4_Q = telesar.keyframe("fig4")
DAMPING = 10.0  # [N m s/rad] gravity compensation that holds the arm within 1 mm for 1 s
CAN_ERR_BUSOFF = 0x40


@contextlib.contextmanager
def rig():
    """(plant, SocketDrives, enabled CanArm, host fds by bus)."""
    plant = MujocoArm("ideal")
    plant.reset(FIG4_Q)
    config = load_config(ROBOT_TOML, plant.arm)
    pairs = {n: socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET) for n in config.buses}
    sim = SocketDrives(DriveNetwork(config, plant), {n: p[1].fileno() for n, p in pairs.items()})
    buses = {n: FdBus(p[0].fileno(), n, on_send=sim.serve) for n, p in pairs.items()}
    arm = CanArm(config, plant.arm, plant.wrist_sensor, buses=buses, clock=lambda: sim.time,
                 feedback_timeout=0.0)  # fmt: skip
    try:
        arm.enable()
        yield plant, sim, arm, {n: p[0].fileno() for n, p in pairs.items()}
    finally:
        arm.close()
        for a, b in pairs.values():
            a.close()
            b.close()


def _pd_joint(plant) -> float:
    return float(FIG4_Q[plant.arm.joint_names.index("shoulder_yaw")])


def _host(plant, arm, fds, kind="gravity", **kw) -> CppHost:
    host = CppHost(arm, fds, kind, damping=DAMPING, **kw)
    host.set_reference(plant.arm.gravity_torques(FIG4_Q))
    host.post(X_WT0=plant.arm.tool_pose(FIG4_Q), q_joint0=_pd_joint(plant))
    return host


def _run(host, sim, ticks):
    for _ in range(ticks):
        host.tick()
        sim.serve()
    return host.records()


def _cpp_run(kind, ticks=1000):
    with rig() as (plant, sim, arm, fds):
        host = _host(plant, arm, fds, kind)
        return _run(host, sim, ticks), host.stats()


def _python_run(kind, ticks=1000):
    with rig() as (plant, sim, arm, fds):
        if kind == "gravity":
            controller = GravityCompensation(plant.arm, DAMPING, plant.wrist_sensor)
        else:
            controller = telesar.ImpedanceController(plant.arm)
        limits = arm.config.safety_limits(plant.arm)
        supervisor = telesar.SafetySupervisor(plant.arm, plant.dt, limits)
        supervisor.set_reference(plant.arm.gravity_torques(FIG4_Q))
        loop = ClosedLoop(arm, controller, supervisor)
        X0, qs = plant.arm.tool_pose(FIG4_Q), []
        for _ in range(ticks):
            loop.tick(X0, q_joint0=_pd_joint(plant))
            qs.append(loop.last_reading.q)
        return np.array(qs)


@pytest.mark.parametrize("kind", ["gravity", "impedance"])
def test_holds_the_arm_as_the_python_host_does(kind):
    records, stats = _cpp_run(kind)
    arm = MujocoArm("ideal").arm
    X0 = arm.tool_pose(FIG4_Q)
    moved = max(np.linalg.norm(arm.tool_pose(q)[:3, 3] - X0[:3, 3]) for q in records["q"])
    assert moved < 1e-3, moved  # [m]
    assert (records["state"] == 0).all() and (records["latched"] == 0).all()
    assert records["feedback_age"].max() == 0 and records["sensor_age"].max() == 0
    assert np.array_equal(records["tick"], np.arange(1000))
    assert stats["ticks"] == 1000 and stats["malformed"] == stats["unexpected"] == 0
    # The Python host on the same lockstep simulation: the same q to encoder resolution.
    q_python = _python_run(kind)
    assert np.abs(records["q"] - q_python).max() <= 5e-5
    # Two C++ runs: bit-identical.
    again, _ = _cpp_run(kind, 300)
    for name in ("q", "qd", "tau_command", "tau_measured", "wrench_S", "F_ext_WT"):
        assert np.array_equal(records[name][:300], again[name]), name
    print(f"{kind}: tick work median {np.median(records['work']) * 1e6:.1f} us, "
          f"max {records['work'].max() * 1e6:.1f} us")  # fmt: skip


def _sniff(sim):
    """Every RPDO1 (joint node -> controlwords) the drives receive from now on."""
    seen, receive = [], sim.network.receive

    def spy(bus, can_id, data):
        if 0x200 < can_id < 0x280 and len(data) == 4:
            seen.append((sim.network.cycles, *struct.unpack("<Hh", data)))
        receive(bus, can_id, data)

    sim.network.receive = spy
    return seen


def test_emergency_stops_within_two_ticks_and_brakes():
    with rig() as (plant, sim, arm, fds):
        host = _host(plant, arm, fds)
        _run(host, sim, 20)
        seen = _sniff(sim)
        sim.emergency(arm.joints[3].name)
        records = _run(host, sim, 2)
        assert (records["state"] != 0).any() and "emergency" in fault_names(records["latched"][-1])
        assert host.drives()[3]["emergency"] and host.drives()[3]["emergency_code"] == 0x2310
        records = _run(host, sim, 600)  # the controlled stop (0.5 s), then disabled
        assert STATES[records["state"][-1]] == "disabled" and host.braked
        first = int(np.argmax(records["state"] == 2))
        assert (records["tau_command"][first:] == 0).all()
        words = [(cw, tau) for _, cw, tau in seen]
        k = words.index((0x0007, 0))
        assert all(cw == 0x000F for cw, _ in words[:k]) and all(w == (7, 0) for w in words[k:])
        assert plant.brakes.all()


def test_killed_drive_ft_and_reboot_are_faults():
    cases = [("kill", "feedback_stale", 5), ("kill_ft", "ft_stale", 5), ("reboot", "node_state", 2)]
    for what, fault, within in cases:
        with rig() as (plant, sim, arm, fds):
            host = _host(plant, arm, fds)
            _run(host, sim, 10)
            getattr(sim, what)(*([] if what == "kill_ft" else [arm.joints[5].name]))
            records = _run(host, sim, within)
            assert fault in fault_names(records["latched"][-1]), (what, records["latched"])


def test_malformed_unexpected_and_bus_off():
    with rig() as (plant, sim, arm, fds):
        host = _host(plant, arm, fds)
        _run(host, sim, 5)
        fd = sim.fds["can1"]
        node = arm.joints[2].node_id
        os.write(fd, b"\x00" * 10)  # not a struct can_frame
        os.write(fd, pack_frame(0x180 + node, b"\x01\x02\x03"))  # TPDO1 of 3 bytes
        os.write(fd, pack_frame(0x123, b"\x01"))  # nobody's
        os.write(fd, pack_frame(0x700 + 99, b"\x05\x00"))  # an unknown node's heartbeat of 2 bytes
        records = _run(host, sim, 1)
        stats = host.stats()
        assert stats["malformed"] == 3 and stats["unexpected"] == 1
        assert records["state"][-1] == 0 and records["malformed"][-1] == 3
        _run(host, sim, 5)
        assert host.state == "running"
        # A bus-off error frame: a fault.
        os.write(fd, struct.pack("=IB3x8s", CAN_ERR_FLAG | CAN_ERR_BUSOFF, 8, bytes(8)))
        records = _run(host, sim, 1)
        assert host.stats()["bus_off"] and host.stats()["error_frames"] == 1
        assert "drive_fault" in fault_names(records["latched"][-1])


def test_gains_posted_every_tick_and_validated():
    with rig() as (plant, sim, arm, fds):
        host = _host(plant, arm, fds, "impedance")
        for k in range(200):
            host.post(Kd=np.eye(3) * (300 + k), Bd=30.0, Kd_rot=np.diag([10.0, 11.0, 12.0]))
            host.tick()
            sim.serve()
        assert host.stats()["gains_refused"] == 0 and host.state == "running"
        with pytest.raises(ValueError, match="Md"):
            host.post(Md=-np.eye(3))
        with pytest.raises(ValueError, match="X_WT0 must be finite"):
            host.post(X_WT0=np.full((4, 4), np.nan))
        with pytest.raises(ValueError, match="unknown gain"):
            host.post(Kp=1.0)
        gravity = CppHost(arm, fds, "gravity")
        with pytest.raises(ValueError, match="impedance"):
            gravity.post(Kd=300.0)


def test_reader_that_never_reads_loses_records_not_ticks():
    with rig() as (plant, sim, arm, fds):
        host = _host(plant, arm, fds, ring_capacity=64)
        _run(host, sim, 0)
        for _ in range(200):
            host.tick()
            sim.serve()
        stats = host.stats()
        assert stats["ticks"] == 200 and stats["drops"] == 200 - 64
        records = host.records()
        assert np.array_equal(records["tick"], np.arange(64))


def test_thread_start_stop_repeatable():
    with rig() as (plant, sim, arm, fds):
        host = _host(plant, arm, fds, ring_capacity=256)
        for _ in range(100):
            host.start(2000.0)
            host.stop()
        assert not host.running
        realtime = host.start(1000.0, priority=10)
        assert realtime["priority"]["asked"] and realtime["cpu"]["asked"] is False
        assert realtime["priority"]["granted"] or realtime["priority"]["error"]
        with pytest.raises(RuntimeError, match="running"):
            host.tick()
        time.sleep(0.3)  # nobody reads the ring nor serves the drives: drops, then a stop
        host.stop()
        stats = host.stats()
        assert stats["ticks"] > 100 and stats["drops"] > 0
        assert "feedback_stale" in host.latched
        records = host.records()
        assert len(records) == 256 and (np.diff(records["t"]) > 0).all()


def test_open_socketcan_is_refused_clearly_here():
    with pytest.raises(RuntimeError) as error:
        fd = _core.open_socketcan("can0")
        pytest.skip(f"this kernel has SocketCAN (fd {fd})")
    assert "SocketCAN is not available: socket(PF_CAN) failed: " in str(error.value)
    print(error.value)


def test_tick_does_not_allocate():
    """telesar_host_alloc (cpp/bench/host_alloc.cpp, built with the wheel): operator new
    counted over 1000 ticks of each controller and a gains change."""
    run = subprocess.run([str(program("telesar_host_alloc"))], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "allocations=0" in run.stdout


@pytest.mark.slow
def test_fig7_teleop_through_the_cpp_host_matches_the_direct_run_bit_for_bit_again():
    from telesar.experiments.teleop import VARIANTS
    from telesar.teleop.operator import scripted
    from telesar.teleop.session import run

    config = load_config(ROBOT_TOML, telesar.load_arm())
    # "ours", 3 s: the engagement (1 s), the first dwell and the first 5 cm move along x.
    strategy, mapping, gain = VARIANTS["ours"]
    kw = {"mapping": mapping, "observer_gain": gain, "duration": 3.0}
    direct = run(scripted("fig7"), "ideal", strategy, **kw)[0].arrays()
    log, loop = run(scripted("fig7"), "ideal", strategy, robot_config=config, host="cpp", **kw)
    hil = log.arrays()
    again = run(scripted("fig7"), "ideal", strategy, robot_config=config, host="cpp", **kw)[0]
    for name, values in again.arrays().items():  # lockstep, loopback UDP: identical
        np.testing.assert_array_equal(hil[name], values, err_msg=name)
    n = len(direct["t"])
    assert loop.host.master == {"accepted": n, "resyncs": 0, "rejected": {}}
    np.testing.assert_array_equal(hil["t"], direct["t"])
    np.testing.assert_array_equal(hil["master"], direct["master"])
    # The target from the packet: the master frame's round trip and the quaternion's only.
    assert np.abs(hil["target"] - direct["target"]).max() < 1e-12
    assert np.ptp(direct["slave"][:, 0]) > 0.045  # [m] the slave followed the move
    # The CAN path's quantisation (encoders, rpm, per-mille torque, F/T counts): measured
    # 0.050 mm on the tool (the Python host on CanArm: 0.064 mm); 0.2 mm.
    assert np.linalg.norm(hil["slave"] - direct["slave"], axis=1).max() < 2e-4
    assert np.abs(hil["slave_swivel"] - direct["slave_swivel"]).max() < 1e-3  # [rad]
    # The host's swivel estimate and yaw target (its records): the same C++ pieces on the same
    # accelerometer readings and nearly the same joints (measured 3e-13 and 1e-13 rad).
    for name in ("estimated_swivel", "yaw_target"):
        assert np.ptp(direct[name]) > 1e-3
        assert np.abs(hil[name] - direct[name]).max() < 1e-9, name


def _frames_on_the_wire(sim) -> dict[str, list]:
    """Every frame the drives receive from now on, per bus: (cycle, id, data)."""
    seen, receive = {}, sim.network.receive

    def spy(bus, can_id, data):
        seen.setdefault(bus, []).append((sim.network.cycles, can_id, bytes(data)))
        receive(bus, can_id, data)

    sim.network.receive = spy
    return seen


@pytest.mark.parametrize("kind", ["gravity", "impedance"])
def test_the_python_and_cpp_hosts_send_the_same_frames_byte_for_byte(kind):
    """The same tick (ControlTick) and codecs (telesar/protocol) in both hosts: on the same
    lockstep rig every bus carries the same frames in the same order, RPDOs, heartbeats and
    SYNCs, for 300 ticks (the buses' interleaving aside: each bus is a wire of its own)."""
    ticks, push = 300, np.array([0.0, 0.0, -15.0])  # [N] on the hand from tick 100: torques vary
    with rig() as (plant, sim, arm, fds):
        host = _host(plant, arm, fds, kind)
        cpp = _frames_on_the_wire(sim)
        _run(host, sim, 100)
        plant.push(push)
        _run(host, sim, ticks - 100)
    with rig() as (plant, sim, arm, fds):
        if kind == "gravity":
            controller = GravityCompensation(plant.arm, DAMPING, plant.wrist_sensor)
        else:
            controller = telesar.ImpedanceController(plant.arm)
        supervisor = telesar.SafetySupervisor(
            plant.arm, plant.dt, arm.config.safety_limits(plant.arm)
        )
        supervisor.set_reference(plant.arm.gravity_torques(FIG4_Q))
        loop = ClosedLoop(arm, controller, supervisor)
        python = _frames_on_the_wire(sim)
        X0 = plant.arm.tool_pose(FIG4_Q)
        for k in range(ticks):
            if k == 100:
                plant.push(push)
            loop.tick(X0, q_joint0=_pd_joint(plant))
    assert sorted(cpp) == sorted(python) == sorted(arm.config.buses)
    rpdos = [f for frames in cpp.values() for f in frames if 0x200 < f[1] < 0x280]
    assert len(rpdos) == 7 * ticks and len({f[2] for f in rpdos}) > 50  # the torques vary
    for bus in cpp:
        assert cpp[bus] == python[bus], bus
