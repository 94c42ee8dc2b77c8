"""The passivity observer and controller of one side of the delayed link (telesar._core.
PassivityPort, telesar/passivity.hpp) on its own: its energy bookkeeping against the integral of
the power, a passive exchange left alone, an active one damped to what came in. In a bilateral
run (force reflection through a 500 ms round trip): tests/test_stability_map.py."""

from __future__ import annotations

import numpy as np
import pytest

from telesar import _core

DT = 1e-3  # [s]


def test_energy_in_and_out_are_the_power_split_by_its_sign():
    port = _core.PassivityPort(DT)
    rng = np.random.default_rng(0)
    F, V = rng.normal(size=(500, 3)), rng.normal(size=(500, 3))
    P = np.sum(F * V, axis=1)
    for f, v in zip(F, V, strict=True):
        out = port.step(f, v, E_in_other=1e9)  # plenty came in: no controller action
        np.testing.assert_array_equal(out, f)
    assert port.energy_in == pytest.approx(-P[P < 0].sum() * DT, rel=1e-12)
    assert port.energy_out == pytest.approx(P[P > 0].sum() * DT, rel=1e-12)
    assert port.dissipated == 0.0 and port.unbounded == 0.0


def test_a_passive_exchange_is_left_alone():
    """Side A pushes a spring-loaded proxy that side B lets go: B never gets more than A gave."""
    a, b = _core.PassivityPort(DT), _core.PassivityPort(DT)
    k = 500.0  # [N/m]
    x = 0.0
    for step in range(2000):
        t = step * DT
        v = 0.05 * np.cos(2 * np.pi * t)  # [m/s] A's motion, B follows it a little less
        x += v * DT
        f = np.array([k * x, 0.0, 0.0])
        a.step(-f, np.array([v, 0.0, 0.0]), b.energy_in)  # A works against the link
        out = b.step(f, np.array([0.5 * v, 0.0, 0.0]), a.energy_in)  # B takes half back
        np.testing.assert_array_equal(out, f)
    assert b.dissipated == 0.0 and b.energy_out <= a.energy_in


def test_an_active_link_is_damped_to_what_came_in():
    """A link that delivers power with nothing put in (an active element): the controller takes
    it out by damping, its output stays at the other side's input, the excess is dissipated."""
    port = _core.PassivityPort(DT)
    E_in_other = 0.0
    for step in range(1000):
        E_in_other = 1e-4 * step * DT  # [J] a trickle comes in from the other side
        V = np.array([0.1, -0.05, 0.02])  # [m/s]
        F_ch = 20.0 * V  # [N] a negative damper: P > 0 always
        out = port.step(F_ch, V, E_in_other)
        assert port.energy_out <= E_in_other + 1e-15
        assert port.alpha > 0 and np.all(np.abs(out) < np.abs(F_ch))
    P = F_ch @ V
    assert port.dissipated == pytest.approx(1000 * P * DT - port.energy_out, rel=1e-9)
    assert port.unbounded == 0.0 and port.observed(E_in_other) >= -1e-15


def test_an_admittance_port_stops_an_active_link_through_the_arms_dynamics():
    """A 0.5 kg mass on an active link (a negative damper, +5 N s/m) with nothing coming in:
    alone it runs away; with the controller's damping applied to the mass a tick late
    (admittance causality, the power measured) the link's true output stays bounded."""

    def energy_out(port) -> tuple[float, float]:
        m, c, v, out = 0.5, 5.0, 0.01, 0.0  # [kg], [N s/m], [m/s], [J]
        damping = 0.0  # [N s/m] the controller's, from the last tick
        for _ in range(3000):
            F_link = c * v  # [N] active: it pushes along the motion
            out += F_link * v * DT
            v += (F_link - damping * v) / m * DT
            if port is not None:
                port.step([F_link, 0, 0], [v, 0, 0], 0.0)
                damping = port.alpha
        return out, v

    alone, v_alone = energy_out(None)
    held, v_held = energy_out(_core.PassivityPort(DT, alpha_max=200.0, admittance=True))
    assert alone > 1.0 and v_alone > 1.0  # e^(c t / m) = e^30
    assert held < 1e-4 and abs(v_held) < 0.01  # [J], [m/s]


def test_below_v_min_nothing_is_dissipated_and_the_excess_is_counted():
    port = _core.PassivityPort(DT, v_min=1e-3)
    port.step([1.0, 0, 0], [1e-4, 0, 0], 0.0)
    assert port.alpha == 0.0 and port.unbounded == pytest.approx(1e-7)
    capped = _core.PassivityPort(DT, alpha_max=2.0)
    capped.step([10.0, 0, 0], [1.0, 0, 0], 0.0)
    assert capped.alpha == 2.0 and capped.unbounded == pytest.approx((10.0 - 2.0) * DT)


def test_bad_input_is_refused():
    for bad in ({"dt": 0.0}, {"dt": DT, "alpha_max": 0.0}, {"dt": DT, "v_min": float("nan")}):
        with pytest.raises(ValueError):
            _core.PassivityPort(**bad)
    port = _core.PassivityPort(DT)
    with pytest.raises(ValueError, match="F_ch"):
        port.step([np.nan, 0, 0], [0, 0, 0], 0.0)
    with pytest.raises(ValueError, match="shape"):
        port.step([0, 0], [0, 0, 0], 0.0)
    with pytest.raises(ValueError, match="E_in_other"):
        port.step([0, 0, 0], [0, 0, 0], np.inf)
