"""telesar.bilateral.stability against closed-form oracles, and on one short bilateral run."""

from __future__ import annotations

import numpy as np
import pytest

from telesar.bilateral.stability import (
    ENERGY_FLOOR,
    FORCE_AMPLITUDE,
    POSITION_AMPLITUDE,
    WINDOW,
    oscillation,
    port_energy,
    stable,
)

DT = 1e-3  # [s] the control period
M, K_E = 1.5, 1.5 * (2 * np.pi * 5.0) ** 2  # [kg], [N/m]: a 5 Hz mode against the environment
X0 = 1e-3  # [m] the environment spring's initial compression


def _along_x(a: np.ndarray) -> np.ndarray:
    """(n,) -> (n, 3) along the world's x."""
    return np.stack([a, np.zeros_like(a), np.zeros_like(a)], axis=1)


def _mode(sigma: float, duration: float = 4.0):
    """The rigid teleoperator (mass M, damping -2 M sigma: active for sigma > 0) released from X0
    against the spring K_E, the operator's hand off: m xdd - 2 m sigma xd + K_E x = 0, so
    x = X0 e^(sigma t) (cos wd t - sigma / wd sin wd t), v = -X0 w0^2 / wd e^(sigma t) sin wd t.
    Returns t, x, v, f_e (n, 3) and the energy into the two-port, 1/2 K_E (X0^2 - x^2) [J]."""
    t = np.arange(0.0, duration, DT)
    w0 = np.sqrt(K_E / M)
    wd = np.sqrt(w0**2 - sigma**2)
    x = X0 * np.exp(sigma * t) * (np.cos(wd * t) - sigma / wd * np.sin(wd * t))
    v = -X0 * w0**2 / wd * np.exp(sigma * t) * np.sin(wd * t)
    return t, _along_x(x), _along_x(v), _along_x(-K_E * x), 0.5 * K_E * (X0**2 - x**2)


def test_passive_drive_energy_is_the_stored_plus_dissipated():
    # The operator drives the tool (M, damping b) into the spring K_E from rest: x = A (1 - cos
    # w t); the two-port's E = 1/2 M v^2 + b A^2 w^2 (t/2 - sin(2 w t) / (4 w)) >= 0.
    A, w, b = 2e-3, 2 * np.pi * 2.0, 30.0
    t = np.arange(0.0, 2.0, DT)
    x, v, a = A * (1 - np.cos(w * t)), A * w * np.sin(w * t), A * w**2 * np.cos(w * t)
    fh, fe = M * a + b * v + K_E * x, -K_E * x
    E, generated = port_energy(t, _along_x(v), _along_x(fh), _along_x(v), _along_x(fe))
    exact = 0.5 * M * v**2 + b * A**2 * w**2 * (t / 2 - np.sin(2 * w * t) / (4 * w))
    assert np.abs(E - exact).max() < 1e-4 * exact.max()
    assert 0.0 <= generated < 1e-9


def test_negative_damping_generates_energy_and_grows():
    # sigma = 0.5 1/s: the envelope grows e-fold every 2 s.
    sigma = 0.5
    t, x, v, fe, exact = _mode(sigma)
    E, generated = port_energy(t, np.zeros_like(v), np.zeros_like(fe), v, fe)
    assert np.abs(E - exact).max() < 1e-3 * np.abs(exact).max()
    assert generated == pytest.approx(-exact.min(), rel=1e-3)
    assert generated > 100 * ENERGY_FLOOR
    o = oscillation(t, fe, WINDOW, FORCE_AMPLITUDE)
    assert o.growing and o.sustained
    assert o.growth_ratio == pytest.approx(np.exp(sigma * (o.centre[-1] - o.centre[0])), rel=0.05)
    s = stable(t, x, x, np.zeros_like(fe), fe, (0.0, t[-1]))
    assert not s.stable and s.passive is False
    assert any(r.startswith("active") for r in s.reasons)
    assert any("contact force oscillation growing" in r for r in s.reasons)


