"""Theory of the target impedance (telesar.analysis) against numerical integration and formulas."""

from __future__ import annotations

import numpy as np
import pytest

from telesar import analysis


def _integrate(Md, Bd, Kd, x0, v0, t):
    """Md xdd + Bd xd + Kd x = 0 by the matrix exponential of the state matrix."""
    A = np.array([[0.0, 1.0], [-Kd / Md, -Bd / Md]])
    w, V = np.linalg.eig(A)
    if abs(w[0] - w[1]) < 1e-9:  # repeated root: fall back to fine RK4
        state, out, dt = np.array([x0, v0]), [], t[1] - t[0]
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
    c = np.linalg.solve(V, [x0, v0])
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
    for x0, v0 in [(0.03, 0.0), (-0.02, 0.1), (0.0, -0.2)]:
        np.testing.assert_allclose(
            analysis.free_response(Md, Bd, Kd, x0, v0, t),
            _integrate(Md, Bd, Kd, x0, v0, t),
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
