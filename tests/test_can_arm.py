"""CanArm against simulated CiA 402 drives on python-can's virtual bus (hardware in the loop)."""

from __future__ import annotations

import itertools
import time

import can
import numpy as np
import pytest

import telesar
from telesar.hw import cia402 as co
from telesar.hw.can_arm import CanArm
from telesar.hw.config import ROBOT_TOML, load_config
from telesar.hw.drive_sim import SimulatedArm
from telesar.sim import ClosedLoop, MujocoArm

EXAMPLE = ROBOT_TOML
FIG4_Q = telesar.keyframe("fig4")
_channels = itertools.count()


@pytest.fixture
def rig():
    """A fresh plant, its simulated drives and an enabled CanArm on private channels."""
    plant = MujocoArm("ideal")
    plant.reset(FIG4_Q)
    config = load_config(EXAMPLE, plant.arm)
    sim = SimulatedArm(config, plant, channel_prefix=f"test{next(_channels)}-").start()
    arm = CanArm(config, plant.arm, plant.wrist_sensor, "virtual", sim.channels)
    yield plant, sim, arm
    arm.close()
    sim.close()


def _loop(plant, arm):
    controller = telesar.ImpedanceController(plant.arm)
    supervisor = telesar.SafetySupervisor(plant.arm, plant.dt)
    return ClosedLoop(arm, controller, supervisor), supervisor


def test_setup_maps_pdos_and_enables(rig):
    plant, sim, arm = rig
    arm.enable()
    for drive in sim.drives:
        assert drive.mapping == {k: list(v) for k, v in co.DEFAULT_MAPPING.items()}
        assert drive.od[(0x6060, 0)] == co.CST_MODE and drive.status == co.SW_SWITCHED_ON
        assert drive.od[(0x1017, 0)] == 100  # [ms] heartbeat
    reading = arm.read()
    assert sim.cycles == 0  # switched on, torque off: the brakes hold, no time passes
    np.testing.assert_allclose(reading.q, plant.data.qpos, atol=5e-5)  # encoder resolution
    assert reading.faults == frozenset() and reading.feedback_age == 0
    # The first write enables operation with its torque: no cycle of zero torque.
    arm.write(plant.arm.gravity_torques(reading.q))
    reading = arm.read()
    assert all(d.enabled for d in sim.drives) and sim.cycles == 1
    np.testing.assert_allclose(reading.tau, plant.arm.gravity_torques(FIG4_Q), atol=0.05)
    assert reading.faults == frozenset()


def test_rated_torque_mismatch_is_refused(rig):
    plant, sim, arm = rig
    sim.drives[3].od[(0x6076, 0)] = 150  # 0.15 N m, the configuration says 0.2
    with pytest.raises(RuntimeError, match="drive 'elbow': rated torque"):
        arm.enable()


def test_silent_drive_is_reported(rig):
    plant, sim, arm = rig
    sim.kill("wrist_pitch")
    with pytest.raises(RuntimeError, match=r"'wrist_pitch' \(node 6 on can2\) does not answer SDO"):
        arm.enable()


def test_hold_through_can_matches_the_direct_simulation(rig):
    plant, sim, arm = rig
    arm.enable()
    loop, supervisor = _loop(plant, arm)
    X0 = plant.arm.tool_pose(FIG4_Q)
    for _ in range(300):
        loop.tick(X0)
    assert supervisor.state == "running"
    assert np.linalg.norm(plant.tool_position() - X0[:3, 3]) < 1e-3


def test_fig5_push_through_can_matches_the_direct_run():
    from telesar.experiments.fig5 import run_case

    config = load_config(EXAMPLE, telesar.load_arm())
    direct = run_case("x", 7.5, "ideal")
    hil = run_case("x", 7.5, "ideal", robot_config=config)
    assert hil.metrics["backend"] == "can"
    n = min(len(direct.t), len(hil.t))
    # Encoder counts, per-mille torques and F/T counts quantise the CAN path: 0.5 mm.
    assert np.abs(direct.x_measured[:n] - hil.x_measured[:n]).max() < 5e-4
    assert abs(direct.metrics["overshoot_measured"] - hil.metrics["overshoot_measured"]) < 0.01


def _running(rig):
    """The rig enabled and held at the Fig. 4 pose for 20 supervised cycles."""
    plant, sim, arm = rig
    arm.enable()
    loop, supervisor = _loop(plant, arm)
    X0 = plant.arm.tool_pose(FIG4_Q)
    for _ in range(20):
        loop.tick(X0)
    return plant, sim, arm, loop, supervisor, X0


def _run_until_stop(loop, supervisor, X0, limit=400):
    for k in range(1, limit + 1):
        loop.tick(X0)
        if supervisor.state != "running":
            return k
    return None


def test_emergency_is_detected_and_stops(rig):
    plant, sim, arm, loop, supervisor, X0 = _running(rig)
    sim.emergency("elbow")
    cycles = _run_until_stop(loop, supervisor, X0)
    assert cycles is not None and cycles <= 2
    assert {"emergency", "drive_fault"} <= set(supervisor.latched)
    assert arm.emergencies() == ["elbow: 0x2310"]


