"""Experiment 3.1 / Fig. 5: the hand pushed about 3 cm, let go, compared with the target impedance.

From the Fig. 4 posture (arm hanging, elbow bent 90 deg; target X_WT0 = that tool
pose; shoulder yaw held at 0 by PD) the arm settles, then a simulated hand pushes
the tool along x, y or z, holds it and lets go at t = 0. The tool's true motion
along the pushed axis, measured from where it rested before the push, p_rest (= the
target's position in the ideal profile; off it by the model's gravity error over Kd
in the realistic one), is compared with the free response of Md xdd + Bd xd + Kd x = 0
from the measured state at t = 0.
"""

from __future__ import annotations

import csv
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import telesar.analysis as analysis
import telesar.jsonio as jsonio
from telesar.control import DEFAULT_GAINS, ImpedanceController
from telesar.experiments.cells import ExecutorSpec, run_cells, values
from telesar.hw.rig import hil_backend
from telesar.models import robots
from telesar.sim import ClosedLoop, PushingHand, rollout
from telesar.sim.loop import stopped
from telesar.sim.robot import robot_plant

# The paper's cases [SI units].
MD = DEFAULT_GAINS["Md"]  # [kg] the paper's (the core's default)
KD = DEFAULT_GAINS["Kd"]  # [N/m]
BD_VALUES = (7.5, 30.0)  # [N s/m]
AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
PUSH_DISTANCE = 0.03  # [m]
SETTLE = 2.0  # [s] at rest before the push starts
RECORD = 2.0  # [s] after release
TIMEOUT = 10.0  # [s] the push must have been let go by then
DIVERGED = 2.0  # a run whose tool goes this many times past the target's energy bound diverged


@dataclass
class Fig5Case:
    """One push: its settings, time series (t = 0 at release) and metrics."""

    axis: str
    Bd: float
    profile: str
    t: np.ndarray  # (n,) [s]
    x_measured: np.ndarray  # (n,) [m] displacement from the rest position along the axis
    x_theory: np.ndarray  # (n,) [m]
    off_axis: np.ndarray  # (n,) [m] distance from the axis line through the rest position
    rest_offset: float  # [m] distance of the rest position from the target's position
    real_time_factor: float
    saturated_ticks: int
    metrics: dict


def run_case(
    axis: str,
    Bd: float,
    profile: str = "ideal",
    Md: float = MD,
    Kd: float = KD,
    control_rate: float = 1000.0,
    observer_gain: float | None = None,
    robot_config=None,
    engine: str = "auto",
    host: str = "python",
    robot: robots.Robot | str = "telesar",
) -> Fig5Case:
    """Runs one push along ``axis`` ("x", "y", "z") with the paper's controller, plus the
    momentum observer of bandwidth ``observer_gain`` [1/s] if given.

    With ``robot_config`` (a :class:`telesar.hw.RobotConfig`) the controller drives the arm
    through CanArm and simulated CiA 402 drives on virtual CAN buses (hardware in the loop).
    ``engine``: "python" ticks through :class:`telesar.sim.ClosedLoop`; "cpp" runs the whole
    loop in C++ (:mod:`telesar.sim.rollout`, the same numbers); "auto" takes "cpp" where it
    can (the MuJoCo plant without hardware in the loop). ``host`` (with ``robot_config``):
    "python" (CanArm + ClosedLoop) or "cpp" (the C++ host, lockstep, over socketpairs).
    ``robot``: the arm (a :class:`telesar.models.robots.Robot` or a name: "telesar",
    "openarm-left", ...).
    """
    if engine not in ("auto", "python", "cpp"):
        raise ValueError(f"unknown engine '{engine}'; choose auto, python or cpp")
    if axis not in AXES:
        raise ValueError(f"unknown axis '{axis}'; choose one of {list(AXES)}")
    chosen = robots.resolve(robot)
    plant = robot_plant(chosen, profile, control_rate)
    controller = ImpedanceController(plant.arm, "shoulder_yaw_pd", chosen.redundant_joint)
    controller.set_impedance(Md=Md, Bd=Bd, Kd=Kd)
    if observer_gain:
        controller.set_disturbance_observer(observer_gain, plant.dt, plant.profile.delay_ticks)
    q0 = chosen.q0(plant)
    if robot_config is not None and host == "cpp":
        return _push_cpp_host(axis, Bd, Md, Kd, plant, controller, q0, robot_config)
    # The supervisor's limits: the configuration's [safety] where one is given, else the core's.
    limits = None if robot_config is None else robot_config.safety_limits(plant.arm)
    with hil_backend(plant, robot_config) as arm:
        return _push(
            axis, Bd, Md, Kd, plant, ClosedLoop(arm, controller, limits=limits), q0, engine
        )


