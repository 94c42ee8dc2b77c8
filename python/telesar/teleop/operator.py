"""The operator: a human arm whose hand pose and elbow swivel follow a script.

The arm is a right arm (``models/operator_arm.xml``); ``side="left"`` gives its mirror image
(:mod:`telesar.mirror`): the same joint angles, the hand poses mirrored, the swivel negated.

Scenarios (all from the Fig. 4 posture of the operator's arm, times in s):
  "fig7"    the hand moves back and forth along x: minimum-jerk moves of 5 cm,
            1 s each, with 1.5 s dwells between them (extrema and steady states);
  "elbow"   the hand held still while the elbow swings out to the side (swivel
            -30 deg) and back, twice;
  "wave"    a greeting: forearm raised, hand waving side to side while the elbow swings.
A recorded trajectory plays back from CSV with the columns
  t, x, y, z [m] (hand position, operator frame), qw, qx, qy, qz (hand orientation, any
  norm, q or -q), swivel [rad]
sampled at increasing t, in s, ms, us or ns (told from the rows' spacing, or given); it is
resampled at the operator's rate, the orientation along the rotation between rows.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from telesar.data import MODELS_DIR, keyframe
from telesar.mirror import check_side, mirror_arm, mirror_pose
from telesar.mjcf import rotation
from telesar.model import ArmModel
from telesar.teleop.swivel import ArmGeometry, solve_ik

OPERATOR_XML = MODELS_DIR / "operator_arm.xml"
RATE = 200.0  # [Hz] at which the operator's joints are solved; interpolated between
MOVE = 0.05  # [m] fig7 move
MOVE_TIME = 1.0  # [s]
DWELL = 1.5  # [s]
SWIVEL = np.radians(30.0)  # [rad] elbow scenario amplitude
# Recorded playback.
COLUMNS = ("t", "x", "y", "z", "qw", "qx", "qy", "qz", "swivel")
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}  # [s] per unit of t
SPACING = (1.5e-4, 0.15)  # [s] median row spacing told apart (6.7 Hz to 6.7 kHz: a factor 1000)
MIN_SPAN = 0.1  # [s] shortest recording whose unit is told from its rows
MAX_HAND_SPEED = 10.0  # [m/s] a human hand is slower: faster means t was read in a wrong unit
MAX_DURATION = 600.0  # [s] longest playback (the operator's IK solved at RATE, ~7 us a sample)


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
    q: np.ndarray  # (n, 7) [rad] operator joints (operator_arm.xml, or its mirror image)
    hand: np.ndarray  # (n, 4, 4) hand pose, operator frame
    swivel: np.ndarray  # (n,) [rad]
    side: str = "right"  # the operator's arm

    def at(self, time: float) -> np.ndarray:
        """Joint angles (7,) [rad] at ``time``, linearly interpolated."""
        return np.array([np.interp(time, self.t, self.q[:, j]) for j in range(self.q.shape[1])])

    def mirrored(self) -> OperatorMotion:
        """The same motion by the other arm: the same joint angles, the mirrored hand poses,
        the swivel negated."""
        other = "left" if self.side == "right" else "right"
        return OperatorMotion(self.t, self.q, mirror_pose(self.hand), -self.swivel, other)


def operator_model(site: str = "tool", side: str = "right") -> ArmModel:
    """The operator's ``side`` arm with its tool at ``site`` of operator_arm.xml."""
    arm = ArmModel.from_mjcf(OPERATOR_XML, site)
    return arm if check_side(side) == "right" else mirror_arm(arm)


@lru_cache(maxsize=4)
def operator_geometry(side: str = "right") -> ArmGeometry:
    """The swivel geometry of the operator's ``side`` arm."""
    return ArmGeometry(*(operator_model(s, side) for s in ("tool", "elbow", "wrist")))


def operator_hand(side: str = "right") -> np.ndarray:
    """(4, 4) the operator's hand pose at the Fig. 4 posture, operator frame."""
    return operator_geometry(side).hand.tool_pose(keyframe("fig4", OPERATOR_XML))


def _solve(t: np.ndarray, hand: np.ndarray, swivel: np.ndarray, side: str) -> OperatorMotion:
    geometry = operator_geometry(side)
    q = keyframe("fig4", OPERATOR_XML)
    qs = []
    for X, psi in zip(hand, swivel, strict=True):
        q, ok = solve_ik(geometry, X, psi, q)
        if not ok:
            raise ValueError("operator trajectory leaves the arm's reach")
        qs.append(q)
    return OperatorMotion(t, np.array(qs), hand, swivel, side)


