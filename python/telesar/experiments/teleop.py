"""Experiment 3.2: unilateral master-slave teleoperation (Fig. 7) and the elbow experiment.

Runs (each in both physics profiles), with the slave at Md = 1.5 kg, Kd = 300 N/m
and Bd = 30 N s/m (damping ratio 0.71: the Fig. 5 setting without visible overshoot):
  shoulder_yaw_pd + swivel mapping + momentum observer   ours
  shoulder_yaw_pd + paper mapping, no compensation       the paper's controller
  pseudo_inverse + momentum observer                     the baseline of eq. (3)
"""

from __future__ import annotations

import csv
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import telesar.jsonio as jsonio
from telesar.analysis import warn_stopped
from telesar.control import OBSERVER_GAIN
from telesar.models.robots import Robot, resolve
from telesar.sim.loop import stopped
from telesar.teleop.operator import dwells, scripted
from telesar.teleop.session import BD, KD, MD, run

STEADY_WINDOW = 0.5  # [s] the end of each dwell over which the steady-state error is averaged

# name -> (strategy, mapping, observer gain)
VARIANTS = {
    "ours": ("shoulder_yaw_pd", "swivel", OBSERVER_GAIN),
    "paper": ("shoulder_yaw_pd", "paper", None),
    "pseudo_inverse": ("pseudo_inverse", None, OBSERVER_GAIN),
}


@dataclass
class TeleopRun:
    variant: str
    profile: str
    series: dict  # name -> array, one row per tick
    metrics: dict


def _variant(variant: str) -> tuple:
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant '{variant}'; choose one of {list(VARIANTS)}")
    return VARIANTS[variant]


def _common(variant: str, profile: str, loop, robot: str) -> dict:
    strategy, mapping, gain = VARIANTS[variant]
    return {
        "robot": robot,
        "profile": profile,
        "strategy": strategy,
        "mapping": mapping,
        "variant": variant,
        "compensation": "momentum_observer" if gain else "none",
        "Md": MD,
        "Bd": BD,
        "Kd": KD,
        "real_time_factor": loop.real_time_factor,
        "saturated_ticks": loop.saturated_ticks,
        # The supervisor every torque passed (a stopped run compares a braked arm).
        "safety": loop.safety,
        "stopped_by": stopped(loop.safety),
    }


def run_fig7(
    variant: str,
    profile: str,
    robot_config=None,
    host: str = "python",
    robot: Robot | str = "telesar",
) -> TeleopRun:
    """Scenario (a): the master's hand moves back and forth along x; the slave follows.
    ``robot_config`` and ``host``: as :func:`telesar.teleop.session.run`'s (simulated CAN
    drives; "cpp": through the C++ host); ``robot``: the slave (a name or a Robot)."""
    strategy, mapping, gain = _variant(variant)
    hil = {"robot_config": robot_config, "host": host}
    robot = resolve(robot)
    motion = scripted("fig7", robot.side)
    log, loop = run(motion, profile, strategy, mapping, observer_gain=gain, **hil, robot=robot)
    a = log.arrays()
    t, error = a["t"], a["slave"][:, 0] - a["master"][:, 0]
    tracked = t >= dwells("fig7")[0][1]  # after engagement and the first dwell
    steady = [
        np.mean(np.abs(error[(t >= end - STEADY_WINDOW) & (t < end)]))
        for _, end in dwells("fig7")[1:]
    ]
    metrics = _common(variant, profile, loop, robot.name) | {
        "max_error_m": float(np.max(np.abs(error[tracked]))),
        "steady_state_error_m": float(max(steady)),
        "rms_error_m": float(np.sqrt(np.mean(error[tracked] ** 2))),
        "max_off_axis_error_m": float(
            np.max(np.abs(a["slave"][tracked, 1:] - a["master"][tracked, 1:]))
        ),
    }
    series = {"t": t, "x_master": a["master"][:, 0], "x_slave": a["slave"][:, 0], "error": error}
    return TeleopRun(variant, profile, series, metrics)