def _push_cpp_host(axis, Bd, Md, Kd, plant, controller, q0, robot_config) -> Fig5Case:
    """The push through the C++ host on lockstep simulated drives over socketpairs."""
    from telesar.hw.cpp_host import CppHost, LockstepLoop
    from telesar.hw.rig import simulated_sockets

    if not controller.has_wrist_sensor:
        controller.set_wrist_sensor(plant.wrist_sensor)
    with simulated_sockets(robot_config, plant) as (arm, drives, fds):
        arm.enable()
        arm.read()
        host = CppHost(arm, fds, "impedance", impedance=controller)
        host.set_reference(plant.arm.gravity_torques(arm.q))
        loop = LockstepLoop(host, drives, controller)
        return _push(axis, Bd, Md, Kd, plant, loop, q0, "python")


def _push(axis, Bd, Md, Kd, plant, loop, q0, engine="auto") -> Fig5Case:
    """Settle, push, hold, let go and record; the metrics against theory."""
    X_WT0 = plant.arm.tool_pose(q0)
    u = np.asarray(AXES[axis])
    direct = isinstance(loop, ClosedLoop) and loop.plant is plant and rollout.supports(plant)
    if engine == "cpp" and not direct:
        raise ValueError("the C++ loop needs the MuJoCo plant directly")
    direct = direct and engine != "python"
    # Gains the control rate cannot render: said before the run, flagged in its metrics.
    rendering = analysis.renderability(Md, Bd, Kd, plant.dt, plant.profile.delay_ticks)
    if not rendering.renderable:
        warnings.warn(
            f"Md={Md:g} kg, Bd={Bd:g} N s/m, Kd={Kd:g} N/m cannot be rendered at "
            f"dt={plant.dt:g} s: " + "; ".join(rendering.problems),
            analysis.UnrenderableImpedanceWarning,
            stacklevel=3,
        )
    simulate = _simulate_cpp if direct else _simulate_python
    t, d, v0, p_rest, real_time_factor, saturated, safety = simulate(plant, loop, X_WT0, u, axis)
    stop = stopped(safety)
    if stop is not None:
        warnings.warn(
            f"the push along {axis} was stopped by the safety supervisor ({stop}), as it stops "
            "the real arm: the metrics compare a stopped, then braked, arm",
            analysis.SupervisorStopWarning,
            stacklevel=3,
        )
    if not (np.all(np.isfinite(d)) and np.isfinite(v0)):
        raise RuntimeError(f"the push along {axis} diverged: non-finite tool position")
    x = d @ u
    # A response past DIVERGED times the target's energy bound: the run diverged.
    peak = float(np.linalg.norm(d, axis=1).max())
    bound = analysis.free_response_bound(Md, Bd, Kd, float(x[0]), v0)
    diverged = peak > DIVERGED * bound
    if diverged and stop is None:
        warnings.warn(
            f"the push along {axis} diverged: the tool went {peak:.3g} m from rest, past "
            f"{DIVERGED:g} x {bound:.3g} m that the target impedance allows from its state at "
            "release; the metrics compare nothing",
            analysis.DivergedRunWarning,
            stacklevel=3,
        )
    # Theory from the measured state at release.
    x_theory = analysis.free_response(Md, Bd, Kd, x[0], v0, t)
    off_axis = np.linalg.norm(d - np.outer(x, u), axis=1)
    rest_offset = float(np.linalg.norm(p_rest - X_WT0[:3, 3]))
    metrics = {
        "axis": axis,
        "Md": Md,
        "Bd": Bd,
        "Kd": Kd,
        "profile": plant.profile.name,
        "initial_displacement_m": float(x[0]),
        "overshoot_measured": analysis.overshoot(x),
        "overshoot_theory": analysis.overshoot(x_theory),
        "rms_error_vs_theory": analysis.rms_error(x, x_theory),
        "settling_time_s": analysis.settling_time(t, x),
        "settling_time_theory_s": analysis.settling_time(t, x_theory),
        "damping_ratio": analysis.damping_ratio(Md, Bd, Kd),
        "off_axis_drift_m": float(off_axis.max()),
        "rest_offset_from_target_m": rest_offset,
        "saturated_ticks": saturated,
        "compensation": "momentum_observer" if loop.controller.has_disturbance_observer else "none",
        "backend": ("mujoco_cpp" if direct else "mujoco") if loop.plant is plant else "can",
        "diverged": diverged,
        "stopped_by": stop,
        "safety": safety,
        "peak_displacement_m": peak,
        "energy_bound_m": bound,
        **rendering.as_metrics(),
    }
    return Fig5Case(
        axis,
        Bd,
        plant.profile.name,
        t,
        x,
        x_theory,
        off_axis,
        rest_offset,
        real_time_factor,
        saturated,
        metrics,
    )


def _check_settled(safety: dict, axis: str) -> None:
    """RuntimeError if the supervisor stopped the arm before the push: nothing to measure."""
    stop = stopped(safety)
    if stop is not None:
        raise RuntimeError(
            f"the push along {axis}: the safety supervisor stopped the arm while it settled "
            f"({stop}), as it would stop the real one: no push"
        )


