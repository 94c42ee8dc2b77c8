"""Theory of the target impedance (telesar.analysis) against numerical integration and formulas."""

from __future__ import annotations

import numpy as np
import pytest

from telesar import analysis


def _integrate(Md, Bd, Kd, x_start, v_start, t):
    """Md xdd + Bd xd + Kd x = 0 by the matrix exponential of the state matrix."""
    A = np.array([[0.0, 1.0], [-Kd / Md, -Bd / Md]])
    w, V = np.linalg.eig(A)
    if abs(w[0] - w[1]) < 1e-9:  # repeated root: fall back to fine RK4
        state, out, dt = np.array([x_start, v_start]), [], t[1] - t[0]
        for _ in t:
            out.append(state[0])
            for _ in range(20):
                h = dt / 20
                k1 = A @ state
                k2 = A @ (state + h / 2 * k1)
                k3 = A @ (state + h / 2 * k2)
                k4 = A @ (state + h * k3)
                state = state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return np.array(out)
    c = np.linalg.solve(V, [x_start, v_start])
    return np.real((V[0] * c) @ np.exp(np.outer(w, t)))


@pytest.mark.parametrize(
    ("Md", "Bd", "Kd"),
    [
        (1.5, 7.5, 300.0),
        (1.5, 30.0, 300.0),
        (1.5, 2 * np.sqrt(450.0), 300.0),
        (1.5, 80.0, 300.0),
        (1.5, 30.0, 0.0),
    ],
)
def test_free_response_matches_integration(Md, Bd, Kd):
    t = np.linspace(0.0, 2.0, 2001)
    for x_start, v_start in [(0.03, 0.0), (-0.02, 0.1), (0.0, -0.2)]:
        np.testing.assert_allclose(
            analysis.free_response(Md, Bd, Kd, x_start, v_start, t),
            _integrate(Md, Bd, Kd, x_start, v_start, t),
            atol=1e-9,
        )


def test_overshoot_of_the_papers_cases():
    t = np.linspace(0.0, 2.0, 20001)
    for Bd, expected in [(7.5, 0.569), (30.0, 0.0432)]:
        zeta = analysis.damping_ratio(1.5, Bd, 300.0)
        formula = np.exp(-np.pi * zeta / np.sqrt(1 - zeta**2))
        x = analysis.free_response(1.5, Bd, 300.0, 0.03, 0.0, t)
        assert analysis.overshoot(x) == pytest.approx(formula, abs=1e-6)
        assert formula == pytest.approx(expected, abs=1e-3)


def test_settling_time_and_rms():
    t = np.linspace(0.0, 2.0, 2001)
    x = analysis.free_response(1.5, 30.0, 300.0, 0.03, 0.0, t)
    ts = analysis.settling_time(t, x)
    assert np.all(np.abs(x[t >= ts]) <= 0.02 * 0.03) and abs(x[t < ts][-1]) > 0.02 * 0.03
    assert analysis.settling_time(t, np.full_like(t, 0.03)) is None
    assert analysis.rms_error(x, x) == 0.0
    assert analysis.rms_error(x + 0.0003, x) == pytest.approx(0.01)
    with pytest.raises(ValueError):
        analysis.free_response(0.0, 1.0, 1.0, 0.0, 0.0, t)


def _discrete_damping_ratio(Md, Bd, Kd, dt, delay):
    """Damping ratio of the dominant pole of the exact sampled loop: a double integrator under
    a held acceleration -(Kd x + Bd v) / Md computed from the state ``delay`` ticks old."""
    n = 2 + 2 * delay
    A = np.zeros((n, n))
    A[:2, :2] = [[1.0, dt], [0.0, 1.0]]
    A[:2, 2 * delay : 2 * delay + 2] += np.outer([dt * dt / 2, dt], [-Kd / Md, -Bd / Md])
    for k in range(delay):
        A[2 + 2 * k : 4 + 2 * k, 2 * k : 2 * k + 2] = np.eye(2)
    z = np.linalg.eigvals(A)
    s = np.log(z[np.argmax(np.abs(z))].astype(complex)) / dt
    return -s.real / abs(s)


@pytest.mark.parametrize("delay", [0, 1])
@pytest.mark.parametrize(("Md", "Bd", "Kd"), [(1.5, 7.5, 300.0), (1.5, 1.0, 1e4), (1.5, 60.0, 1e5)])
def test_rendered_damping_ratio_matches_the_sampled_loop(Md, Bd, Kd, delay):
    rendered = analysis.renderability(Md, Bd, Kd, 1e-3, delay).rendered_damping_ratio
    assert rendered == pytest.approx(_discrete_damping_ratio(Md, Bd, Kd, 1e-3, delay), abs=0.012)


def test_papers_gains_are_renderable_at_1khz():
    for Bd in (7.5, 30.0):
        r = analysis.renderability(1.5, Bd, 300.0, 1e-3, delay_ticks=1)
        assert r.renderable and r.problems == ()
        assert r.omega_n_dt == pytest.approx(np.sqrt(200.0) * 1e-3)
        assert r.as_metrics()["renderable"] is True


def test_unrenderable_gains_of_the_issue():
    # Kd 1e5 with Bd 1: too stiff for 1 kHz, and the held spring outweighs the damper.
    stiff = analysis.renderability(1.5, 1.0, 1e5, 1e-3)
    assert not stiff.renderable and len(stiff.problems) == 2
    assert stiff.omega_n_dt == pytest.approx(0.258, abs=1e-3)
    assert "omega_n*dt = sqrt(Kd/Md)*dt = 0.258 exceeds 0.2" in stiff.problems[0]
    assert "rendered damping ratio -0.0633 <= 0" in stiff.problems[1]
    assert _discrete_damping_ratio(1.5, 1.0, 1e5, 1e-3, 0) < 0  # the sampled loop grows
    # Md 1e-3: the damping term alone is 30 per tick.
    light = analysis.renderability(1e-3, 30.0, 300.0, 1e-3)
    assert light.damping_dt == pytest.approx(30.0)
    assert "Bd/Md*dt = 30 exceeds 0.25" in light.problems[1]
    metrics = light.as_metrics()
    assert metrics["renderable"] is False and metrics["damping_dt_max"] == 0.25
    with pytest.raises(ValueError, match="Md must be finite and > 0, got 0.0"):
        analysis.renderability(0.0, 1.0, 1.0, 1e-3)
    with pytest.raises(ValueError, match="Kd must be finite and >= 0, got nan"):
        analysis.renderability(1.0, 1.0, float("nan"), 1e-3)
    with pytest.raises(ValueError, match="delay_ticks must be an integer >= 0, got 0.5"):
        analysis.renderability(1.0, 1.0, 1.0, 1e-3, 0.5)


def test_free_response_stays_within_its_energy_bound():
    t = np.linspace(0.0, 3.0, 30001)
    for Md, Bd, Kd, x_start, v_start in [(1.5, 7.5, 300.0, 0.03, 0.2), (1.5, 30.0, 0.0, 0.01, 0.3)]:
        peak = np.abs(analysis.free_response(Md, Bd, Kd, x_start, v_start, t)).max()
        bound = analysis.free_response_bound(Md, Bd, Kd, x_start, v_start)
        assert peak <= bound + 1e-12 and peak > 0.5 * bound