def _angle(R0: np.ndarray, R: np.ndarray) -> np.ndarray:
    cos = (np.trace(R0.T @ R, axis1=1, axis2=2) - 1) / 2
    return np.arccos(np.clip(cos, -1.0, 1.0))


def run_elbow(
    variant: str,
    profile: str,
    robot_config=None,
    host: str = "python",
    robot: Robot | str = "telesar",
) -> TeleopRun:
    """Scenario (b): the operator's hand still, the elbow swinging; does the slave's follow?
    ``robot_config``, ``host`` and ``robot`` as in :func:`run_fig7`."""
    strategy, mapping, gain = _variant(variant)
    hil = {"robot_config": robot_config, "host": host}
    robot = resolve(robot)
    motion = scripted("elbow", robot.side)
    log, loop = run(motion, profile, strategy, mapping, observer_gain=gain, **hil, robot=robot)
    a = log.arrays()
    t = a["t"]
    swing = t >= dwells("elbow")[0][1]
    i0 = int(np.argmax(swing))
    drift = np.linalg.norm(a["slave"] - a["slave"][i0], axis=1)
    turn = _angle(a["slave_R"][i0], a["slave_R"])
    psi_op, psi_slave = a["operator_swivel"], a["slave_swivel"]
    metrics = _common(variant, profile, loop, robot.name) | {
        "hand_position_drift_m": float(drift[swing].max()),
        "hand_orientation_drift_rad": float(turn[swing].max()),
        "swivel_amplitude_rad": float(np.max(np.abs(psi_op[swing] - psi_op[i0]))),
        "swivel_tracking_rms_rad": float(np.sqrt(np.mean((psi_slave[swing] - psi_op[swing]) ** 2))),
        "swivel_estimate_rms_rad": float(
            np.sqrt(np.mean((a["estimated_swivel"][swing] - psi_op[swing]) ** 2))
        ),
    }
    series = {
        "t": t,
        "swivel_operator": psi_op,
        "swivel_estimated": a["estimated_swivel"],
        "swivel_slave": psi_slave,
        "hand_drift": drift,
    }
    return TeleopRun(variant, profile, series, metrics)


def _write_csv(run: TeleopRun, path: Path) -> None:
    names = list(run.series)
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(names)
        for row in zip(*(run.series[n] for n in names), strict=True):
            writer.writerow([f"{v:.9g}" for v in row])


def run_experiment(
    kind: str,
    out: Path | str,
    profiles: list[str],
    progress: Callable[[int, int, str], None] | None = None,
    robot: Robot | str = "telesar",
) -> list[TeleopRun]:
    """Runs "fig7" or "elbow" for every variant and profile on ``robot`` (a name or a Robot);
    writes the PNG, CSVs and JSON."""
    from telesar.plots import plot_elbow, plot_fig7

    if kind not in ("fig7", "elbow"):
        raise ValueError(f"unknown experiment '{kind}'; choose 'fig7' or 'elbow'")
    run_one = run_fig7 if kind == "fig7" else run_elbow
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    todo = [(v, p) for p in profiles for v in VARIANTS]
    runs = []
    for i, (variant, profile) in enumerate(todo):
        if progress:
            progress(i, len(todo), f"{kind} {profile} {variant}")
        runs.append(run_one(variant, profile, robot=robot))
        _write_csv(runs[-1], out / f"{kind}_{profile}_{variant}.csv")
    if progress:
        progress(len(todo), len(todo), "done")
    (plot_fig7 if kind == "fig7" else plot_elbow)(runs, out / f"{kind}.png")
    (out / f"{kind}_metrics.json").write_text(jsonio.dumps({"runs": [r.metrics for r in runs]}))
    labels = [f"{kind} {profile} {variant}" for variant, profile in todo]
    warn_stopped([(k, r.metrics["stopped_by"]) for k, r in zip(labels, runs, strict=True)], kind)
    return runs


__all__ = ["VARIANTS", "run_elbow", "run_experiment", "run_fig7"]
