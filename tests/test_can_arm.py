"""CanArm against simulated standard CiA 402 drives (factory defaults), in lockstep."""

from __future__ import annotations

import collections
import contextlib
import dataclasses

import numpy as np
import pytest

import telesar
from telesar.hw import cia402 as co
from telesar.hw.can_arm import CanArm, DriveError
from telesar.hw.config import ROBOT_TOML, load_config
from telesar.hw.faults import FaultyBus
from telesar.hw.rig import simulated
from telesar.sim import ClosedLoop, MujocoArm

FIG4_Q = telesar.keyframe("fig4")


@contextlib.contextmanager
def _rig(config=None, **edit):
    plant = MujocoArm("ideal")
    plant.reset(FIG4_Q)
    config = config or load_config(ROBOT_TOML, plant.arm)
    with simulated(config, plant) as (arm, sim):
        for (joint, index, sub), value in edit.get("od", {}).items():
            od = sim.network.drive(joint).od
            if value is None:
                del od[(index, sub)]
            else:
                od[(index, sub)][0] = value
        yield plant, sim, arm


@pytest.fixture
def rig():
    with _rig() as r:
        yield r


def _loop(plant, arm):
    controller = telesar.ImpedanceController(plant.arm)
    supervisor = telesar.SafetySupervisor(plant.arm, plant.dt)
    return ClosedLoop(arm, controller, supervisor), supervisor


def _running(rig, ticks=20):
    plant, sim, arm = rig
    arm.enable()
    loop, supervisor = _loop(plant, arm)
    X0 = plant.arm.tool_pose(FIG4_Q)
    for _ in range(ticks):
        loop.tick(X0)
    return plant, sim, arm, loop, supervisor, X0


def _ticks_until_stop(loop, supervisor, X0, limit=600):
    for k in range(1, limit + 1):
        loop.tick(X0)
        if supervisor.state != "running":
            return k
    return None


def test_set_up_follows_cia_301_and_402(rig):
    plant, sim, arm = rig
    arm.enable()
    config = arm.config
    for d in sim.drives:
        n = d.node
        assert [d.value(0x1600, s) for s in range(d.value(0x1600) + 1)] == [
            2,
            0x60400010,
            0x60710010,
        ]
        assert [d.value(0x1A00, s) for s in range(3)] == [2, 0x60410010, 0x60770010]
        assert [d.value(0x1A01, s) for s in range(3)] == [2, 0x60640020, 0x606C0020]
        assert d.value(0x1400, 1) == 0x200 + n and d.value(0x1800, 1) & 0x7FF == 0x180 + n
        assert d.value(0x1800, 2) == d.value(0x1801, 2) == d.value(0x1400, 2) == 1
        for comm, mapping in [(0x1401, 0x1601), (0x1402, 0x1602), (0x1403, 0x1603)] + [
            (0x1802, 0x1A02),
            (0x1803, 0x1A03),
        ]:  # every PDO telesar does not use is invalid and empty
            assert d.value(comm, 1) & 1 << 31 and d.value(mapping, 0) == 0
        assert d.value(0x1400, 5) == round(config.rpdo_deadline * 1000)
        assert d.value(0x1016, 1) == config.host_node_id << 16 | 50
        assert d.value(0x6007) == 3 and d.value(0x605A) == 2 and d.value(0x1017) == 100
        assert d.value(0x6061) == co.CST_MODE
        assert d.statusword == 0x0233  # switched on, voltage enabled (bit 4), remote (bit 9)
    assert co.state(0x0233) == "SWITCHED ON" and co.state(0x0237) == "OPERATION ENABLED"
    reading = arm.read()
    assert reading.faults == frozenset() and reading.feedback_age == 0
    np.testing.assert_allclose(reading.q, plant.data.qpos, atol=5e-5)  # encoder resolution
    # The first write enables operation with its torque: no cycle of zero torque.
    arm.write(plant.arm.gravity_torques(reading.q))
    assert all(d.state == 0x27 for d in sim.drives) and not plant.brakes.any()


def test_bus_load_is_what_was_budgeted(rig):
    plant, sim, arm, loop, supervisor, X0 = _running(rig)
    sim.reset_bus_load()
    for _ in range(200):
        loop.tick(X0)
    for name, bus in arm.config.buses.items():
        measured = sim.bus_load(name, 0.2)
        assert 0.9 * bus.load < measured <= bus.load * 1.001, (name, measured, bus.load)