def test_killed_drive_is_detected_within_four_cycles(rig):
    plant, sim, arm, loop, supervisor, X0 = _running(rig)
    sim.kill("shoulder_roll")
    cycles = _run_until_stop(loop, supervisor, X0)
    assert cycles is not None and cycles <= 4  # feedback stale after 3 missed cycles
    assert "feedback_stale" in supervisor.latched


def test_host_stall_faults_the_drives_on_their_own(rig):
    plant, sim, arm, loop, supervisor, X0 = _running(rig)
    time.sleep(0.3)  # the host stalls: no SYNC for 300 ms (drive watchdog: 100 ms)
    assert all(d.status == co.SW_FAULT for d in sim.drives)
    # The drives' EMCY (SYNC timeout) is waiting for the host when it resumes.
    cycles = _run_until_stop(loop, supervisor, X0)
    assert cycles <= 2 and {"emergency", "drive_fault"} & set(supervisor.latched)
    assert all(code.endswith("0x8240") for code in arm.emergencies())


def test_no_unsafe_frame_is_ever_sent(rig):
    plant, sim, arm = rig
    spy = can.Bus(interface="virtual", channel=sim.channels["can0"])
    arm.enable()
    with pytest.raises(ValueError, match="finite"):
        arm.write(np.full(7, np.nan))
    with pytest.raises(ValueError, match="torque limits"):
        arm.write(np.full(7, 100.0))
    arm.write(plant.arm.gravity_torques(FIG4_Q))
    frames = []
    while (msg := spy.recv(timeout=0.05)) is not None:
        frames.append(msg)
    spy.shutdown()
    rpdos = [m for m in frames if m.arbitration_id & 0x780 == co.RPDO1_BASE]
    assert rpdos, "no torque frames seen"
    for m in rpdos:
        pm = co.unpack_pdo(co.DEFAULT_MAPPING["rpdo1"], bytes(m.data))[0x6071]
        i = next(k for k, j in enumerate(arm.joints) if j.node_id == m.arbitration_id & 0x7F)
        assert abs(pm * arm._torque_unit[i]) <= plant.arm.torque_limits[i] + 1e-9


def _faulty(arm, **kwargs):
    from telesar.hw.faults import FaultyBus

    arm.buses = {name: FaultyBus(bus, **kwargs) for name, bus in arm.buses.items()}
    return arm.buses


@pytest.mark.parametrize("loss", [0.05, 0.10, 0.20])
def test_random_frame_loss_never_leaves_stale_data_in_use(rig, loss):
    plant, sim, arm = rig
    arm.enable()
    buses = _faulty(arm, drop=loss, duplicate=0.02, truncate=0.02, delay=0.02, seed=7)
    loop, supervisor = _loop(plant, arm)
    X0 = plant.arm.tool_pose(FIG4_Q)
    for _ in range(400):
        loop.tick(X0)
        age = loop.last_reading.feedback_age
        # Data older than 3 cycles is never used: the supervisor has stopped by then.
        assert age <= 3 or supervisor.state != "running"
        assert np.all(np.abs(plant.data.ctrl) <= plant.arm.torque_limits)
    counts = sum((b.counts for b in buses.values()), start=__import__("collections").Counter())
    assert counts["dropped"] > 0 and counts["truncated"] > 0 and counts["duplicated"] > 0


@pytest.mark.parametrize(("blackout", "stops"), [(0.002, False), (0.05, True)])
def test_blackouts(rig, blackout, stops):
    plant, sim, arm = rig
    arm.enable()
    buses = _faulty(arm)
    loop, supervisor = _loop(plant, arm)
    X0 = plant.arm.tool_pose(FIG4_Q)
    for _ in range(20):
        loop.tick(X0)
    for bus in buses.values():
        bus.blackout(blackout)
    start = time.monotonic()
    ticks = 0
    while time.monotonic() - start < blackout + 0.02:
        loop.tick(X0)
        ticks += 1
    # A few ms of silence is ridden through on held data; a long one stops the arm.
    assert (supervisor.state != "running") == stops
    if stops:
        assert "feedback_stale" in supervisor.latched


def test_fig7_master_slave_through_can_matches_the_direct_run():
    from telesar.teleop.operator import scripted
    from telesar.teleop.session import run

    config = load_config(EXAMPLE, telesar.load_arm())
    motion = scripted("fig7")
    direct, _ = run(motion, "ideal", observer_gain=50.0, duration=3.0)
    hil, loop = run(motion, "ideal", observer_gain=50.0, duration=3.0, robot_config=config)
    a, b = direct.arrays(), hil.arrays()
    n = min(len(a["t"]), len(b["t"]))
    assert n >= 2990 and type(loop.plant).__name__ == "CanArm"
    # Quantisation of the CAN path (encoders, per-mille torque, F/T counts): 0.5 mm.
    assert np.abs(a["slave"][:n] - b["slave"][:n]).max() < 5e-4


def test_heartbeat_loss_is_reported(rig):
    plant, sim, arm = rig
    arm.enable()
    sim.kill("elbow")
    start = time.monotonic()
    faults = set()
    while time.monotonic() - start < 0.5 and "heartbeat_lost" not in faults:
        reading = arm.read()
        arm.write(plant.arm.gravity_torques(reading.q))
        faults = reading.faults
    elapsed = time.monotonic() - start
    # Three heartbeat periods (0.3 s) without the elbow's heartbeat.
    assert "heartbeat_lost" in faults and 0.2 < elapsed < 0.45
