"""Bilateral teleoperation (telesar.bilateral): the architectures' laws on their own, the
measures against synthetic data with a known answer, and the issue's targets in simulation
(realistic profile, no delay), beside the unilateral system on the same runs."""

from __future__ import annotations

import json

import numpy as np
import pytest

from telesar.bilateral.control import ARCHITECTURES, GAINS, Coupling, Packet, Side
from telesar.bilateral.metrics import transparency
from telesar.bilateral.scenarios import SCENARIOS, intention
from telesar.bilateral.session import BilateralLog
from telesar.models.master import controller_arm, master_spec
from telesar.wrist_sensor import wrist_sensor_from_mujoco


@pytest.fixture(scope="module")
def realistic(reproduce_out):
    """The realistic runs of ``telesar reproduce`` (bilateral_metrics.json), by (scenario,
    architecture): every architecture on every scenario, the wall at 10 kN/m."""
    runs = json.loads((reproduce_out / "bilateral_metrics.json").read_text())["runs"]
    assert {r["profile"] for r in runs} == {"realistic"}
    assert len(runs) == len(SCENARIOS) * len(ARCHITECTURES)
    return {(r["scenario"], r["architecture"]): r for r in runs}


@pytest.mark.slow
def test_the_wall_is_felt_through_the_virtual_tool(realistic):
    ours = realistic["wall", "impedance_bilateral"]
    assert ours["env_stiffness_n_per_m"] == 10e3
    assert ours["force_error_steady_rel"] <= 0.05
    assert ours["contact_losses"] == 0 and ours["stable"]
    assert ours["perceived_stiffness_n_per_m"] == pytest.approx(10e3, rel=0.10)
    assert 9.0 <= ours["peak_contact_force_n"] <= 12.0  # pressed to about 10 N
    # The paper's system on the same run: the operator feels nothing of the contact.
    paper = realistic["wall", "unilateral"]
    assert paper["force_error_steady_rel"] >= 0.9
    assert paper["peak_contact_force_n"] is not None


@pytest.mark.slow
def test_force_reflection_feels_the_controller_spring_in_series(realistic):
    """docs/bilateral.md: K_perceived = K_e Kd / (K_e + Kd) (291 N/m for the 10 kN/m wall)."""
    reflecting = realistic["wall", "force_reflecting"]
    series = 10e3 * GAINS["Kd"] / (10e3 + GAINS["Kd"])
    assert reflecting["perceived_stiffness_n_per_m"] == pytest.approx(series, rel=0.2)
    assert reflecting["position_error_max_m"] > 0.005  # the slave's spring stretches


@pytest.mark.slow
def test_the_soft_object_is_felt_with_its_own_stiffness(realistic):
    ours = realistic["soft", "impedance_bilateral"]
    assert ours["perceived_stiffness_n_per_m"] == pytest.approx(500.0, rel=0.10)
    assert ours["force_error_steady_rel"] <= 0.05


@pytest.mark.slow
def test_transparency_is_the_ideal_impedance(realistic):
    ours = realistic["chirp", "impedance_bilateral"]
    assert ours["transparency_db_max_dev"] <= 3.0  # 0.1-5 Hz against Z_e + Md s^2 + Bd s
    assert ours["transparency_db_max_dev_env_1hz"] <= 3.0  # 0.1-1 Hz against Z_e itself
    assert ours["stable"]


@pytest.mark.slow
def test_free_motion_tracks_as_the_unilateral_system(realistic):
    ours = realistic["free", "impedance_bilateral"]
    assert ours["position_error_max_m"] <= 0.0035
    assert 0.0 < ours["operator_effort_free_rms_n"] < 5.0


@pytest.mark.slow
@pytest.mark.parametrize("architecture", ARCHITECTURES)
def test_the_slave_swivel_follows_the_operators_elbow(realistic, architecture):
    """The elbow sensor resolves the slave's 7th DOF in every architecture: with the hand
    still and the elbow swinging 30 deg, the slave's swivel follows the operator's as in the
    unilateral elbow experiment (2.03 deg rms there, its bound 3 deg) and the tool stays with
    the handle; where the operator's elbow stays at 0, so does the slave's."""
    elbow = realistic["elbow", architecture]
    assert elbow["swivel_error_rms_deg"] <= 3.0 and elbow["stable"]
    assert elbow["position_error_max_m"] <= 0.002
    assert elbow["force_error_steady_rel"] is None and elbow["operator_effort_free_rms_n"] is None
    for scenario in ("free", "wall", "soft", "chirp"):
        assert realistic[scenario, architecture]["swivel_error_rms_deg"] <= 0.5


