"""DamiaoArm (the Python host's Damiao backend) against simulated OpenArm motors, lockstep."""

from __future__ import annotations

import contextlib

import numpy as np
import pytest

from telesar import _core
from telesar.control import GravityCompensation
from telesar.hw import damiao as dm
from telesar.hw.config import ROBOT_TOML, load_config
from telesar.hw.damiao_checks import ZERO_MARGIN, MotorError
from telesar.hw.rig import simulated_damiao
from telesar.models.robots import robot
from telesar.sim.loop import ClosedLoop
from telesar.sim.robot import robot_plant

CONFIG = ROBOT_TOML.parent / "openarm.toml"


def openarm(q: np.ndarray | None = None):
    """The MuJoCo OpenArm (left) at Fig. 4, or at q (dof,) [rad] (its published position
    servos run as torque motors: the plant warns)."""
    with pytest.warns(UserWarning, match="position servo"):
        plant = robot_plant(robot("openarm-left"))
    if q is not None:
        plant.reset(q)
    return plant


@pytest.fixture(scope="module")
def config():
    return load_config(CONFIG, openarm().arm)


@pytest.fixture(scope="module")
def plant():
    return openarm()


@pytest.fixture
def rig(config, plant):
    """rig(q=None, **motors): (DamiaoArm, DamiaoRig, plant), lockstep, not enabled, the plant
    at rest at q (default: Fig. 4)."""

    @contextlib.contextmanager
    def make(q=None, **motors):
        plant.reset(robot("openarm-left").q0(plant) if q is None else q)
        with simulated_damiao(config, plant, **motors) as (arm, r):
            yield arm, r, plant

    return make


def recorded(r) -> list[tuple[str, int, bytes]]:
    """Every frame the motors receive, in order (the host's side of the set-up)."""
    frames, receive = [], r.network.receive

    def record(bus, can_id, data):
        frames.append((bus, can_id, bytes(data)))
        return receive(bus, can_id, data)

    r.network.receive = record
    return frames


def test_set_up_configures_factory_registers_and_enables_with_the_holding_torque(rig, config):
    # Joint 2's motor left in position-velocity mode: the host must set MIT.
    with rig(saved={"openarm_left_joint2": {dm.CTRL_MODE: dm.MODE_POS_VEL}}) as (
        arm, r, plant):  # fmt: skip
        # A motor speaks only when spoken to: nothing to read before the first frame.
        assert arm.read().feedback_age == 1 and np.all(arm.status == -1)
        frames = recorded(r)
        arm.enable()
        for m, j in zip(r.network.motors, config.joints, strict=True):
            assert m.enabled and m.registers[dm.CTRL_MODE] == dm.MODE_MIT
            assert m.registers[dm.TIMEOUT] == 200  # 10 ms in 50 us ticks
            assert (m.registers[dm.ESC_ID], m.registers[dm.MST_ID]) == (j.can_id, j.master_id)
        # Motor 1's frames in order: four reads, two writes, clear error, enable, a command.
        mine = [(cid, d) for _, cid, d in frames if cid == 0x01 or d[:2] == b"\x01\x00"]
        assert [d for _, d in mine[:6]] == [
            dm.read_register(1, dm.PMAX), dm.read_register(1, dm.VMAX),
            dm.read_register(1, dm.TMAX), dm.read_register(1, dm.CTRL_MODE),
            dm.write_register(1, dm.CTRL_MODE, dm.MODE_MIT), dm.write_register(1, dm.TIMEOUT, 200),
        ]  # fmt: skip
        assert [dm.special_command(d) for _, d in mine[6:8]] == ["clear_error", "enable"]
        # The first command is already the holding torque: gravity at the Fig. 4 posture.
        hold = plant.arm.gravity_torques(arm.q) - arm.damping * arm.qd  # damping: stop_damping
        assert np.abs(arm.sent - hold).max() <= dm.torque_step(dm.limits_for("DM-J8009-2EC")) / 2
        assert abs(hold[3]) > 1.0 and r.time == pytest.approx(plant.dt)  # one period passed
        reading = arm.read()
        assert reading.feedback_age == 0 and not reading.faults and arm.missed.sum() == 0
        assert reading.q[3] == pytest.approx(np.pi / 2, abs=1e-3)


