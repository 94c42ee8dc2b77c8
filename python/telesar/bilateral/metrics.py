"""What a bilateral run shows, as the teleoperation literature measures it (docs/bilateral.md).

All along the world's x (the scenarios' axis), from a :class:`telesar.bilateral.session.
BilateralLog`: position error between master and slave, steady force error while held,
perceived stiffness (slope of the operator's force over the master's position while pressing),
peak contact force, contact losses after the first touch, the operator's effort in free motion,
and the transmitted impedance Z_t = F_h / x_m of the chirp against |Z_ideal| = |Z_e + Md s^2 +
Bd s|, in dB. A metric that does not apply to the scenario is None. In every run: the rms of
the slave's elbow swivel against the operator's (the 7th DOF from the elbow sensor) after the
engagement (``ENGAGE_TIME``, over which the slave's yaw blends from its start).
"""

from __future__ import annotations

import numpy as np

from telesar.bilateral.control import GAINS
from telesar.bilateral.stability import stable
from telesar.sim.loop import stopped
from telesar.teleop.operator import DWELL
from telesar.teleop.session import ENGAGE_TIME

CONTACT_FORCE = 0.5  # [N] above this the tool is in contact
SETTLED = 1.0  # [s] into the hold before the steady force error is averaged
BANDS = 16  # log-spaced frequency bands of the transparency estimate
BAND = (0.1, 5.0)  # [Hz] the transparency's band (the issue's)
TAPER = 0.1  # fraction of the sweep's window cosine-tapered at each end (a Tukey window)
STILL_WINDOW = (1.0, 0.5)  # [s] the oscillation windows of a 2.5 s hold, of a 1-1.5 s stillness


def _window(log, phase: str, skip: float = 0.0) -> np.ndarray:
    start, end = log.phases[phase]
    return (log.t >= start + skip) & (log.t < end)


def _slope(x: np.ndarray, y: np.ndarray) -> float | None:
    return float(np.polyfit(x, y, 1)[0]) if len(x) >= 10 else None


def _tukey(n: int, fraction: float) -> np.ndarray:
    """A window of n samples, flat but for cosine ramps over ``fraction`` of it at each end."""
    ramp = max(int(fraction * n), 1)
    w = np.ones(n)
    w[:ramp] = w[-ramp:][::-1] = 0.5 * (1 - np.cos(np.pi * np.arange(ramp) / ramp))
    return w


def transparency(log, band: tuple[float, float] = BAND) -> dict:
    """Z_t(jw) = F_h / x_m over the sweep, from the ratio of their Fourier transforms averaged in
    ``BANDS`` log-spaced bands of ``band`` [Hz] (cross- over auto-spectrum per band): the bands'
    centre frequencies [Hz], |Z_t| and |Z_ideal| [N/m] and |Z_e| [N/m], in arrays."""
    w = _window(log, "sweep")
    x = log.xm[w, 0] - log.xm[w, 0].mean()
    f = log.fh[w, 0] - log.fh[w, 0].mean()
    taper = _tukey(len(x), TAPER)
    X, F = np.fft.rfft(x * taper), np.fft.rfft(f * taper)
    freq = np.fft.rfftfreq(len(x), log.t[1] - log.t[0])
    edges = np.geomspace(band[0], band[1], BANDS + 1)
    centre, Zt = [], []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        k = (freq >= lo) & (freq < hi)
        centre.append(np.sqrt(lo * hi))
        Zt.append(np.abs(np.sum(F[k] * np.conj(X[k])) / np.sum(np.abs(X[k]) ** 2)))
    centre = np.array(centre)
    s = 2j * np.pi * centre
    k_e, b_e = log.env_stiffness, log.env_damping
    Ze = k_e + b_e * s
    ideal = Ze + GAINS["Md"] * s**2 + GAINS["Bd"] * s
    return {"f_hz": centre, "Zt": np.array(Zt), "Z_ideal": np.abs(ideal), "Z_e": np.abs(Ze)}