def test_the_transparency_estimate_recovers_a_known_impedance():
    """A synthetic chirp through F = K x + B v + M a: the estimator's |Z| within 0.2 dB."""
    K, B, M, dt = 500.0, 20.0, 1.2, 1e-3
    plan = intention("chirp", dt, 0.0, 0.0)
    x = plan.x - plan.x[0]
    v, a = np.gradient(x, dt), np.gradient(np.gradient(x, dt), dt)
    force = K * x + B * v + M * a
    zeros = np.zeros((len(x), 3))
    xm = zeros.copy()
    xm[:, 0] = x
    fh = zeros.copy()
    fh[:, 0] = force
    swivel = np.zeros(len(x))
    log = BilateralLog(plan.t, xm, xm, fh, zeros, xm, plan.phases, K, B, swivel, swivel, swivel)
    z = transparency(log)
    s = 2j * np.pi * z["f_hz"]
    truth = np.abs(K + B * s + M * s**2)
    np.testing.assert_allclose(20 * np.log10(z["Zt"] / truth), 0.0, atol=0.2)


def test_the_sides_refuse_bad_settings():
    model = controller_arm()
    sensor = wrist_sensor_from_mujoco(master_spec().compile())
    with pytest.raises(ValueError, match="unknown architecture"):
        Side(model, sensor, "pseudo_inverse", "master", "telepathy")
    with pytest.raises(ValueError, match="role"):
        Side(model, sensor, "pseudo_inverse", "operator", "unilateral")
    with pytest.raises(ValueError, match="force_scale"):
        Side(model, sensor, "pseudo_inverse", "master", "force_reflecting", force_scale=-1.0)
    with pytest.raises(ValueError, match="Kc must be finite and > 0"):
        Coupling(Kc=0.0)
    with pytest.raises(ValueError, match="unknown scenario"):
        intention("juggling", 1e-3)


def test_the_force_reflecting_master_renders_the_slaves_wrench():
    """tau = G(q) + friction compensation (0 at rest) + J^T F_e: the handle pushed by F_e."""
    model = controller_arm()
    sensor = wrist_sensor_from_mujoco(master_spec().compile())
    side = Side(model, sensor, "pseudo_inverse", "master", "force_reflecting")
    q = master_spec().compile().key("fig4").qpos.copy()
    F_e = np.array([-8.0, 1.0, 2.0, 0.1, 0.0, -0.2])
    other = Packet(model.tool_pose(q), np.zeros(6), F_e)
    tau = side.torque(q, np.zeros(6), np.zeros(6), other)
    expected = model.gravity_torques(q) + model.jacobian(q).T @ F_e
    np.testing.assert_allclose(tau, np.clip(expected, -model.torque_limits, model.torque_limits))


@pytest.mark.slow
def test_every_run_rests_and_only_the_unilateral_system_is_active(realistic):
    """Stability by its own criterion (telesar.bilateral.stability: no divergence, no growing
    or sustained oscillation where the operator holds still) in every run; passivity reported:
    the unilateral slave puts energy into the soft object that the operator never did (the
    operator feels nothing), the virtual tool generates none beyond numerical noise."""
    assert all(r["stable"] for r in realistic.values())
    soft = {a: realistic["soft", a]["energy_generated_j"] for a in ARCHITECTURES}
    assert soft["unilateral"] > 1e-3  # [J]
    assert soft["impedance_bilateral"] < 1e-4 and soft["force_reflecting"] < 1e-4


def test_runs_a_supervisor_stopped_are_said_in_one_warning(tmp_path):
    """A following slave too stiff for its wall: every run stops (as the arm would), and the
    experiment says so once, naming each run and what stopped it; the rows say it too."""
    from telesar.analysis import SupervisorStopWarning
    from telesar.experiments.bilateral import run_experiment

    with pytest.warns(SupervisorStopWarning, match=r"1 of 1 bilateral runs were stopped .*"
                      r"wall force_reflecting ideal: .*slave: force_transient"):  # fmt: skip
        rows = run_experiment(tmp_path, ["ideal"], ("force_reflecting",), ("wall",),
                              slave_stiffness=1e9, engine="cpp")  # fmt: skip
    assert rows[0]["stopped_by"] and rows[0]["stable"] is False