def dwells(scenario: str) -> list[tuple[float, float]]:
    """(start, end) [s] of the scripted scenario's still phases, in order."""
    if scenario not in ("fig7", "elbow"):
        raise ValueError(f"scenario '{scenario}' has no dwells")
    n_moves = 6 if scenario == "fig7" else 4
    return [(k * (MOVE_TIME + DWELL), k * (MOVE_TIME + DWELL) + DWELL) for k in range(n_moves + 1)]


def scripted(scenario: str, side: str = "right") -> OperatorMotion:
    """The operator's motion for "fig7", "elbow" or "wave", by the ``side`` arm (the left
    one's the mirror image of the right one's)."""
    motion = _scripted(scenario)
    return motion if check_side(side) == "right" else _mirrored(scenario)


@lru_cache(maxsize=8)
def _mirrored(scenario: str) -> OperatorMotion:
    return _scripted(scenario).mirrored()


@lru_cache(maxsize=8)
def _scripted(scenario: str) -> OperatorMotion:
    X0 = operator_hand()
    if scenario == "fig7":
        levels = [0.0, MOVE, 0.0, -MOVE, 0.0, MOVE, 0.0]
        duration = DWELL + (len(levels) - 1) * (MOVE_TIME + DWELL)
        t = np.arange(0.0, duration, 1.0 / RATE)
        hand = np.repeat(X0[None], len(t), axis=0)
        hand[:, 0, 3] += _segments(t, levels, MOVE_TIME, DWELL)
        return _solve(t, hand, np.zeros(len(t)), "right")
    if scenario == "elbow":
        levels = [0.0, -SWIVEL, 0.0, -SWIVEL, 0.0]
        duration = DWELL + (len(levels) - 1) * (MOVE_TIME + DWELL)
        t = np.arange(0.0, duration, 1.0 / RATE)
        hand = np.repeat(X0[None], len(t), axis=0)
        return _solve(t, hand, _segments(t, levels, MOVE_TIME, DWELL), "right")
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
        return _solve(t, hand, -0.4 * ramp + 0.15 * wave, "right")
    raise ValueError(f"unknown scenario '{scenario}'; choose 'fig7', 'elbow' or 'wave'")


def _read_rows(path: Path | str) -> np.ndarray:
    """The CSV's columns ``COLUMNS`` as an (n, 9) array, n >= 2, every value finite."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
        names = reader.fieldnames or []
    if any(c not in names for c in COLUMNS):
        raise ValueError(f"{path}: needs the columns {list(COLUMNS)}, got {names}")
    if len(rows) < 2:
        raise ValueError(f"{path}: a recording needs at least 2 rows to play back, got {len(rows)}")
    data = np.empty((len(rows), len(COLUMNS)))
    for k, row in enumerate(rows):
        for j, c in enumerate(COLUMNS):
            try:
                data[k, j] = float(row[c])
            except (TypeError, ValueError):
                raise ValueError(
                    f"{path}: row {k + 1}: {c} must be a number, got {row[c]!r}"
                ) from None
    if not np.all(np.isfinite(data)):
        raise ValueError(
            f"{path}: values must be finite (row {np.argwhere(~np.isfinite(data))[0, 0] + 1})"
        )
    return data


def _seconds_per_unit(
    path: Path | str, t: np.ndarray, position: np.ndarray, time_unit: str
) -> float:
    """[s] per unit of the recording's t: ``time_unit``, or for "auto" the one unit of
    ``TIME_UNITS`` in which the median row spacing lies in ``SPACING``, the span reaches
    ``MIN_SPAN`` and the hand moves slower than ``MAX_HAND_SPEED``."""
    if time_unit != "auto":
        if time_unit not in TIME_UNITS:
            raise ValueError(
                f"time_unit must be 'auto' or one of {list(TIME_UNITS)}, got {time_unit!r}"
            )
        return TIME_UNITS[time_unit]
    spacing, span = float(np.median(np.diff(t))), float(t[-1] - t[0])
    fits = [u for u, s in TIME_UNITS.items() if SPACING[0] <= spacing * s < SPACING[1]]
    speed = np.linalg.norm(np.diff(position, axis=0), axis=1) / np.diff(t)  # [m per unit of t]
    if len(fits) == 1 and span * TIME_UNITS[fits[0]] >= MIN_SPAN:
        if speed.max() / TIME_UNITS[fits[0]] <= MAX_HAND_SPEED:
            return TIME_UNITS[fits[0]]
    raise ValueError(
        f"{path}: cannot tell the unit of t (median spacing {spacing:g}, span {span:g}): a "
        f"recording in {', '.join(TIME_UNITS)} is expected to have rows {SPACING[0] * 1e3:g} ms "
        f"to {SPACING[1] * 1e3:g} ms apart over at least {MIN_SPAN:g} s, the hand slower than "
        f"{MAX_HAND_SPEED:g} m/s; pass time_unit= one of {list(TIME_UNITS)}"
    )


def _continuous_unit_quaternions(path: Path | str, quat: np.ndarray) -> np.ndarray:
    """(n, 4) the rows normalised, each flipped to the previous row's hemisphere (q ~ -q)."""
    norm = np.linalg.norm(quat, axis=1)
    if np.any(norm < 1e-9):
        raise ValueError(
            f"{path}: row {np.argmax(norm < 1e-9) + 1}: quaternion (qw, qx, qy, qz) is zero"
        )
    quat = quat / norm[:, None]
    flips = np.cumprod(np.where(np.sum(quat[1:] * quat[:-1], axis=1) < 0, -1.0, 1.0))
    quat[1:] *= flips[:, None]
    return quat


