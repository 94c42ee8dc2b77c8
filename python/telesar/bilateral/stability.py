"""Is a bilateral run stable, and is its teleoperator passive? Functions on plain arrays (one
world frame, SI units), for a :class:`telesar.bilateral.session.BilateralLog` or any other run.

- :func:`port_energy`: the energy that flowed into the two-port teleoperator through its two
  ports (Hannaford and Ryu 2002, the time-domain passivity observer), and the most by which its
  output ever exceeded its input (``energy_generated_j``: ~0 passive, > 0 active).
- :func:`oscillation`: the envelope of a signal over successive windows: its growth ratio and
  whether an oscillation above a threshold remains in the last window.
- :func:`stable`: both, with the master-slave separation, into a verdict and its reasons.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SEPARATION = 0.05  # [m] a master-slave separation beyond this diverged
WINDOW = 1.0  # [s] envelope window: >= 2 cycles from 2 Hz (Md = 1.5 kg on 0.5 kN/m: 2.9 Hz)
GROWTH = 1.5  # envelope ratio over the segment read as growth: 5x the estimate's error (< 10 %)
TREND = 2  # degree of the polynomial removed per window: a settling's curvature is not a cycle
STILL = 0.1  # fraction of the threshold below which an envelope is still (its ratio is noise)
POSITION_AMPLITUDE = 0.25e-3  # [m] 1 count of the master's encoder at the handle (models README)
FORCE_AMPLITUDE = 0.5  # [N] 5 % of the 10 N press: the steady force error bound
ENERGY_REL = 0.1  # energy generated allowed per operator input: beyond the forces' error (a few %)
ENERGY_FLOOR = 1e-4  # [J] and at least: 10 N over 10 um (a passive run's error: 6 uJ)


def _checked(t: np.ndarray, *arrays: np.ndarray, finite: bool = True) -> tuple[np.ndarray, ...]:
    """t (n,) finite, strictly increasing, n >= 2; each array (n,) or (n, d), finite unless
    ``finite`` is False."""
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or len(t) < 2:
        raise ValueError(f"t must be (n,) with n >= 2, got shape {t.shape}")
    out = [t]
    for a in arrays:
        a = np.asarray(a, dtype=float)
        if a.ndim not in (1, 2) or a.shape[0] != len(t):
            raise ValueError(f"expected ({len(t)},) or ({len(t)}, d), got shape {a.shape}")
        out.append(a)
    for a in out if finite else out[:1]:
        if not np.all(np.isfinite(a)):
            raise ValueError("non-finite values (a diverged run?)")
    if not np.all(np.diff(t) > 0):
        raise ValueError("t must be strictly increasing")
    return tuple(out)


def port_energy(t: np.ndarray, v_h: np.ndarray, f_h: np.ndarray, v_e: np.ndarray,
                f_e: np.ndarray) -> tuple[np.ndarray, float]:  # fmt: skip
    """E(t) = int_0^t (f_h . v_h + f_e . v_e) dt [J], (n,), by the trapezoid: the energy into
    the two-port, power into it positive. ``f_h`` (n, 3) [N] the operator's force on the handle,
    ``v_h`` (n, 3) [m/s] the handle's velocity; ``f_e`` the environment's force on the tool,
    ``v_e`` the tool's velocity (f_e . v_e is what the environment puts into the slave). A
    two-port at rest at t[0] is passive iff E(t) >= 0 for all t; ``energy_generated_j`` =
    max_t(-E(t)) >= 0 (E(t[0]) = 0) is the most its output ever exceeded its input: ~0 passive
    (the integration's error), > 0 active."""
    t, v_h, f_h, v_e, f_e = _checked(t, v_h, f_h, v_e, f_e)
    if not (v_h.shape == f_h.shape == v_e.shape == f_e.shape):
        raise ValueError("v_h, f_h, v_e, f_e must have one shape")
    power = (f_h * v_h + f_e * v_e).reshape(len(t), -1).sum(axis=1)  # [W]
    E = np.concatenate(([0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))))
    return E, float(np.max(-E))


def run_energy(t: np.ndarray, xm: np.ndarray, fh: np.ndarray, xs: np.ndarray,
               fe: np.ndarray) -> tuple[np.ndarray, float]:  # fmt: skip
    """:func:`port_energy` of a run's positions: the handle's ``xm`` and the tool's ``xs`` (n, 3)
    [m], their velocities np.gradient of them over ``t`` (n,) [s]."""
    vm, vs = np.gradient(xm, t, axis=0), np.gradient(xs, t, axis=0)
    return port_energy(t, vm, fh, vs, fe)


@dataclass(frozen=True)
class Oscillation:
    """The envelope ``amplitude`` (w,) [x's unit] of w windows ending at ``centre`` (w,) [s],
    the fitted envelope ratio last/first window, and the verdicts."""

    centre: np.ndarray
    amplitude: np.ndarray
    growth_ratio: float
    growing: bool  # the envelope grew by more than GROWTH over the segment
    sustained: bool  # the last window's amplitude is above the threshold