def test_factory_pdos_left_valid_flood_the_bus(rig):
    plant, sim, arm, loop, supervisor, X0 = _running(rig)
    for d in sim.drives:  # TPDO3 and TPDO4 as the factory set them: event-driven
        for k, obj in ((2, 0x60640020), (3, 0x606C0020)):
            d.od[(0x1800 + k, 1)][0] = 0x180 + 0x100 * k + d.node
            d.od[(0x1A00 + k, 0)][0], d.od[(0x1A00 + k, 1)][0] = 2, 0x60410010
            d.od[(0x1A00 + k, 2)][0] = obj
    X0 = X0.copy()
    X0[2, 3] += 0.05  # the arm moves: the positions and velocities change every cycle
    sim.reset_bus_load()
    for _ in range(100):
        loop.tick(X0)
    assert sim.bus_load("can0", 0.1) > arm.config.buses["can0"].max_load


def test_the_drives_refuse_what_cia_301_refuses(rig):
    plant, sim, arm = rig
    arm.enable()
    node, abort = arm.nodes[0], telesar.hw.drive_setup.SdoAbortedError

    def code(action):
        with pytest.raises(abort) as info:
            action()
        return info.value.code

    def write(index, sub, value):
        var = node.sdo[index][sub] if sub else node.sdo[index]
        return lambda: setattr(var, "raw", value)

    with arm.configuring():  # canopen's receive threads for plain SDO
        assert code(write(0x1600, 1, 0x60400010)) == 0x06090030  # mapping of a valid PDO
        node.sdo[0x1400][1].raw = 0x80000201  # destroyed, but its mapping still counts 2
        assert code(write(0x1600, 1, 0x60400010)) == 0x06090030  # entries need count 0 first
        node.sdo[0x1600][0].raw = 0
        assert code(write(0x1600, 1, 0x20000010)) == 0x06040041  # not mappable
        node.sdo[0x1600][0].raw = 2
        assert code(write(0x1800, 1, 0x00000182)) == 0x06090030  # valid PDO: COB-ID locked
        assert code(write(0x6041, 0, 1)) == 0x06010002  # read only
        assert code(lambda: node.sdo.upload(0x2000, 0)) == 0x06020000
        assert code(lambda: node.sdo.upload(0x1016, 7)) == 0x06090011
        assert code(lambda: node.sdo.download(0x6040, 0, b"\x01\x02\x03\x04")) == 0x06070010
        assert code(write(0x6060, 0, 5)) == 0x06090030  # a mode the drive does not support


@pytest.mark.parametrize(
    ("od", "message"),
    [
        (
            {("elbow", 0x6076, 0): 150},
            r"drive 'elbow'.*rated torque 0x6076 is 0.15 N m.*joints\[3\]",
        ),
        ({("elbow", 0x608F, 1): 1000}, r"0x608F is 1000 increments.*joints\[3\].encoder_counts"),
        ({("elbow", 0x60A9, 0): None}, r"no 0x60A9.*set joints\[3\].velocity_unit"),
        ({("elbow", 0x60A9, 0): 0x00010300}, r"0x60A9 .* 0x00010300 is not a unit telesar"),
        ({("elbow", 0x1000, 0): 0x00020191}, r"device type 0x1000 = 0x00020191 is not a CiA 402"),
        ({("elbow", 0x6502, 0): 0x000000FF}, r"0x6502 = 0x000000FF lack cyclic synchronous"),
        (
            {("elbow", 0x605A, 0): None},
            r"drive 'elbow' \(node 4 on can1\) refused to write "
            r"0x605A:00 = 2: Code 0x06020000, Object does not exist",
        ),
    ],
)
def test_set_up_refuses_with_the_object_named(od, message):
    with _rig(od=od) as (plant, sim, arm), pytest.raises(DriveError, match=message):
        arm.enable()


def test_a_drive_without_rpdo_deadline_monitoring_is_watched_by_its_heartbeat_consumer():
    with _rig(od={("elbow", 0x1400, 5): None}) as rig:
        plant, sim, arm, loop, supervisor, X0 = _running(rig, 100)
        assert arm.units[3].watchdogs == ("heartbeat_consumer",)
        assert arm.units[0].watchdogs == ("rpdo_deadline", "heartbeat_consumer")
        sim.advance(0.3)  # the host stalls
        assert co.state(sim.network.drive("elbow").statusword) == "SWITCH ON DISABLED"
        loop.tick(X0)
        assert "elbow: 0x8130" in arm.emergencies()  # its consumer saw the host go