def slerp(t: np.ndarray, quat: np.ndarray, t_new: np.ndarray) -> np.ndarray:
    """(m, 4) unit quaternions at ``t_new`` (m,) [s], geodesic between the rows of ``quat``
    (n, 4) (unit, sign-continuous) at increasing ``t`` (n,) [s], n >= 2; held past the ends."""
    i = np.clip(np.searchsorted(t, t_new, side="right") - 1, 0, len(t) - 2)
    u = np.clip((t_new - t[i]) / (t[i + 1] - t[i]), 0.0, 1.0)[:, None]
    q0, q1 = quat[i], quat[i + 1]
    theta = np.arccos(np.clip(np.sum(q0 * q1, axis=1), -1.0, 1.0))[:, None]
    # Linear where the rows (nearly) coincide, where sin(theta) would divide by ~0.
    small = theta < 1e-6
    sin = np.where(small, 1.0, np.sin(theta))
    w0 = np.where(small, 1.0 - u, np.sin((1.0 - u) * theta) / sin)
    w1 = np.where(small, u, np.sin(u * theta) / sin)
    q = w0 * q0 + w1 * q1
    return q / np.linalg.norm(q, axis=1)[:, None]


def resample(
    path: Path | str, time_unit: str = "auto", max_duration: float = MAX_DURATION
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The recording at ``RATE``: t (m,) [s] from 0, hand (m, 4, 4) poses, swivel (m,) [rad].

    Position and swivel are interpolated linearly, the orientation on SO(3) (``slerp``).
    """
    data = _read_rows(path)
    t, position = data[:, 0], data[:, 1:4]
    if np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0))
        raise ValueError(f"{path}: t must increase, row {k + 2} has {t[k + 1]:g} after {t[k]:g}")
    t = (t - t[0]) * _seconds_per_unit(path, t, position, time_unit)
    # The duration bounded before anything of its length is allocated.
    if t[-1] > max_duration:
        raise ValueError(
            f"{path}: lasts {t[-1]:g} s; playback is limited to max_duration = {max_duration:g} s "
            f"({max_duration * RATE:.0f} operator samples at {RATE:g} Hz)"
        )
    if t[-1] < 1.0 / RATE:
        raise ValueError(f"{path}: lasts {t[-1]:g} s, less than one operator period {1 / RATE:g} s")
    t_new = np.arange(0.0, t[-1], 1.0 / RATE)
    quat = slerp(t, _continuous_unit_quaternions(path, data[:, 4:8]), t_new)
    hand = np.repeat(np.eye(4)[None], len(t_new), axis=0)
    for k in range(3):
        hand[:, k, 3] = np.interp(t_new, t, position[:, k])
    for X, q in zip(hand, quat, strict=True):
        X[:3, :3] = rotation(q)
    return t_new, hand, np.interp(t_new, t, data[:, 8])


def from_csv(
    path: Path | str,
    time_unit: str = "auto",
    max_duration: float = MAX_DURATION,
    side: str = "right",
) -> OperatorMotion:
    """Plays back a recorded trajectory (columns and units in the module docstring) of the
    operator's ``side`` arm."""
    return _solve(*resample(path, time_unit, max_duration), check_side(side))