def test_decaying_oscillation_is_stable_and_passive():
    # Positive damping (sigma = -1.5 1/s): the spring's energy flows in and is dissipated.
    t, x, v, fe, exact = _mode(-1.5)
    E, generated = port_energy(t, np.zeros_like(v), np.zeros_like(fe), v, fe)
    assert np.abs(E - exact).max() < 1e-3 * exact.max()
    assert generated < 1e-9
    o = oscillation(t, fe, WINDOW, FORCE_AMPLITUDE)
    assert o.growth_ratio < 0.5 and not o.growing and not o.sustained
    s = stable(t, x, x, np.zeros_like(fe), fe, (0.0, t[-1]))
    assert s.stable and s.passive and s.reasons == ()


def test_sustained_limit_cycle_is_unstable():
    # The master circling the slave, 3 Hz and 1 mm: neither growing nor decaying.
    t = np.arange(0.0, 3.0, DT)
    xm = _along_x(1e-3 * np.sin(2 * np.pi * 3.0 * t))
    o = oscillation(t, xm, WINDOW, POSITION_AMPLITUDE)
    assert o.sustained and not o.growing
    assert o.growth_ratio == pytest.approx(1.0, abs=0.05)
    assert np.allclose(o.amplitude, 1e-3, rtol=0.05)
    zero = np.zeros_like(xm)
    s = stable(t, xm, zero, zero, zero, (0.0, t[-1]))
    assert not s.stable and s.passive
    assert s.reasons == (f"separation oscillation sustained, amplitude {o.amplitude[-1]:.3g}",)


def test_offset_and_drift_without_oscillation_are_stable():
    # A separation growing slowly from 2 to 3 mm while the operator holds 10 N on a still tool.
    t = np.arange(0.0, 3.0, DT)
    xs = np.zeros((len(t), 3))
    xm = _along_x(2e-3 + 1e-3 * t / t[-1])
    force = _along_x(np.full(len(t), 10.0))
    o = oscillation(t, xm - xs, WINDOW, POSITION_AMPLITUDE)
    assert o.amplitude.max() < 1e-12 and o.growth_ratio == pytest.approx(1.0)
    s = stable(t, xm, xs, force, -force, (0.0, t[-1]))
    assert s.stable and s.energy_generated_j == 0.0
    assert s.operator_energy_j == pytest.approx(10.0 * 1e-3)
    assert s.separation_max_m == pytest.approx(3e-3)


def test_bad_inputs_are_refused():
    t = np.arange(0.0, 3.0, DT)
    a = np.zeros((len(t), 3))
    with pytest.raises(ValueError, match="one shape"):
        port_energy(t, a, a, a, a[:, :2])
    with pytest.raises(ValueError, match="expected"):
        port_energy(t, a[1:], a, a, a)
    with pytest.raises(ValueError, match="non-finite"):
        port_energy(t, a, np.full_like(a, np.nan), a, a)
    with pytest.raises(ValueError, match="increasing"):
        port_energy(t[::-1], a, a, a, a)
    with pytest.raises(ValueError, match="t must be"):
        port_energy(a, a, a, a, a)
    with pytest.raises(ValueError, match="fewer than 3 windows"):
        oscillation(t, a, 2.0, 1.0)
    with pytest.raises(ValueError, match="threshold"):
        oscillation(t, a, WINDOW, 0.0)
    # A run that blew up is a verdict, not an error.
    s = stable(t, np.full_like(a, np.inf), a, a, a, (0.0, t[-1]))
    assert not s.stable and s.reasons == ("non-finite",)


def test_a_bilateral_run_into_the_wall_is_stable_and_passive():
    from telesar.bilateral.session import run

    # Up to the end of the hold (6.5 s of 9.5), judged over the hold: the operator still.
    log = run("wall", "impedance_bilateral", "realistic", stiffness=10e3, duration=6.5)
    s = stable(log.t, log.xm, log.xs, log.fh, log.fe, log.phases["hold"])
    assert s.stable and s.passive
    assert s.energy_generated_j < ENERGY_FLOOR < s.operator_energy_j
    assert np.abs(log.fe[:, 0]).max() > 5.0  # it did press the wall