def test_a_drive_with_no_watchdog_is_refused():
    od = {("elbow", 0x1400, 5): None, ("elbow", 0x1016, 1): None}
    with _rig(od=od) as (plant, sim, arm), pytest.raises(DriveError, match=r"has no watchdog"):
        arm.enable()


def test_a_refused_option_code_falls_back_to_one_that_brakes(rig):
    plant, sim, arm = rig
    d = sim.network.drive("wrist_roll")
    d.unsupported = {0x6007: {3}, 0x605A: {2}}  # a drive model without them: abort 0x06090030
    arm.enable()
    assert arm.units[4].abort_connection == 1 and d.value(0x6007) == 1
    assert arm.units[4].quick_stop == 1 and d.value(0x605A) == 1
    assert arm.units[0].abort_connection == 3 and arm.units[0].quick_stop == 2


def test_a_read_only_option_code_is_refused_with_the_abort_meaning(rig):
    plant, sim, arm = rig
    sim.network.drive("shoulder_pitch").od[(0x6007, 0)][2] = "ro"
    with pytest.raises(
        DriveError,
        match=r"refused to write 0x6007:00 = 1: Code 0x06010002, "
        r"Attempt to write a read only object \(after refusing 3\)",
    ):
        arm.enable()


def test_a_wrong_mode_display_is_refused(rig):
    plant, sim, arm = rig
    d = sim.network.drive("wrist_yaw")
    written = d.written
    d.written = lambda index, sub, value: None if index == 0x6060 else written(index, sub, value)
    with pytest.raises(DriveError, match=r"mode display 0x6061 shows 0 after setting 0x6060 = 10"):
        arm.enable()


def test_units_from_the_drive_are_converted():
    with _rig(od={("elbow", 0x60A9, 0): 0xFDB44700}) as (plant, sim, arm):  # 0.001 rpm
        arm.enable()
        plant.push(np.array([0.0, 0.0, -20.0]))
        for _ in range(100):
            r = arm.read()
            arm.write(plant.arm.gravity_torques(r.q))
        r = arm.read()
        qd = plant.data.qvel[:7]
        rpm = 2 * np.pi / 60 / 100  # [rad/s] one motor rpm at the joint
        assert abs(r.qd[3] - qd[3]) < 1e-3 * rpm and abs(qd[3]) > 0.05
        assert np.all(np.abs(r.qd - qd) <= rpm / 2 + 1e-12)  # factory rpm elsewhere


def test_velocity_unit_from_the_configuration(rig):
    plant, sim, arm = rig
    joints = list(arm.config.joints)
    joints[3] = dataclasses.replace(joints[3], velocity_unit="rpm")
    config = dataclasses.replace(arm.config, joints=joints)
    with _rig(config, od={("elbow", 0x60A9, 0): None}) as (_, _, arm2):
        arm2.enable()
        assert arm2.read().faults == frozenset()


def _with_eds(config, joint: int, path):
    joints = list(config.joints)
    joints[joint] = dataclasses.replace(joints[joint], eds=path)
    return dataclasses.replace(config, joints=joints)


def test_a_vendor_eds_is_used_and_checked_against_the_drive(tmp_path, rig):
    plant, sim, arm = rig
    good, bad = tmp_path / "vendor.eds", tmp_path / "other.eds"
    text = co.GENERIC_EDS.read_text()
    good.write_text(text.replace("ProductName=CiA 402 drive", "ProductName=vendor drive"))
    bad.write_text(text.replace("DefaultValue=0x00020192", "DefaultValue=0x00040192"))
    with _rig(_with_eds(arm.config, 0, good)) as (_, _, with_eds):
        with_eds.enable()
        assert with_eds.nodes[0].object_dictionary.device_information.product_name == "vendor drive"
    with (
        _rig(_with_eds(arm.config, 0, bad)) as (_, _, a),
        pytest.raises(
            DriveError, match=r"EDS other.eds describes device type 0x00040192.*0x00020192"
        ),
    ):
        a.enable()


