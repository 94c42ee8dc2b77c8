"""The operator's intended hand motion in each bilateral scenario (world frame, along +x).

The hand means to move along x from the Fig. 4 handle position ``x0``; where it meets what the
master renders, the grasp's spring turns the shortfall into force (telesar.bilateral.grasp):

- ``free``: the Fig. 7 profile (5 cm minimum-jerk moves, 1 s each, 1.5 s dwells);
- ``wall``: approach the wall ``gap`` [m] ahead, then press slowly on to ``press`` [m] beyond
  its surface (about 10 N through the grasp's stiffness), hold, come back;
- ``soft``: the same against the soft object;
- ``chirp``: pressed into the soft object, a sinusoid of amplitude ``CHIRP_AMPLITUDE`` whose
  frequency sweeps exponentially over ``CHIRP_SWEEP`` (the transparency sweep, evaluated over
  0.1-5 Hz: the sweep runs a little beyond so that its tapered ends fall outside);
- ``elbow``: the hand held still at the start, in free space, while the elbow swings out to the
  side and back twice (swivel 0, -30 deg, 0, -30 deg, 0: the unilateral elbow experiment's
  profile, telesar.teleop.operator).

The intended elbow swivel is 0 in every scenario but ``elbow`` (as in Fig. 7).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from telesar.teleop.operator import DWELL, MOVE, MOVE_TIME, SWIVEL, minimum_jerk

SCENARIOS = ("free", "wall", "soft", "chirp", "elbow")
APPROACH = 1.5  # [s] from the start to the surface (and back)
PRESS = 2.0  # [s] from the surface to the pressed position: slow, the contact quasi-static
HOLD = 2.5  # [s] pressed
SETTLE = 0.5  # [s] still at the start, before anything moves
CHIRP_SWEEP = (0.07, 7.0)  # [Hz]
CHIRP_TIME = 20.0  # [s] of the sweep
CHIRP_AMPLITUDE = 0.004  # [m]
# The levels the moves run through: the hand's x [m] (free), the elbow's swivel [rad] (elbow).
LEVELS = {
    "free": [0.0, MOVE, 0.0, -MOVE, 0.0, MOVE, 0.0],
    "elbow": [0.0, -SWIVEL, 0.0, -SWIVEL, 0.0],
}


@dataclass(frozen=True)
class Intention:
    """x(t) [m] along the world's x of the intended hand position, offset from the start; its
    rate [m/s]; the intended elbow swivel [rad] (telesar.teleop.swivel's psi); the phases'
    (start, end) [s] by name; the run's duration [s]."""

    t: np.ndarray  # (n,) [s] at the control rate
    x: np.ndarray  # (n,) [m]
    v: np.ndarray  # (n,) [m/s]
    swivel: np.ndarray  # (n,) [rad]
    phases: dict
    duration: float


def _ramp(t: np.ndarray, start: float, length: float, a: float, b: float) -> np.ndarray:
    return a + (b - a) * minimum_jerk((t - start) / length)


def _levels(t: np.ndarray, levels: list[float]) -> np.ndarray:
    """Dwelling ``DWELL`` [s] at each level, then a ``MOVE_TIME`` [s] minimum-jerk move to the
    next (the unilateral scenarios' timing, telesar.teleop.operator)."""
    out, start = np.full_like(t, levels[0]), DWELL
    for a, b in zip(levels, levels[1:], strict=False):
        out = np.where(t >= start, _ramp(t, start, MOVE_TIME, a, b), out)
        start += MOVE_TIME + DWELL
    return out


def intention(scenario: str, dt: float, gap: float = 0.0, press: float = 0.0) -> Intention:
    """The intended motion of ``scenario`` sampled every ``dt`` [s]; ``gap`` [m] to the object's
    surface and ``press`` [m] beyond it (wall, soft, chirp)."""
    if scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {scenario!r}; choose one of {SCENARIOS}")
    if not (np.isfinite(dt) and dt > 0 and np.isfinite(gap) and np.isfinite(press)):
        raise ValueError("dt must be > 0, gap and press finite")
    if scenario in ("free", "elbow"):
        # The hand's moves (free) or the elbow's swings with the hand still (elbow).
        levels = LEVELS[scenario]
        duration = DWELL + (len(levels) - 1) * (MOVE_TIME + DWELL)
        t = np.arange(0.0, duration, dt)
        moving = _levels(t, levels)
        x, swivel = (moving, np.zeros_like(t)) if scenario == "free" else (np.zeros_like(t), moving)
        return Intention(t, x, np.gradient(x, dt), swivel, {"moving": (DWELL, duration)}, duration)
    depth = gap + press
    touch = SETTLE + APPROACH  # at the surface (the hand means to be)
    if scenario in ("wall", "soft"):
        back = touch + PRESS + HOLD
        duration = back + APPROACH + SETTLE
        t = np.arange(0.0, duration, dt)
        x = _ramp(t, SETTLE, APPROACH, 0.0, gap)
        x = np.where(t >= touch, _ramp(t, touch, PRESS, gap, depth), x)
        x = np.where(t >= back, _ramp(t, back, APPROACH, depth, 0.0), x)
        phases = {"approach": (SETTLE, touch), "press": (touch, touch + PRESS),
                  "hold": (touch + PRESS, back), "release": (back, back + APPROACH)}  # fmt: skip
        return Intention(t, x, np.gradient(x, dt), np.zeros_like(t), phases, duration)
    # chirp: pressed first, then the sweep about the pressed position
    f0, f1 = CHIRP_SWEEP
    begin = touch + PRESS + 1.0
    duration = begin + CHIRP_TIME
    t = np.arange(0.0, duration, dt)
    rate = np.log(f1 / f0) / CHIRP_TIME
    s = np.clip(t - begin, 0.0, None)
    phase = 2 * np.pi * f0 * (np.exp(rate * s) - 1.0) / rate
    x = _ramp(t, SETTLE, APPROACH, 0.0, gap)
    x = np.where(t >= touch, _ramp(t, touch, PRESS, gap, depth), x)
    x = x + CHIRP_AMPLITUDE * np.sin(phase) * (t >= begin)
    phases = {"press": (touch, touch + PRESS), "sweep": (begin, duration)}
    return Intention(t, x, np.gradient(x, dt), np.zeros_like(t), phases, duration)
