"""The MuJoCo plant, its physics profiles, the pushing hand and the closed loop (telesar.sim)."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

import telesar
from telesar.sim import (
    ClosedLoop,
    MujocoArm,
    PushingHand,
    apply_profile,
    get_profile,
    load_profiles,
)

FIG4_Q = telesar.keyframe("fig4")


def test_profiles_file_and_values():
    profiles = load_profiles()
    assert set(profiles) == {"ideal", "realistic"}
    ideal, real = profiles["ideal"], profiles["realistic"]
    assert not ideal.friction and not ideal.damping and ideal.mass_perturbation == 0
    assert real.friction and real.damping and real.mass_perturbation == 0.10
    assert real.com_perturbation == 0.005 and real.delay_ticks == 1


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[p]\nfriction = true\n", "missing keys"),
        ("[p]\nbogus = 1\n", "unknown keys"),
        ("[p\n", "cannot read profiles"),
    ],
)
def test_broken_profiles_rejected(tmp_path, text, message):
    path = tmp_path / "profiles.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        load_profiles(path)


def test_bad_profile_values_rejected(tmp_path):
    good = (telesar.sim.profiles.PROFILES_TOML).read_text()
    for old, new, message in [
        ("delay_ticks = 0", "delay_ticks = -1", "delay_ticks must be finite"),
        ("friction = false", "friction = 1", "friction must be a bool"),
        ("physics_timestep = 0.0005 ", "physics_timestep = 0.0 ", "physics_timestep must be > 0"),
    ]:
        path = tmp_path / "p.toml"
        path.write_text(good.replace(old, new, 1))
        with pytest.raises(ValueError, match=f"profile 'ideal': {message}"):
            load_profiles(path)
    with pytest.raises(ValueError, match="unknown profile 'lunar'"):
        get_profile("lunar")


def test_realistic_plant_is_perturbed_within_bounds():
    nominal = mujoco.MjModel.from_xml_path(str(telesar.ARM_XML))
    plant = mujoco.MjModel.from_xml_path(str(telesar.ARM_XML))
    apply_profile(plant, get_profile("realistic"))
    moving = nominal.body_weldid != 0
    ratio = plant.body_mass[moving] / nominal.body_mass[moving]
    assert np.all(np.abs(ratio - 1) <= 0.10) and np.abs(ratio - 1).max() > 0.03
    shift = np.abs(plant.body_ipos - nominal.body_ipos)[moving]
    assert shift.max() <= 0.005 and shift.max() > 0.002
    np.testing.assert_array_equal(plant.dof_frictionloss, nominal.dof_frictionloss)
    ideal = mujoco.MjModel.from_xml_path(str(telesar.ARM_XML))
    apply_profile(ideal, get_profile("ideal"))
    assert not ideal.dof_frictionloss.any() and not ideal.dof_damping.any()
    np.testing.assert_array_equal(ideal.body_mass, nominal.body_mass)


def test_sensor_models():
    real = MujocoArm("realistic")
    real.reset(FIG4_Q + 0.01)
    first = real.read()
    quantum = 2 * np.pi / real.profile.encoder_counts_per_rev
    np.testing.assert_allclose(first.q / quantum, np.round(first.q / quantum), atol=1e-6)
    assert 0 < np.abs(first.q - real.data.qpos).max() <= quantum / 2 + 1e-15
    real.step(np.zeros(7))
    second = real.read()  # one tick late: still the first reading
    assert second.t == first.t == 0.0
    assert real.read().t == pytest.approx(real.dt)
    # F/T noise: the std of many readings of a still arm.
    real.reset(FIG4_Q)
    wrenches = np.array([real.read().wrench_S for _ in range(400)])
    np.testing.assert_allclose(wrenches[:, :3].std(axis=0), 0.05, rtol=0.25)
    ideal = MujocoArm("ideal")
    ideal.reset(FIG4_Q + 0.01, np.full(7, 0.1))
    reading = ideal.read()
    np.testing.assert_array_equal(reading.q, ideal.data.qpos)
    np.testing.assert_array_equal(reading.qd, ideal.data.qvel)


def test_unsafe_torques_are_never_applied():
    plant = MujocoArm("ideal")
    plant.reset(FIG4_Q)
    plant.step(np.ones(7))
    before = plant.data.ctrl.copy()
    for tau, message in [
        (np.full(7, np.nan), "finite"),
        (np.full(7, 100.0), "torque limits"),
        (np.zeros(6), "shape"),
    ]:
        with pytest.raises(ValueError, match=message):
            plant.step(tau)
        np.testing.assert_array_equal(plant.data.ctrl, before)
    with pytest.raises(ValueError, match="whole number of physics steps"):
        MujocoArm("ideal", control_rate=3000.0)


def test_pushing_hand_phases():
    p_rest = np.zeros(3)
    hand = PushingHand([2.0, 0, 0], p_rest, distance=0.03, speed=0.05, hold=0.5)
    np.testing.assert_array_equal(hand.p_rest, p_rest)
    assert hand.force(0.0, p_rest, np.zeros(3))[0] == 0.0  # the spring starts slack
    f = hand.force(0.1, p_rest, np.zeros(3))
    np.testing.assert_allclose(f, [PushingHand.STIFFNESS * 0.005, 0, 0])
    assert np.all(
        hand.force(0.2, np.array([0.02, 0, 0]), np.array([1.0, 0, 0])) == 0
    )  # never pulls
    hand.force(0.3, np.array([0.031, 0, 0]), np.zeros(3))
    assert hand.phase == "holding"
    hand.force(0.81, np.array([0.031, 0, 0]), np.zeros(3))
    assert hand.phase == "released" and hand.release_time == 0.81
    assert not hand.force(0.9, np.zeros(3), np.zeros(3)).any()
    with pytest.raises(ValueError, match="axis"):
        PushingHand([0, 0, 0], p_rest)
    with pytest.raises(ValueError, match="p_rest must be finite"):
        PushingHand([1.0, 0, 0], [np.nan, 0, 0])


@pytest.mark.parametrize("profile", ["ideal", "realistic"])
def test_estimated_force_tracks_the_push(profile):
    # The controller's F_ext from the wrist sensor against the force the hand applies.
    plant = MujocoArm(profile)
    controller = telesar.ImpedanceController(plant.arm)
    loop = ClosedLoop(plant, controller)
    plant.reset(FIG4_Q)
    X0 = plant.arm.tool_pose(FIG4_Q)
    hand = PushingHand([0, 1.0, 0], X0[:3, 3])
    errors = []
    while hand.phase != "released":
        plant.push(hand.force(plant.time, plant.tool_position(), plant.tool_velocity()))
        step = loop.tick(X0)
        if hand.phase == "holding":
            errors.append(np.abs(step.F_ext_WT - plant.applied_wrench()).max())
    bound = {"ideal": 0.1, "realistic": 1.0}[profile]  # [N]: hand mass error 10 % of 4.4 N
    assert np.max(errors) < bound
    assert loop.real_time_factor > 1.0 and loop.ticks == round(plant.time / plant.dt)


def test_the_arm_is_held_from_its_first_reading():
    """Reset holds the arm as its brakes would: the first tick reads no wrench at rest (it read
    the hand's 4.4 N, uncompensated, while a zero torque let the arm fall), and a plant given
    no torque yet stays where it was put."""
    plant = MujocoArm("ideal")
    loop = ClosedLoop(plant, telesar.ImpedanceController(plant.arm))
    plant.reset(FIG4_Q)
    X0 = plant.arm.tool_pose(FIG4_Q)
    first = [loop.tick(X0).F_ext_WT for _ in range(3)]
    np.testing.assert_allclose(first, 0.0, atol=1e-6)  # [N, N m]
    np.testing.assert_allclose(plant.data.qacc, 0.0, atol=1e-3)  # [rad/s^2] at rest, held
    held = MujocoArm("ideal")
    held.reset(FIG4_Q)
    for _ in range(3):
        mujoco.mj_step(held.model, held.data)  # the reset's holding torque alone
    np.testing.assert_allclose(held.data.qpos, FIG4_Q, atol=1e-9)


def test_plant_alone_matches_the_nominal_model_when_ideal():
    # Ideal plant, computed torques for a chosen qdd: MuJoCo produces that qdd.
    plant = MujocoArm(dataclasses.replace(get_profile("ideal"), physics_timestep=0.001))
    plant.reset(FIG4_Q, np.full(7, 0.2))
    qdd = np.linspace(-1, 1, 7)
    tau = plant.arm.inverse_dynamics(FIG4_Q, np.full(7, 0.2), qdd)
    plant.data.ctrl[:] = tau
    mujoco.mj_forward(plant.model, plant.data)
    np.testing.assert_allclose(plant.data.qacc, qdd, atol=1e-9)


def test_hand_holds_while_shoulder_yaw_moves():
    # Closed loop, ideal plant: yaw target swept 0 -> 0.4 rad; the hand must stay at its target.
    plant = MujocoArm("ideal")
    controller = telesar.ImpedanceController(plant.arm, "shoulder_yaw_pd")
    loop = ClosedLoop(plant, controller)
    plant.reset(FIG4_Q)
    X0 = plant.arm.tool_pose(FIG4_Q)
    drift = 0.0
    while plant.time < 1.5:
        s = min(plant.time / 1.0, 1.0)
        yaw = 0.4 * (10 * s**3 - 15 * s**4 + 6 * s**5)  # minimum-jerk sweep [rad]
        loop.tick(X0, q_joint0=yaw)
        drift = max(drift, np.linalg.norm(plant.tool_position() - X0[:3, 3]))
    assert abs(plant.data.qpos[2] - 0.4) < 0.01
    assert drift < 1e-3


def _supervised(profile="ideal"):
    plant = MujocoArm(profile)
    controller = telesar.ImpedanceController(plant.arm)
    supervisor = telesar.SafetySupervisor(plant.arm, plant.dt)
    plant.reset(FIG4_Q)
    return plant, ClosedLoop(plant, controller, supervisor), supervisor


def test_supervised_loop_disables_on_a_corrupt_reading():
    plant, loop, supervisor = _supervised()
    X0 = plant.arm.tool_pose(FIG4_Q)
    read = plant.read
    for k in range(300):
        if k == 100:  # one encoder frame arrives corrupt
            reading = read()
            plant.read = lambda r=reading: dataclasses.replace(r, q=np.full(7, np.nan))
        elif k == 101:
            plant.read = read
        loop.tick(X0)
        assert np.all(np.isfinite(plant.data.ctrl))
        assert np.all(np.abs(plant.data.ctrl) <= plant.arm.torque_limits)
    assert supervisor.state == "disabled" and "non_finite_input" in supervisor.latched
    assert not plant.data.ctrl.any()


def test_supervised_loop_stops_on_an_overload_push():
    plant, loop, supervisor = _supervised()
    X0 = plant.arm.tool_pose(FIG4_Q)
    for _ in range(50):
        loop.tick(X0)
    assert supervisor.state == "running"
    plant.push(np.array([0.0, 0.0, -320.0]))  # [N] well past ISO/TS 15066's 280 N transient
    ticks = 0
    while supervisor.state == "running":
        loop.tick(X0)
        ticks += 1
    # A free arm yields to such a push: the hand's own acceleration hides part of the force
    # from the compensated F/T estimate, and the velocity limit trips first.
    assert ticks <= 2 and {"force_transient", "velocity_limit"} & set(supervisor.latched)
    plant.push(np.zeros(3))
    for _ in range(600):
        loop.tick(X0)
        assert np.all(np.abs(plant.data.ctrl) <= plant.arm.torque_limits)
    assert supervisor.state == "disabled"


def test_arm_interface_of_the_simulated_arm():
    plant = MujocoArm("ideal")
    plant.reset(FIG4_Q)
    g = plant.arm.gravity_torques(FIG4_Q)
    plant.write(g)
    reading = plant.read()
    np.testing.assert_allclose(reading.tau, g)  # measured joint torque
    assert reading.faults == frozenset() and reading.t == pytest.approx(plant.dt)
    plant.brake()  # drives off, brakes grip: the arm is held, not dropped
    p_held = plant.tool_position()
    for _ in range(500):
        plant.write(g)  # ignored while braked
    assert not plant.data.ctrl.any() and plant.read().tau is not None
    assert plant.brakes.all() and np.linalg.norm(plant.tool_position() - p_held) < 1e-4
    plant.enable()
    assert not plant.brakes.any()
    plant.write(np.zeros(7))  # released with zero torque: it starts to fall
    assert abs(plant.data.qvel).max() > 1e-3
    plant.write(g)
    np.testing.assert_allclose(plant.data.ctrl, g)
    with pytest.raises(ValueError, match=r"engaged must have shape \(7,\)"):
        plant.set_brakes(np.ones(3, dtype=bool))


@pytest.mark.parametrize(
    ("tau", "error", "message"),
    [
        (np.zeros(7, complex), TypeError, "tau must be an array of real numbers .* complex128"),
        (np.array(["0.5"] * 7), TypeError, "tau must be an array of real numbers .* <U3"),
        (np.array([np.datetime64("2026-01-01")] * 7), TypeError, "got dtype datetime64"),
        (np.zeros(7, dtype=[("a", float)]), TypeError, "tau must be an array of real numbers"),
        (np.ma.masked_array(np.zeros(7), mask=[1, 0, 0, 0, 0, 0, 0]), ValueError, "masked"),
        (np.zeros(3), ValueError, r"tau must have shape \(7,\), got \(3,\)"),
        ([0.0] * 6 + [np.inf], ValueError, "tau must be finite, got inf at flat index 6"),
        (None, ValueError, "tau must be an array of floats, got None"),
    ],
)  # fmt: skip
def test_the_plant_takes_real_torques_only_and_sends_nothing_else(tau, error, message):
    plant = MujocoArm("ideal")
    with pytest.raises(error, match=message):
        plant.step(tau)
    assert plant.time == 0.0  # nothing applied, no time passed
    plant.step(np.ma.masked_array(np.zeros(7), mask=False))  # unmasked: its data
    plant.step([0] * 7)  # integers are real numbers
    assert plant.time == pytest.approx(2 * plant.dt)
