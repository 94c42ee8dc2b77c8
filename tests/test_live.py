"""The live loop (telesar.sim.live.LiveRun): steered while it runs, checked against theory.

Every run here is gated (pace 0, LiveRun.advance): simulated time, the same answer on any
machine. The theory is the exact response of Md e'' + Bd e' + Kd e = F to the measured force
(held over each period) from the measured state at each segment's start.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from telesar import SafetySupervisor
from telesar.control import ImpedanceController
from telesar.models import keyframe
from telesar.sim import MujocoArm
from telesar.sim.live import LiveRun

FORCE = 10.0  # [N] along world x, at the tool point
MD, KD = 1.5, 300.0  # [kg], [N/m]
BD_SCHEDULE = [15.0, 60.0, 15.0, 100.0, 25.0, 60.0, 15.0, 40.0, 100.0, 20.0]  # [N s/m]
SEGMENT = 0.1  # [s] between two gain changes


def response(F, dt, e0, ed0, m, b, k):
    """The exact solution e (n,) [m] of m e'' + b e' + k e = F from e0 [m], ed0 [m/s], with the
    force F (n,) [N] held over each period dt [s] (the matrix exponential, by eigenvectors)."""
    A = np.array([[0.0, 1.0], [-k / m, -b / m]])
    w, V = np.linalg.eig(A)
    Phi = (V @ np.diag(np.exp(w * dt)) @ np.linalg.inv(V)).real
    Gamma = np.linalg.solve(A, (Phi - np.eye(2)) @ np.array([0.0, 1.0 / m]))
    x, out = np.array([e0, ed0]), np.empty(len(F))
    for i, f in enumerate(F):
        out[i] = x[0]
        x = Phi @ x + Gamma * f
    return out


@pytest.fixture
def arm():
    plant = MujocoArm("ideal")
    plant.reset(keyframe("fig4"))
    return plant, ImpedanceController(plant.arm)


def push_at_tool(plant: MujocoArm, force_W: np.ndarray) -> tuple[int, np.ndarray]:
    """The perturbation (hand body, wrench at its COM) of a force (3,) [N] at the tool point."""
    d = plant.data
    r = d.site_xpos[plant._tool] - d.xipos[plant._hand]
    return plant._hand, np.concatenate([force_W, np.cross(r, force_W)])


def test_bd_changed_every_100_ms_each_segment_follows_the_theory_of_its_gains(arm):
    plant, controller = arm
    # The push changes side at every segment, so that each starts far from its rest (66 mm).
    pushes = [push_at_tool(plant, np.array([(-1) ** k * FORCE, 0.0, 0.0])) for k in range(2)]
    # The target impedance's response to force steps: without the supervisor's torque rate
    # limit, which ramps each step's torque over some ticks as on the arm (test_control_tick).
    unlimited = SafetySupervisor(plant.arm, plant.dt, torque_rate_max=1e9)
    with LiveRun(plant, controller, pace=0.0, until=0.0, supervisor=unlimited) as run:
        run.advance(0.0, gains={"Md": MD, "Kd": KD, "Bd": BD_SCHEDULE[0]})
        for k, Bd in enumerate(BD_SCHEDULE):
            run.advance((k + 1) * SEGMENT, gains={"Bd": Bd}, perturbation=pushes[k % 2])
        records = run.pop_records()
    assert records["dropped"] == 0
    t, e = records["t"], (records["p_WT"] - records["p_WT0"])[:, 0]
    for k, Bd in enumerate(BD_SCHEDULE):
        rows = np.flatnonzero((t >= k * SEGMENT - 1e-9) & (t < (k + 1) * SEGMENT - 1e-9))
        assert len(rows) == round(SEGMENT / plant.dt)
        # The gains in force in the segment are the ones posted for it, from its first tick.
        np.testing.assert_array_equal(records["Bd"][rows], Bd)
        F = records["F_ext_WT"][rows, 0]
        assert abs(F[5:].mean() - (-1) ** k * FORCE) < 0.01 * FORCE  # the sensor sees the push
        args = (F, plant.dt, e[rows[0]], records["v_WT"][rows[0], 0], MD)
        error = np.abs(e[rows] - response(*args, Bd, KD)).max()
        # Against the gains in force: within 1 % of the way to the segment's rest (~ 66 mm).
        way = abs(e[rows[0]] - F.mean() / KD)
        assert error < 0.01 * way, (k, Bd, error, way)
        # The test can fail: the previous segment's (or the next) gains predict much worse.
        other = BD_SCHEDULE[k - 1] if k else BD_SCHEDULE[1]
        wrong = np.abs(e[rows] - response(*args, other, KD)).max()
        assert wrong > 5 * error, (k, Bd, other, wrong, error)
    # The loop's own theory (TargetImpedance, restarted once from the measured state) agrees.
    assert np.abs(records["p_theory"][:, 0] - records["p_WT"][:, 0]).max() < 0.01 * FORCE / KD


def test_the_live_theory_is_the_exact_response_to_the_measured_force(arm):
    plant, controller = arm
    perturbation = push_at_tool(plant, np.array([0.0, FORCE, 0.0]))
    with LiveRun(plant, controller, pace=0.0, until=0.0) as run:
        g = run.advance(0.5, perturbation=perturbation).gains
        r = run.pop_records()
    m, b, k = (g[name][1, 1] for name in ("Md", "Bd", "Kd"))
    e_theory = r["p_theory"][:, 1] - r["p_WT0"][:, 1]
    exact = response(r["F_ext_WT"][:, 1], plant.dt, e_theory[0], r["v_WT"][0, 1], m, b, k)
    assert np.abs(e_theory).max() > 0.9 * FORCE / k  # it moved: 30 mm
    np.testing.assert_allclose(e_theory, exact, atol=1e-3 * FORCE / k)


def test_strategy_observer_and_target_change_while_it_runs(arm):
    plant, controller = arm
    with LiveRun(plant, controller, pace=0.0, until=0.0) as run:
        s0 = run.advance(0.2)
        assert (s0.strategy, s0.observer) == ("shoulder_yaw_pd", False)
        X_WT0 = s0.X_WT0.copy()
        X_WT0[:3, 3] += [0.0, 0.0, 0.02]
        s1 = run.advance(1.5, strategy="pseudo_inverse", observer=True, X_WT0=X_WT0)
        assert (s1.strategy, s1.observer) == ("pseudo_inverse", True)
        # The tool went to the new target (2 cm up) under the other strategy.
        assert np.linalg.norm(s1.X_WT[:3, 3] - X_WT0[:3, 3]) < 1e-3
        s2 = run.advance(1.7, strategy="shoulder_yaw_pd", observer=False)
        assert (s2.strategy, s2.observer) == ("shoulder_yaw_pd", False)
        r = run.pop_records()
    assert set(np.unique(r["redundancy"])) == {0, 1}
    assert r["observer"][(r["t"] > 0.25) & (r["t"] < 1.45)].all()
    assert controller.strategy == "shoulder_yaw_pd"  # the controller itself was switched back


def test_two_gated_runs_are_identical():
    runs = []
    for _ in range(2):
        plant = MujocoArm("realistic")
        plant.reset(keyframe("fig4"))
        perturbation = push_at_tool(plant, np.array([0.0, 0.0, -FORCE]))
        with LiveRun(plant, ImpedanceController(plant.arm), pace=0.0, until=0.0) as run:
            run.advance(0.3, perturbation=perturbation)
            run.advance(0.6, gains={"Bd": 80.0}, perturbation=(-1, None))
            runs.append(run.pop_records())
    for name in runs[0]:
        np.testing.assert_array_equal(runs[0][name], runs[1][name], err_msg=name)


def test_bad_commands_are_refused_and_nothing_is_posted(arm):
    plant, controller = arm
    with LiveRun(plant, controller, pace=0.0, until=0.0) as run:
        before = run.advance(0.05)
        with pytest.raises(ValueError, match="Bd"):
            run.post(gains={"Bd": -1.0}, until=1.0)
        with pytest.raises(ValueError, match="unknown gain 'Bx'"):
            run.post(gains={"Bx": 1.0})
        with pytest.raises(ValueError, match="perturb_body"):
            run.post(perturbation=(plant.model.nbody, np.zeros(6)))
        with pytest.raises(ValueError, match="perturb_wrench"):
            run.post(perturbation=(plant._hand, np.array([np.nan, 0, 0, 0, 0, 0])))
        with pytest.raises(ValueError, match="unknown strategy"):
            run.post(strategy="jacobian_transpose")
        with pytest.raises(ValueError, match="pace"):
            run.post(pace=-1.0)
        with pytest.raises(ValueError, match="until"):
            run.post(until=math.nan)
        with pytest.raises(ValueError, match="X_WT0 must hold a rotation"):
            run.post(X_WT0=2 * np.eye(4) - np.diag([0, 0, 0, 1.0]))
        time.sleep(0.01)  # had anything been posted, the loop would have left its gate
        after = run.state()
        assert (after.serial, after.t, after.waiting) == (before.serial, before.t, True)
        np.testing.assert_array_equal(after.gains["Bd"], before.gains["Bd"])
        # While it runs the plant and the controller are the loop's.
        with pytest.raises(RuntimeError, match="in use by the C"):
            plant.read()
        with pytest.raises(RuntimeError, match="in use by the C"):
            controller.Bd  # noqa: B018
        assert plant.snapshot().t == pytest.approx(after.t)


def test_a_diverged_run_raises_in_the_callers_thread(arm):
    plant, controller = arm
    run = LiveRun(plant, controller, pace=0.0, until=0.0).start()
    run.advance(0.01)
    run.post(perturbation=(plant._hand, np.array([1e12, 0, 0, 0, 0, 0])), until=1.0)
    with pytest.raises(RuntimeError, match="the live loop stopped: the simulation diverged"):
        run.wait(10**9, timeout=30.0)
    with pytest.raises(RuntimeError, match="diverged"):
        run.stop()
    with pytest.raises(RuntimeError, match="reset"):
        plant.read()


def test_a_paced_run_never_runs_ahead_of_the_wall_clock(arm):
    plant, controller = arm
    start = time.monotonic()
    with LiveRun(plant, controller, pace=2.0) as run:
        time.sleep(0.2)
        simulated = run.state().t
        wall = time.monotonic() - start
    # A loaded machine only makes it slower; it never gets ahead of pace x wall time.
    assert 0.0 < simulated <= 2.0 * wall + 0.01


def test_the_state_before_the_first_tick_is_the_plants(arm):
    plant, controller = arm
    snap = plant.snapshot()
    run = LiveRun(plant, controller, pace=0.0, until=0.0)
    before = run.state()  # not started: the first target stands for the tool
    np.testing.assert_array_equal(before.X_WT0, snap.X_WT)
    np.testing.assert_array_equal(run.X_WT0_start, snap.X_WT)
    with run:
        at_gate = run.wait(1)  # started, no tick yet: the plant as it is
        assert at_gate.ticks == 0
        np.testing.assert_array_equal(at_gate.q, snap.q)
        np.testing.assert_array_equal(at_gate.X_WT, snap.X_WT)


def test_before_its_first_tick_the_theory_is_at_the_target(arm):
    """What a viewer shows before the loop ticks: the tool and the theory on the target (the
    theory was the origin, a status line of (-360, +200, -1100) mm)."""
    plant, controller = arm
    with LiveRun(plant, controller, pace=0.0, until=0.0) as run:
        s = run.state()
        np.testing.assert_array_equal(s.p_theory, s.X_WT0[:3, 3])
        np.testing.assert_array_equal(s.X_WT[:3, 3], s.X_WT0[:3, 3])
