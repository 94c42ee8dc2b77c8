"""Theory of the target impedance and the metrics that compare a measured response with it."""

from __future__ import annotations

import warnings
from dataclasses import asdict, dataclass

import numpy as np

SETTLING_BAND = 0.02  # settled once |x| stays within 2 % of the initial displacement
# Bounds of the sampled impedance (see ``renderability``).
OMEGA_N_DT_MAX = 0.2  # sqrt(Kd/Md) dt: hold + one-tick delay remove <= 0.15 of damping ratio
DAMPING_DT_MAX = 0.25  # Bd dt / Md: the delayed velocity loop z^2 - z + c keeps real poles


class UnrenderableImpedanceWarning(UserWarning):
    """The target impedance cannot be rendered at the control rate."""


class DivergedRunWarning(UserWarning):
    """A run's response grew past what its target impedance allows: its metrics are void."""


class SupervisorStopWarning(UserWarning):
    """The safety supervisor stopped a run (as it stops the real arm): its metrics compare a
    stopped, then braked, arm with the theory."""


def warn_stopped(runs: list[tuple[str, str | None]], what: str) -> None:
    """One SupervisorStopWarning for the runs of an experiment a supervisor stopped: ``runs``
    (label, stopped_by or None) in order; nothing if none was stopped."""
    stopped = [f"{label}: {why}" for label, why in runs if why]
    if stopped:
        warnings.warn(
            f"{len(stopped)} of {len(runs)} {what} runs were stopped by a safety supervisor, as "
            f"it stops the real arm ({'; '.join(stopped)}): their metrics compare a stopped, "
            "then braked, arm",
            SupervisorStopWarning,
            stacklevel=3,
        )


@dataclass(frozen=True)
class Renderability:
    """How the sampled loop renders Md xdd + Bd xd + Kd x = F at the period dt (closed form).

    A tick holds the acceleration computed from a reading ``delay_ticks`` old for dt, so the
    stiffness acts (d + 1/2) dt late, which is a negative damper Kd dt (d + 1/2): the rendered
    damping ratio is zeta - omega_n dt (d + 1/2) / 2 (first order in omega_n dt; for d = 0 its
    sign is Colgate and Schenkel's passivity condition Bd > Kd dt / 2 of a sampled spring).
    """

    omega_n_dt: float  # sqrt(Kd / Md) dt
    omega_n_dt_max: float
    damping_dt: float  # Bd dt / Md
    damping_dt_max: float
    damping_ratio: float  # zeta of the target
    rendered_damping_ratio: float  # zeta - omega_n dt (d + 1/2) / 2
    problems: tuple[str, ...]  # one sentence per bound exceeded; empty when renderable

    @property
    def renderable(self) -> bool:
        return not self.problems

    def as_metrics(self) -> dict:
        """The numbers and the flag, for a run's metrics (``"renderable": bool`` first)."""
        fields = asdict(self)
        fields["problems"] = list(self.problems)
        return {"renderable": self.renderable, **fields}


def renderability(
    Md: float, Bd: float, Kd: float, dt: float, delay_ticks: int = 0
) -> Renderability:
    """Checks the gains Md [kg] > 0, Bd [N s/m] >= 0, Kd [N/m] >= 0 at the control period
    dt [s] > 0 with readings ``delay_ticks`` old, against three bounds:

    - omega_n dt <= OMEGA_N_DT_MAX = 0.2: the hold and a one-tick delay take away
      0.75 omega_n dt <= 0.15 of damping ratio (the paper's lightest case has 0.177), and
      this first-order account stays within 0.03 of the exact discrete damping ratio;
    - Bd dt / Md <= DAMPING_DT_MAX = 0.25: the velocity loop alone, v+ = v - c v_prev with a
      one-tick delay, has real poles only for c <= 1/4 (unstable from c = 1; without delay
      v+ = (1 - c) v alternates in sign from c = 1): beyond it the damper chatters;
    - rendered damping ratio > 0: otherwise the sampled loop grows (unstable) whatever dt.
    """
    for name, value, low in (("Md", Md, 0.0), ("dt", dt, 0.0)):
        if not (np.isfinite(value) and value > low):
            raise ValueError(f"{name} must be finite and > 0, got {value}")
    for name, value in (("Bd", Bd), ("Kd", Kd)):
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"{name} must be finite and >= 0, got {value}")
    if int(delay_ticks) != delay_ticks or delay_ticks < 0:
        raise ValueError(f"delay_ticks must be an integer >= 0, got {delay_ticks}")
    # The three numbers in closed form.
    omega_n_dt = float(np.sqrt(Kd / Md) * dt)
    damping_dt = float(Bd * dt / Md)
    lost = Kd * dt * (delay_ticks + 0.5)  # [N s/m] negative damping of the held, delayed spring
    zeta = float(damping_ratio(Md, Bd, Kd))
    rendered = float((Bd - lost) / (2.0 * np.sqrt(Md * Kd))) if Kd > 0 else zeta
    # One sentence per bound exceeded.
    problems = []
    if omega_n_dt > OMEGA_N_DT_MAX:
        problems.append(
            f"omega_n*dt = sqrt(Kd/Md)*dt = {omega_n_dt:.3g} exceeds {OMEGA_N_DT_MAX} "
            f"(natural frequency {omega_n_dt / dt:.3g} rad/s at a {dt:g} s control period)"
        )
    if damping_dt > DAMPING_DT_MAX:
        problems.append(f"Bd/Md*dt = {damping_dt:.3g} exceeds {DAMPING_DT_MAX}")
    if rendered <= 0:
        problems.append(
            f"rendered damping ratio {rendered:.3g} <= 0: the held spring's Kd*dt*(d + 1/2) = "
            f"{lost:.3g} N s/m (d = {delay_ticks} ticks of delay) outweighs Bd = {Bd:g} N s/m"
        )
    return Renderability(
        omega_n_dt, OMEGA_N_DT_MAX, damping_dt, DAMPING_DT_MAX, zeta, rendered, tuple(problems)
    )


