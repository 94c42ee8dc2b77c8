"""The paper's controller on OpenArm (telesar.models.openarm): one arm of the published model,
a wrist sensor added, run by MujocoArm and the C++ live loop; pushed, it follows eq. (2)."""

from __future__ import annotations

import numpy as np
import pytest

from telesar.control import DEFAULT_GAINS, ImpedanceController
from telesar.models.openarm import openarm_spec, redundant_joint
from telesar.sim import MujocoArm
from telesar.sim.live import LiveRun

FORCE = 10.0  # [N] at the tool point
KD = float(np.asarray(DEFAULT_GAINS["Kd"]).flat[0])  # [N/m] the controller's default


def _plant(side: str, lifter: float | None = None) -> MujocoArm:
    # OpenArm's published actuators are position servos: run as motors of their force range.
    with pytest.warns(UserWarning, match="position servo") as record:
        plant = MujocoArm("ideal", xml=openarm_spec(side, lifter))
    assert len(record) == 1  # the seven servos, said in one line
    key = plant.model.key("fig4").id
    plant.reset(plant.model.key_qpos[key])
    return plant


@pytest.mark.parametrize(("side", "axis"), [("left", 0), ("right", 1)])
def test_a_pushed_openarm_follows_the_target_impedance(side, axis):
    plant = _plant(side)
    assert plant.model.nq == plant.model.nv == plant.model.nu == 7
    assert list(plant.arm.torque_limits) == [40.0, 40.0, 27.0, 27.0, 7.0, 7.0, 7.0]
    controller = ImpedanceController(plant.arm, pd_joint=redundant_joint(side))
    d = plant.data
    r = d.site_xpos[plant._tool] - d.xipos[plant._hand]
    force = FORCE * np.eye(3)[axis]
    push = (plant._hand, np.concatenate([force, np.cross(r, force)]))
    with LiveRun(plant, controller, pace=0.0, until=0.0) as run:
        held = run.advance(1.0)
        run.advance(3.0, perturbation=push)
        records = run.pop_records()
    # Held in place under gravity, then pushed: the tool moves as the theory says.
    assert np.abs(held.error_WT[:3]).max() < 1e-6
    pushed = records["t"] > 1.0
    e = (records["p_WT"] - records["p_WT0"])[pushed]
    theory = (records["p_theory"] - records["p_WT0"])[pushed]
    deflection = e[:, axis].max()
    assert deflection > 0.8 * FORCE / KD  # ~33 mm at the default Kd
    assert np.abs(e - theory).max() < 0.01 * deflection


def test_the_cell_arm_on_its_lifter_and_bad_sides():
    low, high = _plant("left", 0.0), _plant("left", 0.2)
    q = low.model.key_qpos[low.model.key("fig4").id]
    lift = high.arm.tool_pose(q)[:3, 3] - low.arm.tool_pose(q)[:3, 3]
    np.testing.assert_allclose(lift, [0.0, 0.0, 0.2], atol=1e-12)
    assert low.wrist_sensor.hand_mass == 0.0  # the sensor sits at the flange, the hand is its own
    with pytest.raises(ValueError, match="side must be one of"):
        openarm_spec("middle")


def test_fig5_on_openarm():
    from telesar.experiments.fig5 import run_case

    with pytest.warns(UserWarning, match="position servo"):
        case = run_case("z", 30.0, "ideal", robot="openarm-right")
    m = case.metrics
    # The paper's push and release on OpenArm: the response is eq. (2)'s, as on the bundled arm.
    assert m["rms_error_vs_theory"] < 0.002
    assert abs(m["overshoot_measured"] - m["overshoot_theory"]) < 0.005
    with pytest.raises(ValueError, match="unknown robot 'openarm'"):
        run_case("z", 30.0, "ideal", robot="openarm")


def test_teleoperated_openarm_meets_the_bundled_arms_targets():
    """Fig. 7 and the elbow experiment on OpenArm's right arm, realistic profile: the targets
    the bundled arm's tests hold (tests/test_teleop.py), with the swivel from OpenArm's axes."""
    import warnings

    from telesar.experiments.teleop import run_elbow, run_fig7

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the published servos run as motors
        variants = ("ours", "paper", "pseudo_inverse")
        runs = {(kind.__name__, v): kind(v, "realistic", robot="openarm-right").metrics
                for kind in (run_fig7, run_elbow) for v in variants}  # fmt: skip
    ours = runs["run_fig7", "ours"]
    assert ours["robot"] == "openarm-right"
    assert ours["max_error_m"] <= 0.0035 and ours["steady_state_error_m"] <= 0.0015
    assert runs["run_fig7", "paper"]["max_error_m"] > 2 * ours["max_error_m"]
    ours, pinv = runs["run_elbow", "ours"], runs["run_elbow", "pseudo_inverse"]
    assert ours["swivel_amplitude_rad"] == pytest.approx(np.radians(30.0), abs=1e-6)
    assert ours["swivel_tracking_rms_rad"] <= np.radians(3.0)
    assert ours["hand_position_drift_m"] <= 0.002 and pinv["hand_position_drift_m"] <= 0.002
    assert pinv["swivel_tracking_rms_rad"] > 0.6 * pinv["swivel_amplitude_rad"]
    # The paper's one-to-one yaw mapping follows the swivel worse than the swivel mapping.
    paper = runs["run_elbow", "paper"]
    assert paper["swivel_tracking_rms_rad"] > 2 * ours["swivel_tracking_rms_rad"]
    for metrics in runs.values():
        assert metrics["saturated_ticks"] == 0


def test_the_left_openarm_teleoperated_by_the_left_operator():
    """The left arm with the mirror image of the operator and the master (telesar.mirror)."""
    import warnings

    from telesar.experiments.teleop import run_elbow, run_fig7

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        fig7 = run_fig7("ours", "realistic", robot="openarm-left").metrics
        elbow = run_elbow("ours", "realistic", robot="openarm-left").metrics
    assert fig7["max_error_m"] <= 0.0035 and fig7["steady_state_error_m"] <= 0.0015
    assert elbow["swivel_tracking_rms_rad"] <= np.radians(3.0)
    assert elbow["hand_position_drift_m"] <= 0.002