def oscillation(t: np.ndarray, x: np.ndarray, window: float, threshold: float,
                growth: float = GROWTH) -> Oscillation:  # fmt: skip
    """Growing or sustained oscillation of ``x`` (n,) or (n, d) over the times ``t`` (n,) [s].

    Windows of ``window`` [s], half-overlapping, end at t[-1] (at least 3 fit). In each, a
    polynomial of degree TREND is fitted and removed: an offset, a slow drift or a settling's
    curvature (the operator pressing, a steady separation, the slave coming to rest after an
    elbow swing) leaves nothing, an oscillation of >= 2 cycles per window keeps most of its
    amplitude (tests/test_stability.py); sqrt(2) x the residual's rms norm is a sinusoid's.
    A line fitted to the log of that envelope over the windows' centres is the exponential a
    linear instability grows or a damped mode decays with (amplitudes below STILL x
    ``threshold`` raised to it: a still signal's ratio is noise): ``growth_ratio`` is the fit's
    last/first window ratio, ``growing`` if above ``growth``; ``sustained`` if the last window's
    amplitude is above ``threshold`` [x's unit]."""
    t, x = _checked(t, x)
    if not (np.isfinite(window) and window > 0 and np.isfinite(threshold) and threshold > 0):
        raise ValueError("window [s] and threshold must be finite and > 0")
    x = x.reshape(len(t), -1)
    # n samples every dt span n dt (the last one's period included).
    count = int(np.floor(2 * (t[-1] - t[0] + np.median(np.diff(t))) / window + 1e-9)) - 1
    if count < 3:
        raise ValueError(f"{t[-1] - t[0]:.3g} s hold fewer than 3 windows of {window} s")
    # Each window: the residual about its best straight line.
    ends = t[-1] - 0.5 * window * np.arange(count)[::-1]
    centre, amplitude = ends - window / 2, np.zeros(count)
    for i, end in enumerate(ends):
        k = (t >= end - window - 1e-9 * window) & (t <= end)
        if k.sum() < 4:
            raise ValueError(f"fewer than 4 samples in a window of {window} s")
        A = np.stack([(t[k] - centre[i]) ** p for p in range(TREND + 1)], axis=1)
        residual = x[k] - A @ np.linalg.lstsq(A, x[k], rcond=None)[0]
        amplitude[i] = np.sqrt(2.0 * np.mean(np.sum(residual**2, axis=1)))
    # The envelope's exponential fit.
    rate = np.polyfit(centre, np.log(np.maximum(amplitude, STILL * threshold)), 1)[0]
    ratio = float(np.exp(rate * (centre[-1] - centre[0])))
    return Oscillation(centre, amplitude, ratio, ratio > growth, amplitude[-1] > threshold)


@dataclass(frozen=True)
class Stability:
    """The verdict, its ``reasons`` (empty when stable), and what it was judged on."""

    stable: bool
    reasons: tuple[str, ...]
    passive: bool | None  # energy generated within the tolerance (None: not judged)
    energy_generated_j: float | None
    operator_energy_j: float | None  # int max(f_h . v_h, 0) dt: what the operator put in
    separation_max_m: float | None
    separation: Oscillation | None  # of xm - xs over the segment
    force: Oscillation | None  # of fe over the segment


def stable(t: np.ndarray, xm: np.ndarray, xs: np.ndarray, fh: np.ndarray, fe: np.ndarray,
           segment: tuple[float, float], window: float = WINDOW,
           energy_rel: float | None = ENERGY_REL, position_amplitude: float = POSITION_AMPLITUDE,
           force_amplitude: float = FORCE_AMPLITUDE,
           axes: tuple[int, ...] = (0, 1, 2)) -> Stability:  # fmt: skip
    """A run is stable if finite, its separation |xm - xs| stays below SEPARATION, neither the
    separation nor the contact force oscillates (growing, or above ``position_amplitude`` [m] /
    ``force_amplitude`` [N] in its last window) over ``segment`` (start, end) [s] (a phase where the
    operator holds still, e.g. the wall's "hold": the operator's own motion is not judged), and
    the energy generated is below max(``energy_rel`` x the operator's input, ENERGY_FLOOR) (a
    passivity test; None: not applied, the energy still reported). ``t`` (n,) [s]; ``xm``, ``xs``
    (n, 3) [m] the handle's and the tool's positions; ``fh``, ``fe`` (n, 3) [N] as in
    :func:`port_energy`. Velocities are np.gradient of the positions. ``axes``: the world axes
    whose separation is judged for oscillation (a contact's normal alone: the tool may slide
    along a frictionless surface, a drift, not the force loop's cycle)."""
    t, xm, xs, fh, fe = _checked(t, xm, xs, fh, fe, finite=False)
    if not all(np.all(np.isfinite(a)) for a in (xm, xs, fh, fe)):
        return Stability(False, ("non-finite",), None, None, None, None, None, None)
    # Passivity of the two-port.
    vm, vs = np.gradient(xm, t, axis=0), np.gradient(xs, t, axis=0)
    _, generated = port_energy(t, vm, fh, vs, fe)
    p_h = np.maximum(np.sum(fh * vm, axis=1), 0.0)
    operator = float(np.sum(0.5 * (p_h[1:] + p_h[:-1]) * np.diff(t)))
    reasons = []
    passive = None if energy_rel is None else generated <= max(energy_rel * operator, ENERGY_FLOOR)
    if passive is False:
        reasons.append(f"active: generated {generated:.3g} J, the operator put in {operator:.3g}")
    # The separation's size, and oscillation over the segment.
    d = np.linalg.norm(xm - xs, axis=1)
    if d.max() >= SEPARATION:
        reasons.append(f"diverged: separation {d.max():.3g} m")
    k = (t >= segment[0]) & (t <= segment[1])
    sep = oscillation(t[k], (xm - xs)[k][:, list(axes)], window, position_amplitude)
    force = oscillation(t[k], fe[k], window, force_amplitude)
    for name, o in (("separation", sep), ("contact force", force)):
        if o.growing:
            reasons.append(f"{name} oscillation growing x{o.growth_ratio:.3g}")
        if o.sustained:
            reasons.append(f"{name} oscillation sustained, amplitude {o.amplitude[-1]:.3g}")
    return Stability(not reasons, tuple(reasons), passive, generated, operator, float(d.max()), sep,
                     force)  # fmt: skip