def damping_ratio(Md: float, Bd: float, Kd: float) -> float:
    """zeta = Bd / (2 sqrt(Md Kd)) of Md xdd + Bd xd + Kd x = 0 (inf for Kd = 0)."""
    return Bd / (2.0 * np.sqrt(Md * Kd)) if Kd > 0 else np.inf


def free_response(
    Md: float, Bd: float, Kd: float, x_start: float, v_start: float, t: np.ndarray
) -> np.ndarray:
    """x(t) [m] of Md xdd + Bd xd + Kd x = 0 from x(0) = x_start [m], xd(0) = v_start [m/s]
    (closed form).

    Md [kg] > 0, Bd [N s/m] >= 0, Kd [N/m] >= 0, not both Bd and Kd zero.
    """
    if not (Md > 0 and Bd >= 0 and Kd >= 0 and Bd + Kd > 0):
        raise ValueError("need Md > 0, Bd >= 0, Kd >= 0 and Bd + Kd > 0")
    t = np.asarray(t, dtype=float)
    disc = Bd * Bd - 4.0 * Md * Kd
    sigma = Bd / (2.0 * Md)
    if abs(disc) <= 1e-12 * Bd * Bd:  # critically damped
        return (x_start + (v_start + sigma * x_start) * t) * np.exp(-sigma * t)
    if disc < 0:  # underdamped
        wd = np.sqrt(-disc) / (2.0 * Md)
        return np.exp(-sigma * t) * (
            x_start * np.cos(wd * t) + (v_start + sigma * x_start) / wd * np.sin(wd * t)
        )
    r1, r2 = -sigma + np.sqrt(disc) / (2 * Md), -sigma - np.sqrt(disc) / (2 * Md)
    a = (v_start - r2 * x_start) / (r1 - r2)
    return a * np.exp(r1 * t) + (x_start - a) * np.exp(r2 * t)


def free_response_bound(Md: float, Bd: float, Kd: float, x_start: float, v_start: float) -> float:
    """Largest |x| [m] the free response from x_start [m], v_start [m/s] can reach (closed form).

    The target is passive: Md v^2 / 2 + Kd x^2 / 2 never grows, so |x| <= sqrt(x_start^2 +
    Md v_start^2 / Kd); for Kd = 0 the damper stops it within |x_start| + Md |v_start| / Bd.
    """
    if Kd > 0:
        return float(np.sqrt(x_start * x_start + Md * v_start * v_start / Kd))
    return float(abs(x_start) + Md * abs(v_start) / Bd) if Bd > 0 else np.inf


def overshoot(x: np.ndarray) -> float:
    """Largest excursion past 0, opposite to x[0], as a fraction of |x[0]|."""
    x = np.asarray(x, dtype=float)
    return max(0.0, float(np.max(-np.sign(x[0]) * x))) / abs(x[0])


def settling_time(t: np.ndarray, x: np.ndarray, band: float = SETTLING_BAND) -> float | None:
    """First time [s] after which |x| stays within band * |x[0]|; None if it never does in t."""
    outside = np.flatnonzero(np.abs(x) > band * abs(x[0]))
    if outside.size == 0:
        return float(t[0])
    last = outside[-1]
    return None if last + 1 >= len(t) else float(t[last + 1])


def rms_error(x: np.ndarray, reference: np.ndarray) -> float:
    """RMS of x - reference as a fraction of |reference[0]|."""
    x, reference = np.asarray(x, dtype=float), np.asarray(reference, dtype=float)
    return float(np.sqrt(np.mean((x - reference) ** 2))) / abs(reference[0])