def _db(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return 20.0 * np.log10(a / b)


def _stopped_by(safety: dict) -> str | None:
    """'side: fault at t s' for each side whose supervisor stopped the run, or None."""
    stops = [f"{side}: {what}" for side, summary in safety.items() if (what := stopped(summary))]
    return "; ".join(stops) or None


def metrics(log, scenario: str, architecture: str, profile: str) -> dict:
    """The row of ``bilateral_metrics.json`` for one run."""
    d = np.linalg.norm(log.xm - log.xs, axis=1)
    engaged = log.t >= ENGAGE_TIME
    swivel_error = log.slave_swivel[engaged] - log.operator_swivel[engaged]  # [rad]
    row = {
        "architecture": architecture, "profile": profile, "scenario": scenario,
        "env_stiffness_n_per_m": log.env_stiffness,
        "position_error_max_m": float(d.max()),
        "position_error_rms_m": float(np.sqrt(np.mean(d**2))),
        "force_error_steady_rel": None, "perceived_stiffness_n_per_m": None,
        "peak_contact_force_n": None, "contact_losses": None,
        "operator_effort_free_rms_n": None, "transparency_db_max_dev": None,
        "transparency_db_max_dev_env_1hz": None,
        "swivel_error_rms_deg": float(np.degrees(np.sqrt(np.mean(swivel_error**2)))),
        "stable": None, "energy_generated_j": None,
        # The supervisors every torque passed: a run they stopped compares a braked arm.
        "stopped_by": _stopped_by(log.safety),
    }  # fmt: skip
    # Stability and passivity (telesar.bilateral.stability), judged where the operator holds
    # still: the hold, the pressed second before the sweep, the last dwell.
    # In contact the separation is judged along the surface's normal (x), in free space in full.
    axes = (0,) if scenario in ("wall", "soft", "chirp") else (0, 1, 2)
    if scenario in ("wall", "soft"):
        segment, window = log.phases["hold"], STILL_WINDOW[0]
    elif scenario == "chirp":
        segment, window = (log.phases["press"][1], log.phases["sweep"][0]), STILL_WINDOW[1]
    else:
        segment, window = (log.t[-1] - DWELL, log.t[-1]), STILL_WINDOW[1]
    # Passivity is reported (energy_generated_j), not part of "stable": the unilateral system
    # puts energy into what it presses (the operator feels nothing) and still rests.
    verdict = stable(log.t, log.xm, log.xs, log.fh, log.fe, segment, window=window,
                     energy_rel=None, axes=axes)  # fmt: skip
    # A run a supervisor stopped is not stable: its judged segment may hold a braked arm.
    row["stable"] = verdict.stable and row["stopped_by"] is None
    row["energy_generated_j"] = verdict.energy_generated_j
    fe, fh = log.fe[:, 0], log.fh[:, 0]
    if scenario == "free":
        row["operator_effort_free_rms_n"] = float(np.sqrt(np.mean(np.sum(log.fh**2, axis=1))))
    if scenario in ("free", "elbow"):  # no contact
        return row
    row["peak_contact_force_n"] = float(np.abs(log.fe).max())
    touching = np.abs(fe) > CONTACT_FORCE
    if scenario in ("wall", "soft"):
        held = _window(log, "hold", SETTLED)
        pressed = abs(fe[held].mean())  # [N] zero where the slave never reached the wall
        row["force_error_steady_rel"] = (float(abs(fh[held].mean() + fe[held].mean()) / pressed)
                                         if pressed > 0 else None)  # fmt: skip
        pressing = _window(log, "press") & touching
        row["perceived_stiffness_n_per_m"] = _slope(log.xm[pressing, 0], fh[pressing])
        # Losses: contact ending after the first touch, before the release begins.
        before = log.t < log.phases["release"][0]
        first = int(np.argmax(touching)) if touching.any() else len(touching)
        span = touching[first:][before[first:]]
        row["contact_losses"] = int(np.sum(span[:-1] & ~span[1:]))
    else:  # chirp
        z = transparency(log)
        row["transparency_db_max_dev"] = float(np.abs(_db(z["Zt"], z["Z_ideal"])).max())
        low = z["f_hz"] <= 1.0
        row["transparency_db_max_dev_env_1hz"] = float(
            np.abs(_db(z["Zt"][low], z["Z_e"][low])).max()
        )
    return row