def test_a_motor_of_another_model_is_refused_before_anything_is_enabled(rig, config):
    with rig(mounted={"openarm_left_joint3": "DM-J4310-2EC"}) as (arm, r, _):
        with pytest.raises(MotorError) as error:
            arm.enable()
        assert str(error.value).startswith(
            "openarm_left_joint3: the motor at CAN id 0x03 reads PMAX 12.5 rad, VMAX 30 rad/s, "
            "TMAX 10 N m: DM-J4310-2EC's ranges, not the DM-J4340-2EC's the configuration names"
        )
        assert not any(m.enabled for m in r.network.motors)


@pytest.mark.parametrize(
    ("motors", "q1", "reads"),
    [
        ({"zero_error": {"openarm_left_joint4": -1.0}}, 0.0, "openarm_left_joint4: reads 2.571"),
        # Joint 1 powered up more than half a turn from its zero: the motor reads 2 pi off.
        ({}, -3.3, "openarm_left_joint1: reads 2.983"),
    ],
)
def test_a_stale_zero_or_a_lost_turn_is_refused_naming_the_joint(rig, motors, q1, reads):
    plant_q = np.array([q1, 0.0, 0.0, np.pi / 2, 0.0, 0.0, 0.0])
    with rig(plant_q, **motors) as (arm, r, _):
        with pytest.raises(MotorError) as error:
            arm.enable()
        message = str(error.value)
        assert message.startswith(reads) and "outside its limits" in message
        assert "Re-zero: move the arm to OpenArm's zero position" in message
        assert not any(m.enabled for m in r.network.motors)


def test_a_reading_just_beyond_a_limit_passes_within_the_margin(rig, config):
    # Joint 6's stop at -0.7854 rad: resting a little past it is no stale zero.
    q = np.array([0.0, 0.0, 0.0, np.pi / 2, 0.0, -0.7854 - ZERO_MARGIN / 2, 0.0])
    with rig(q) as (arm, r, _):
        arm.enable()
        assert all(m.enabled for m in r.network.motors)


@pytest.mark.parametrize(
    ("saved", "why"),
    [
        ({dm.CAN_BR: 4}, "CAN_BR (register 35) 9"),  # factory 1 Mbit/s classical, FD bus
        ({dm.MST_ID: 0}, "expected on master id 0x013"),  # the factory master id
    ],
)
def test_a_silent_motor_is_named_with_what_to_check(rig, saved, why):
    with rig(saved={"openarm_left_joint3": saved}) as (arm, r, _):
        with pytest.raises(MotorError) as error:
            arm.enable()
        assert str(error.value).startswith(
            "openarm_left_joint3: no answer to register 21 from the motor at CAN id 0x03"
        )
        assert why in str(error.value)


def test_torques_go_out_on_the_nearest_grid_point_and_bad_ones_not_at_all(rig, config):
    rng = np.random.default_rng(7)
    with rig() as (arm, r, plant):
        arm.enable()
        limits = plant.arm.torque_limits
        for _ in range(20):
            tau = rng.uniform(-limits, limits)
            arm.read()
            arm.write(tau)
            decoded = np.array([m.command.tau for m in r.network.motors])  # what the motors use
            steps = np.array([dm.torque_step(j.limits) for j in config.joints])
            assert np.all(np.abs(decoded - tau) <= steps / 2 + 1e-12)
            assert np.array_equal(arm.sent, decoded)  # direction +1 on every OpenArm joint
            assert all(m.command.kp == 0 and m.command.kd == 0 for m in r.network.motors)
        sent, cycle = arm.sent.copy(), arm.cycle
        for bad in (np.full(7, np.nan), limits * 1.01, np.zeros(6)):
            with pytest.raises(ValueError):
                arm.write(bad)
        assert np.array_equal(arm.sent, sent) and arm.cycle == cycle
        assert np.array_equal([m.command.tau for m in r.network.motors], decoded)


def test_the_motors_watchdog_zeroes_torque_when_the_host_falls_silent(rig, config):
    with rig() as (arm, r, _):
        arm.enable()
        for _ in range(5):
            arm.read()
            arm.write(arm.sent)
        last = r.time - r.network.dt  # the last commands reached the motors then
        fired = None
        for _ in range(30):  # the host stalls, 1 ms at a time
            r.advance(r.network.dt)
            if fired is None and r.network.motors[0].state == dm.COMMUNICATION_LOST:
                fired = r.network.motors[0].now - last
        assert fired == pytest.approx(0.011)  # TIMEOUT 10 ms, seen on the 1 ms step after it
        assert all(m.state == dm.COMMUNICATION_LOST and m.torque == 0 for m in r.network.motors)
        # The host's next cycle sees the motors' own report.
        arm.write(arm.sent)
        reading = arm.read()
        assert reading.faults == {"drive_fault"}
        assert (
            "drive_fault",
            "openarm_left_joint1: communication lost (state 0xd)",
        ) in arm.faults()
        # enable() clears the fault and takes them up again.
        arm.enable()
        assert all(m.enabled for m in r.network.motors) and not arm.read().faults


