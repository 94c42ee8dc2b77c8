"""The operator: a human arm whose hand pose and elbow swivel follow a script.

Scenarios (all from the Fig. 4 posture of the operator's arm, times in s):
  "fig7"    the hand moves back and forth along x: minimum-jerk moves of 5 cm,
            1 s each, with 1.5 s dwells between them (extrema and steady states);
  "elbow"   the hand held still while the elbow swings out to the side (swivel
            -30 deg) and back, twice;
  "wave"    a greeting: forearm raised, hand waving side to side while the elbow swings.
A recorded trajectory plays back from CSV with the columns
  t [s], x, y, z [m] (hand position, operator frame), qw, qx, qy, qz (hand orientation),
  swivel [rad]
sampled at increasing t; it is resampled at the operator's rate.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from telesar.models import MODELS_DIR, keyframe
from telesar.teleop.swivel import ArmGeometry, solve_ik

OPERATOR_XML = MODELS_DIR / "operator_arm.xml"
RATE = 200.0  # [Hz] at which the operator's joints are solved; interpolated between
MOVE = 0.05  # [m] fig7 move
MOVE_TIME = 1.0  # [s]
DWELL = 1.5  # [s]
SWIVEL = np.radians(30.0)  # [rad] elbow scenario amplitude


def minimum_jerk(s: np.ndarray) -> np.ndarray:
    """10 s^3 - 15 s^4 + 6 s^5 for s clipped to [0, 1]."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10 - 15 * s + 6 * s**2)


def _segments(t: np.ndarray, levels: list[float], move: float, dwell: float) -> np.ndarray:
    """A value dwelling at each level then moving (minimum jerk) to the next."""
    out = np.full_like(t, levels[0])
    start = dwell
    for a, b in zip(levels, levels[1:], strict=False):
        out = np.where(t >= start, a + (b - a) * minimum_jerk((t - start) / move), out)
        start += move + dwell
    return out


@dataclass(frozen=True)
class OperatorMotion:
    """The operator's joint trajectory and what it means, at ``RATE``."""

    t: np.ndarray  # (n,) [s]
    q: np.ndarray  # (n, 7) [rad] operator joints (operator_arm.xml)
    hand: np.ndarray  # (n, 4, 4) hand pose, operator frame
    swivel: np.ndarray  # (n,) [rad]

    def at(self, time: float) -> np.ndarray:
        """Joint angles (7,) [rad] at ``time``, linearly interpolated."""
        return np.array([np.interp(time, self.t, self.q[:, j]) for j in range(self.q.shape[1])])


@lru_cache(maxsize=4)
def operator_geometry() -> ArmGeometry:
    return ArmGeometry.from_mjcf(OPERATOR_XML)


def _solve(t: np.ndarray, hand: np.ndarray, swivel: np.ndarray) -> OperatorMotion:
    geometry = operator_geometry()
    q = keyframe("fig4", OPERATOR_XML)
    qs = []
    for X, psi in zip(hand, swivel, strict=True):
        q, ok = solve_ik(geometry, X, psi, q)
        if not ok:
            raise ValueError("operator trajectory leaves the arm's reach")
        qs.append(q)
    return OperatorMotion(t, np.array(qs), hand, swivel)


def dwells(scenario: str) -> list[tuple[float, float]]:
    """(start, end) [s] of the scripted scenario's still phases, in order."""
    if scenario not in ("fig7", "elbow"):
        raise ValueError(f"scenario '{scenario}' has no dwells")
    n_moves = 6 if scenario == "fig7" else 4
    return [(k * (MOVE_TIME + DWELL), k * (MOVE_TIME + DWELL) + DWELL) for k in range(n_moves + 1)]


def scripted(scenario: str) -> OperatorMotion:
    """The operator's motion for "fig7", "elbow" or "wave"."""
    return _scripted(scenario)


@lru_cache(maxsize=8)
def _scripted(scenario: str) -> OperatorMotion:
    geometry = operator_geometry()
    X0 = geometry.hand.tool_pose(keyframe("fig4", OPERATOR_XML))
    if scenario == "fig7":
        levels = [0.0, MOVE, 0.0, -MOVE, 0.0, MOVE, 0.0]
        duration = DWELL + (len(levels) - 1) * (MOVE_TIME + DWELL)
        t = np.arange(0.0, duration, 1.0 / RATE)
        hand = np.repeat(X0[None], len(t), axis=0)
        hand[:, 0, 3] += _segments(t, levels, MOVE_TIME, DWELL)
        return _solve(t, hand, np.zeros(len(t)))
    if scenario == "elbow":
        levels = [0.0, -SWIVEL, 0.0, -SWIVEL, 0.0]
        duration = DWELL + (len(levels) - 1) * (MOVE_TIME + DWELL)
        t = np.arange(0.0, duration, 1.0 / RATE)
        return _solve(
            t, np.repeat(X0[None], len(t), axis=0), _segments(t, levels, MOVE_TIME, DWELL)
        )
    if scenario == "wave":
        t = np.arange(0.0, 6.0, 1.0 / RATE)
        ramp = minimum_jerk(t / 1.5)
        wave = ramp * np.sin(2 * np.pi * 1.0 * np.maximum(t - 1.5, 0.0))
        hand = np.repeat(X0[None], len(t), axis=0)
        hand[:, 0, 3] += -0.12 * ramp
        hand[:, 1, 3] += -0.05 * ramp + 0.04 * wave
        hand[:, 2, 3] += 0.28 * ramp  # forearm raised, hand up
        for i, (r, w) in enumerate(zip(ramp, wave, strict=True)):
            a, b = -np.pi / 2 * r, 0.1 * w  # pitch the hand up, then rock it side to side
            Ry = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
            Rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
            hand[i, :3, :3] = Ry @ Rx @ X0[:3, :3]
        return _solve(t, hand, -0.4 * ramp + 0.15 * wave)
    raise ValueError(f"unknown scenario '{scenario}'; choose 'fig7', 'elbow' or 'wave'")


def from_csv(path) -> OperatorMotion:
    """Plays back a recorded trajectory (columns in the module docstring)."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    columns = ["t", "x", "y", "z", "qw", "qx", "qy", "qz", "swivel"]
    if not rows or any(c not in rows[0] for c in columns):
        raise ValueError(f"{path}: needs the columns {columns}")
    data = np.array([[float(r[c]) for c in columns] for r in rows])
    if not np.all(np.isfinite(data)) or np.any(np.diff(data[:, 0]) <= 0):
        raise ValueError(f"{path}: values must be finite and t increasing")
    t = np.arange(data[0, 0], data[-1, 0], 1.0 / RATE)
    sample = np.array([np.interp(t, data[:, 0], data[:, k]) for k in range(1, 9)]).T
    hand = np.repeat(np.eye(4)[None], len(t), axis=0)
    hand[:, :3, 3] = sample[:, :3]
    for i, (w, x, y, z) in enumerate(
        sample[:, 3:7] / np.linalg.norm(sample[:, 3:7], axis=1)[:, None]
    ):
        hand[i, :3, :3] = [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    return _solve(t - t[0], hand, sample[:, 7])