def _simulate_python(plant, loop, X_WT0, u, axis):
    """The push through ``loop`` (any arm interface), one Python tick at a time."""
    times, positions = [], []
    for _ in range(int(2 * SETTLE / plant.dt)):
        if plant.time >= SETTLE - 0.5 * plant.dt:
            break
        loop.tick(X_WT0)
    else:  # e.g. CAN drives that faulted: the plant no longer advances
        raise RuntimeError(f"the arm stopped advancing at t = {plant.time:.3f} s")
    _check_settled(loop.safety, axis)
    p_rest = plant.tool_position()
    hand = PushingHand(u, p_rest, PUSH_DISTANCE)
    while hand.release_time is None or plant.time < hand.release_time + RECORD + 0.5 * plant.dt:
        if plant.time > TIMEOUT or loop.ticks > 2 * TIMEOUT / plant.dt:
            raise RuntimeError(f"the push along {axis} never reached {PUSH_DISTANCE} m")
        p_tool, v_tool = plant.tool_position(), plant.tool_velocity()
        plant.push(hand.force(plant.time, p_tool, v_tool))
        if hand.release_time is not None:
            if not times:
                v0 = float(u @ v_tool)  # [m/s] at release
            times.append(plant.time - hand.release_time)
            positions.append(p_tool - p_rest)
        loop.tick(X_WT0)
    t, d = np.array(times), np.array(positions)
    return t, d, v0, p_rest, loop.real_time_factor, loop.saturated_ticks, loop.safety


def _simulate_cpp(plant, loop, X_WT0, u, axis):
    """The same push in C++ on the MuJoCo plant (no Python in the ticks, GIL released)."""
    loop_cpp = rollout.Rollout.for_loop(loop, int(TIMEOUT / plant.dt) + 2)
    with rollout.without_profiling_timer():  # MuJoCo's profiling clock: no number depends on it
        start = time.perf_counter()
        ticks = loop_cpp.run_until(loop.controller, X_WT0, SETTLE)
        _check_settled(loop.safety, axis)
        p_rest = plant.tool_position()
        hand = PushingHand(u, p_rest, PUSH_DISTANCE)
        record = loop_cpp.push(loop.controller, X_WT0, hand, RECORD, TIMEOUT)
        wall = time.perf_counter() - start
    if record["timed_out"]:
        raise RuntimeError(f"the push along {axis} never reached {PUSH_DISTANCE} m")
    ticks += record["ticks"]
    real_time_factor = ticks * plant.dt / wall if wall > 0 else float("nan")
    return (
        record["t"],
        record["p_tool"] - p_rest,
        record["v0"],
        p_rest,
        real_time_factor,
        record["saturated_ticks"],
        loop.safety,
    )


def cases(profiles: list[str]) -> list[tuple[str, float, str]]:
    """(axis, Bd, profile) of every case of the experiment, in figure order."""
    return [(a, b, p) for p in profiles for b in BD_VALUES for a in AXES]


def write_case_csv(case: Fig5Case, out: Path) -> Path:
    """``fig5_<axis>_Bd<value>_<profile>.csv``: t [s], x_measured [m], x_theory [m]."""
    path = out / f"fig5_{case.axis}_Bd{case.Bd:g}_{case.profile}.csv"
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["t", "x_measured", "x_theory"])
        for row in zip(case.t, case.x_measured, case.x_theory, strict=True):
            writer.writerow([f"{v:.9g}" for v in row])
    return path


def run_cell(cell: dict) -> Fig5Case:
    """:func:`run_case` of a cell's keyword arguments: one case of a sweep
    (:func:`telesar.experiments.sweep.run_cells`)."""
    return run_case(**cell)


def run_fig5(
    out: Path | str,
    profiles: list[str],
    progress: Callable[[int, int, str], None] | None = None,
    observer_gain: float | None = None,
    executor: ExecutorSpec = None,
    robot: robots.Robot | str = "telesar",
) -> list[Fig5Case]:
    """Runs every case for ``profiles`` on ``executor`` (None: in this process; see
    :mod:`telesar.experiments.sweep`); writes fig5.png, the CSVs and fig5_metrics.json to out.
    A failed case: the others' CSVs written, then :class:`~telesar.experiments.sweep.SweepError`."""
    from telesar.plots import plot_fig5

    # The arm's model checked here first, once (a bad one: one error, not one a case); what it
    # warns of, the cases say.
    chosen = robots.resolve(robot)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        arm = robot_plant(chosen, profiles[0]).arm
    ImpedanceController(arm, "shoulder_yaw_pd", chosen.redundant_joint)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cells = [dict(axis=axis, Bd=Bd, profile=profile, observer_gain=observer_gain, robot=robot)
             for axis, Bd, profile in cases(profiles)]  # fmt: skip
    done = run_cells(run_cell, cells, executor, progress, _label)
    for result in done:
        if result.ok:
            write_case_csv(result.value, out)
    results = values(done)
    plot_fig5(results, out / "fig5.png")
    metrics = {
        "cases": [c.metrics for c in results],
        "real_time_factor": float(np.mean([c.real_time_factor for c in results])),
    }
    jsonio.write(out / "fig5_metrics.json", metrics)
    return results


def _label(cell: dict) -> str:
    return f"{cell['profile']} {cell['axis']} Bd={cell['Bd']:g}"