def test_a_silent_drive_is_reported(rig):
    plant, sim, arm = rig
    sim.kill("wrist_pitch")
    with pytest.raises(DriveError, match=r"'wrist_pitch' \(node 6 on can2\) does not answer SDO"):
        arm.enable()


def test_an_emergency_stops_within_two_ticks(rig):
    plant, sim, arm, loop, supervisor, X0 = _running(rig)
    sim.emergency("elbow")
    assert _ticks_until_stop(loop, supervisor, X0) <= 1
    loop.tick(X0)  # the statusword of the next TPDO1
    assert {"emergency", "drive_fault"} <= set(supervisor.latched)
    assert "elbow: 0x2310" in arm.emergencies()


@pytest.mark.parametrize(
    ("inject", "fault", "least", "most"),
    [
        # The first tick still has the frames sent before the fault: stale after 1 + 3 + 1.
        (lambda sim: sim.kill("shoulder_roll"), "feedback_stale", 5, 5),
        (lambda sim: sim.kill_ft(), "ft_stale", 5, 5),
        (lambda sim: sim.reboot("wrist_yaw"), "node_state", 1, 1),  # its boot-up message
        (lambda sim: sim.nmt("wrist_yaw", 0x80), "feedback_stale", 5, 5),  # its PDOs stop
        (
            lambda sim: sim.network.drive("elbow").od[(0x1017, 0)].__setitem__(0, 0),
            "heartbeat_lost",
            200,
            300,
        ),
    ],
)
def test_detection_times(rig, inject, fault, least, most):
    plant, sim, arm, loop, supervisor, X0 = _running(rig)
    inject(sim)
    ticks = _ticks_until_stop(loop, supervisor, X0)
    assert ticks is not None and least <= ticks <= most and fault in supervisor.latched, ticks


def test_a_host_stall_makes_the_drives_stop_and_brake_on_their_own(rig):
    plant, sim, arm, loop, supervisor, X0 = _running(rig, 200)
    x = plant.tool_position()
    sim.advance(0.3)  # no RPDO, no heartbeat from the host for 300 ms
    assert all(co.state(d.statusword) == "SWITCH ON DISABLED" for d in sim.drives)
    assert plant.brakes.all() and np.linalg.norm(plant.tool_position() - x) < 5e-3
    assert _ticks_until_stop(loop, supervisor, X0) <= 1
    codes = {e.split(": ")[1] for e in arm.emergencies()}
    assert {"0x8250", "0x8130"} <= codes  # RPDO deadline, host heartbeat lost


def test_restart_after_a_fault_and_after_a_previous_run(rig):
    plant, sim, arm, loop, supervisor, X0 = _running(rig)
    sim.emergency("elbow")
    _ticks_until_stop(loop, supervisor, X0)
    for _ in range(600):
        loop.tick(X0)
    assert supervisor.state == "disabled" and plant.brakes.all()
    assert loop.restart()  # fault reset edge, EMCY reset code, the state machine again
    assert "elbow: 0x0000" in arm.emergencies()
    for _ in range(20):
        loop.tick(X0)
    assert supervisor.state == "running" and loop.last_reading.faults == frozenset()
    # A new host on drives left in operation enabled.
    second = CanArm(
        arm.config,
        plant.arm,
        plant.wrist_sensor,
        buses=sim.buses,
        clock=lambda: sim.time,
        feedback_timeout=0.0,
    )
    second.enable()
    r = second.read()
    second.write(plant.arm.gravity_torques(r.q))
    assert second.read().faults == frozenset()


def test_no_unsafe_frame_is_ever_sent(rig):
    plant, sim, arm = rig
    frames = []
    deliver = sim.deliver
    sim.deliver = lambda bus, cid, data: (frames.append((cid, data)), deliver(bus, cid, data))
    arm.enable()
    with pytest.raises(ValueError, match="finite"):
        arm.write(np.full(7, np.nan))
    with pytest.raises(ValueError, match="torque limits"):
        arm.write(np.full(7, 100.0))
    arm.write(plant.arm.gravity_torques(FIG4_Q))
    arm.brake()
    with pytest.raises(RuntimeError, match="enable"):
        arm.write(plant.arm.gravity_torques(FIG4_Q))
    rpdos = [(cid, co.RPDO1.unpack(d)) for cid, d in frames if cid & 0x780 == co.RPDO1_BASE]
    assert rpdos and rpdos[-1][1][0] == co.CW_DISABLE_OPERATION
    for cid, (cw, pm) in rpdos:
        i = next(k for k, j in enumerate(arm.joints) if j.node_id == cid & 0x7F)
        assert abs(pm * arm.units[i].nm_per_mille) <= plant.arm.torque_limits[i] + 1e-9
        assert cw in (co.CW_SWITCH_ON, co.CW_ENABLE_OPERATION)