def test_a_lost_answer_ages_the_reading_and_is_counted(rig, config):
    with rig() as (arm, r, _):
        arm.enable()
        arm.read()
        r.lose("openarm_left_joint5")
        arm.write(arm.sent)
        reading = arm.read()
        assert reading.feedback_age == 1 and arm.missed.tolist() == [0, 0, 0, 0, 1, 0, 0]
        arm.write(arm.sent)
        assert arm.read().feedback_age == 0
        r.kill("openarm_left_joint7")  # silent from now on
        for k in range(1, 4):
            arm.write(arm.sent)
            assert arm.read().feedback_age == k
        assert arm.missed.tolist() == [0, 0, 0, 0, 1, 0, 3]


def test_a_stop_holds_the_brakeless_arm_until_the_host_ends(rig, config):
    with rig() as (arm, r, plant):
        model = plant.arm
        supervisor = _core.SafetySupervisor(model, arm.dt, config.safety_limits(model))
        arm.enable()
        reading = arm.read()
        supervisor.set_reference(model.gravity_torques(reading.q))
        loop = ClosedLoop(arm, GravityCompensation(model, 0.5, arm.wrist_sensor), supervisor)
        p0 = plant.tool_position().copy()
        drift = 0.0
        for k in range(1500):
            loop.tick(np.eye(4), external=("stop_requested",) if k >= 100 else ())
            drift = max(drift, float(np.linalg.norm(plant.tool_position() - p0)))
        assert supervisor.state == "disabled" and arm.holding and not arm.enabled
        assert all(m.enabled for m in r.network.motors)  # holding, not dropped
        assert drift < 0.005  # [m] over 1.5 s, 1.4 s of it stopped
        arm.close()
        assert all(m.state == dm.DISABLED for m in r.network.motors)  # the arm drops now


def test_wallclock_motors_answer_on_the_wall_clock(config, plant):
    # The set-up only: it waits for each answer, whatever the machine's load (no watchdog runs
    # while the motors are disabled).
    plant.reset(robot("openarm-left").q0(plant))
    with simulated_damiao(config, plant, "wallclock") as (arm, r):
        arm.set_up()
        assert np.all(arm.status == dm.DISABLED) and arm.q[3] == pytest.approx(np.pi / 2, abs=1e-3)
        assert r.network.motors[0].registers[dm.TIMEOUT] == 200


def test_the_python_and_cpp_hosts_send_the_motors_the_same_frames(rig, config):
    """The same tick (ControlTick) and MIT codec (telesar/protocol/damiao.hpp) in both hosts:
    on the same lockstep rig, gravity compensation under a push, every motor receives the
    same commands byte for byte, tick after tick."""
    from telesar.hw.cpp_host import CppHost

    ticks, push = 300, np.array([0.0, 0.0, -10.0])  # [N] on the hand from tick 100

    def run(host: str) -> list:
        with rig() as (arm, r, plant):
            arm.enable()
            arm.read()
            controller = GravityCompensation(plant.arm, 0.5, arm.wrist_sensor)
            frames = recorded(r)
            start = len(frames)
            if host == "cpp":
                cpp = CppHost(arm, r.host_fds, "gravity", damping=0.5)
                cpp.set_reference(plant.arm.gravity_torques(arm.read().q))
                for k in range(ticks):
                    if k == 100:
                        plant.push(push)
                    cpp.tick()
                    r.serve()
            else:
                supervisor = _core.SafetySupervisor(
                    plant.arm, plant.dt, config.safety_limits(plant.arm)
                )
                supervisor.set_reference(plant.arm.gravity_torques(arm.read().q))
                loop = ClosedLoop(arm, controller, supervisor)
                for k in range(ticks):
                    if k == 100:
                        plant.push(push)
                    loop.tick()
            return frames[start:]

    cpp, python = run("cpp"), run("python")
    commands = [f for f in cpp if f[1] < 0x10]
    assert len(commands) >= 7 * ticks and len({f[2] for f in commands}) > 50  # the torques vary
    assert cpp == python
