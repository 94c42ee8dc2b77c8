"""Theory of the target impedance and the metrics that compare a measured response with it."""

from __future__ import annotations

import numpy as np

SETTLING_BAND = 0.02  # settled once |x| stays within 2 % of the initial displacement


def damping_ratio(Md: float, Bd: float, Kd: float) -> float:
    """zeta = Bd / (2 sqrt(Md Kd)) of Md xdd + Bd xd + Kd x = 0 (inf for Kd = 0)."""
    return Bd / (2.0 * np.sqrt(Md * Kd)) if Kd > 0 else np.inf


def free_response(
    Md: float, Bd: float, Kd: float, x0: float, v0: float, t: np.ndarray
) -> np.ndarray:
    """x(t) [m] of Md xdd + Bd xd + Kd x = 0 from x(0) = x0 [m], xd(0) = v0 [m/s] (closed form).

    Md [kg] > 0, Bd [N s/m] >= 0, Kd [N/m] >= 0, not both Bd and Kd zero.
    """
    if not (Md > 0 and Bd >= 0 and Kd >= 0 and Bd + Kd > 0):
        raise ValueError("need Md > 0, Bd >= 0, Kd >= 0 and Bd + Kd > 0")
    t = np.asarray(t, dtype=float)
    disc = Bd * Bd - 4.0 * Md * Kd
    sigma = Bd / (2.0 * Md)
    if abs(disc) <= 1e-12 * Bd * Bd:  # critically damped
        return (x0 + (v0 + sigma * x0) * t) * np.exp(-sigma * t)
    if disc < 0:  # underdamped
        wd = np.sqrt(-disc) / (2.0 * Md)
        return np.exp(-sigma * t) * (x0 * np.cos(wd * t) + (v0 + sigma * x0) / wd * np.sin(wd * t))
    r1, r2 = -sigma + np.sqrt(disc) / (2 * Md), -sigma - np.sqrt(disc) / (2 * Md)
    a = (v0 - r2 * x0) / (r1 - r2)
    return a * np.exp(r1 * t) + (x0 - a) * np.exp(r2 * t)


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