@pytest.mark.parametrize("loss", [0.05, 0.10, 0.20])
def test_random_frame_loss_never_leaves_stale_data_in_use(rig, loss):
    plant, sim, arm = rig
    arm.enable()
    arm.buses = {
        name: FaultyBus(
            b, drop=loss, duplicate=0.02, truncate=0.02, delay=0.02, seed=7, clock=lambda: sim.time
        )
        for name, b in arm.buses.items()
    }
    loop, supervisor = _loop(plant, arm)
    X0 = plant.arm.tool_pose(FIG4_Q)
    for _ in range(400):
        loop.tick(X0)
        assert loop.last_reading.feedback_age <= 3 or supervisor.state != "running"
    counts = sum((b.counts for b in arm.buses.values()), start=collections.Counter())
    assert counts["dropped"] > 0 and counts["truncated"] > 0 and counts["duplicated"] > 0
    if loss >= 0.2:  # a drive's two TPDOs miss four cycles in a row within 400 cycles
        assert {"feedback_stale", "ft_stale"} & set(supervisor.latched)


@pytest.mark.parametrize(("blackout", "stops"), [(0.002, False), (0.05, True)])
def test_blackouts(rig, blackout, stops):
    plant, sim, arm, loop, supervisor, X0 = _running(rig)
    arm.buses = {n: FaultyBus(b, clock=lambda: sim.time) for n, b in arm.buses.items()}
    for bus in arm.buses.values():
        bus.blackout(blackout)
    for _ in range(int(blackout / plant.dt) + 20):
        loop.tick(X0)
    assert (supervisor.state != "running") == stops
    if stops:
        assert "feedback_stale" in supervisor.latched


@pytest.mark.slow
@pytest.mark.parametrize("host", ["python", "cpp"])
def test_fig5_push_through_can_matches_the_direct_run_and_repeats_bit_for_bit(host):
    # host: CanArm + ClosedLoop (python) or the C++ host (cpp), both on lockstep drives.
    from telesar.experiments.fig5 import run_case

    config = load_config(ROBOT_TOML, telesar.load_arm())
    direct = run_case("x", 7.5, "ideal")
    hil = run_case("x", 7.5, "ideal", robot_config=config, host=host)
    again = run_case("x", 7.5, "ideal", robot_config=config, host=host)
    assert hil.metrics["backend"] == "can"
    np.testing.assert_array_equal(hil.x_measured, again.x_measured)  # lockstep: identical
    n = min(len(direct.t), len(hil.t))
    # Encoder counts, per-mille torques, rpm velocities and F/T counts quantise the CAN path.
    assert np.abs(direct.x_measured[:n] - hil.x_measured[:n]).max() < 5e-4
    assert abs(direct.metrics["overshoot_measured"] - hil.metrics["overshoot_measured"]) < 0.01


@pytest.mark.slow
def test_fig7_master_slave_through_can_matches_the_direct_run():
    from telesar.teleop.operator import scripted
    from telesar.teleop.session import run

    config = load_config(ROBOT_TOML, telesar.load_arm())
    motion = scripted("fig7")
    direct, _ = run(motion, "ideal", observer_gain=50.0, duration=3.0)
    hil, loop = run(motion, "ideal", observer_gain=50.0, duration=3.0, robot_config=config)
    a, b = direct.arrays(), hil.arrays()
    n = min(len(a["t"]), len(b["t"]))
    assert n >= 2990 and type(loop.plant).__name__ == "CanArm"
    assert np.abs(a["slave"][:n] - b["slave"][:n]).max() < 5e-4


def test_wallclock_drives_run_in_their_own_thread():
    plant = MujocoArm("ideal")
    plant.reset(FIG4_Q)
    config = load_config(ROBOT_TOML, plant.arm)
    with simulated(config, plant, "wallclock") as (arm, sim):
        arm.enable()
        assert arm.read().feedback_age == 0 and sim.time > 0.0
