"""The passivity observer and controller of one side of the delayed link (telesar._core.
PassivityPort, telesar/passivity.hpp) on its own: its energy bookkeeping against the integral of
the power, a passive exchange left alone, an active one damped to what came in. In a bilateral
run (force reflection through a 500 ms round trip): tests/test_stability_map.py and, on the
soft object, the test at the end. The slave's position-modulating controller
(telesar._core.PassiveReference) beside it."""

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
    for bad in ({"band": -1e-4}, {"reserve": -1.0}, {"scale_energy": 0.0}, {"scale_tau": np.nan}):
        with pytest.raises(ValueError):
            _core.PassivityPort(DT, **bad)
    with pytest.raises(ValueError, match="p_m"):
        _core.PassiveReference(DT).step([np.nan, 0, 0], np.zeros(3), np.zeros(3), np.zeros(3), 0.0)
    for bad in ({"stiffness": 0.0}, {"energy_ref": -1.0}, {"drift_gain": np.inf}):
        with pytest.raises(ValueError):
            _core.PassiveReference(DT, **bad)


def test_the_band_ignores_noise_and_counts_a_flow():
    """A still arm's noise moves the net energy back and forth: the classic split counts it as
    flow both ways (the observers leak), the dead band does not; a steady flow counts in full
    (less the band's half width)."""
    rng = np.random.default_rng(1)
    F = np.array([7.0, 0.0, 0.0])  # [N] held against a contact
    x = rng.normal(0.0, 1e-6, size=(2001, 3))  # [m] the position's noise (encoders, 1 um)
    V = np.diff(x, axis=0) / DT  # [m/s] the velocity estimate's: its integral stays bounded
    classic, banded = _core.PassivityPort(DT), _core.PassivityPort(DT, band=1e-4)
    for v in V:
        classic.step(F, v, 1e9), banded.step(F, v, 1e9)
    net = -np.sum(V @ F) * DT  # [J] what really flowed in
    assert classic.energy_in - classic.energy_out == pytest.approx(net, abs=1e-12)
    assert classic.energy_out > 1e-3  # [J] counted out over 2 s of noise
    assert banded.energy_in + banded.energy_out < 1e-4  # the noise's net moves stay in the band
    steady = _core.PassivityPort(DT, band=1e-4)
    for _ in range(1000):  # 7 N against 10 mm/s for 1 s: 70 mJ in
        steady.step(-F, np.array([0.01, 0.0, 0.0]), 0.0)
    assert steady.energy_in == pytest.approx(0.07 - 0.5e-4, rel=1e-9)


def test_a_surplus_beyond_the_reserve_is_handed_back():
    port = _core.PassivityPort(DT, reserve=0.01)
    for E_other in np.linspace(0.0, 0.05, 100):  # the other side's input grows to 50 mJ
        port.step(np.zeros(3), np.zeros(3), E_other)
    assert port.budget == pytest.approx(0.01) and port.returned == pytest.approx(0.04)
    assert port.energy_in == pytest.approx(0.04)  # sent back: the other side's to spend
    port.step(np.zeros(3), np.zeros(3), 0.02)  # a stale packet lowers nothing
    assert port.budget == pytest.approx(0.01)


def test_a_port_in_deficit_keeps_what_enters_until_it_is_paid():
    """An output it could not take out (too slow to damp) is paid back first from what enters
    at the port; only the rest is sent, so the total out stays bounded by the total in."""
    port = _core.PassivityPort(DT, admittance=True, v_min=1.0)  # nothing can be damped
    for _ in range(100):  # 10 N along 1 mm/s for 0.1 s: 1 mJ out, none received
        port.step([10.0, 0, 0], [1e-3, 0, 0], 0.0)
    assert port.energy_out == pytest.approx(1e-3) and port.budget == pytest.approx(-1e-3)
    for _ in range(60):  # 0.6 mJ back in: kept for the deficit, nothing sent
        port.step([-10.0, 0, 0], [1e-3, 0, 0], 0.0)
    assert port.energy_in == 0.0 and port.credited == pytest.approx(0.6e-3)
    assert port.budget == pytest.approx(-0.4e-3)
    for _ in range(60):  # 0.6 mJ more: 0.4 mJ pays the rest, 0.2 mJ is sent
        port.step([-10.0, 0, 0], [1e-3, 0, 0], 0.0)
    assert port.credited == pytest.approx(1e-3) and port.energy_in == pytest.approx(0.2e-3)
    assert port.budget == pytest.approx(0.0, abs=1e-12)


def test_a_rendered_force_fades_as_the_budget_runs_out():
    port = _core.PassivityPort(DT, admittance=True, scale_energy=1e-3, scale_tau=0.0)
    F, along, against = np.array([-5.0, 0, 0]), np.array([-0.01, 0, 0]), np.array([0.01, 0, 0])
    port.step(np.zeros(3), np.zeros(3), 0.5e-3)  # half the scale's budget received
    np.testing.assert_allclose(port.scale_force(F, along), 0.5 * F)  # works along the motion
    np.testing.assert_array_equal(port.scale_force(F, against), F)  # the operator pushes into it
    port.step(np.zeros(3), np.zeros(3), 5e-3)
    np.testing.assert_array_equal(port.scale_force(F, along), F)
    with pytest.raises(ValueError, match="F must be finite"):
        port.scale_force([np.nan, 0, 0], along)


def test_the_reference_pushes_only_as_far_as_the_budget_pays():
    """A master 20 mm into a contact at once: the follower's reference goes in only while the
    committed work is paid; in free space it follows, and the drift is given back there."""
    K, F = 1500.0, np.array([5.0, 0.0, 0.0])  # [N/m]; [N] the contact's force out of it (+x)
    p_m = np.array([-0.02, 0.0, 0.0])  # [m] the master, pushing along -x
    ref = _core.PassiveReference(DT, stiffness=K, energy_ref=1e-3, drift_gain=5.0)
    ref.step(np.zeros(3), np.zeros(3), F, np.zeros(3), 0.0)  # started at the master's 0
    for _ in range(100):
        ref.step(p_m, np.zeros(3), F, np.zeros(3), 0.0)  # nothing to spend
    np.testing.assert_array_equal(ref.position, np.zeros(3))
    assert ref.drift[0] == pytest.approx(-0.02) and ref.scale == 0.0
    for _ in range(100):  # a budget: in until the spring's committed work is what it holds
        ref.step(p_m, np.zeros(3), F, np.zeros(3), 2e-3)
    e = -ref.position[0]
    assert 0 < e < 0.02 and e * (K * e - 5.0) == pytest.approx(2e-3, rel=0.05)
    for _ in range(2000):  # free space: the drift given back at 5 1/s
        ref.step(p_m, np.zeros(3), np.zeros(3), np.zeros(3), 0.0)
    assert np.linalg.norm(ref.drift) < 1e-6


def test_a_reference_in_deficit_backs_out_of_the_contact():
    """A port in deficit: the reference backs out toward the tool at the drift gain by the
    distance that would pay it (-E_obs / |F|), never past the tool; the push stays held."""
    K, F = 1500.0, np.array([5.0, 0.0, 0.0])  # [N/m]; [N] the contact's force out of it (+x)
    p_m, p_s = np.array([-0.02, 0.0, 0.0]), np.array([-0.001, 0.0, 0.0])  # [m]
    ref = _core.PassiveReference(DT, stiffness=K, energy_ref=1e-3, drift_gain=5.0)
    ref.step(p_m, np.zeros(3), F, p_s, 1.0)  # started 19 mm into the contact
    ref.step(p_m, np.zeros(3), F, p_s, -2e-3)  # 2 mJ in deficit: out by 5e-3 * 2e-3 / 5 m
    assert ref.position[0] == pytest.approx(-0.02 + 5e-3 * 2e-3 / 5.0) and ref.scale == 0.0
    for _ in range(10000):  # 2 um a tick: past the 19 mm
        ref.step(p_m, np.zeros(3), F, p_s, -2e-3)
    assert ref.position[0] == pytest.approx(p_s[0])  # back to the tool, no further


@pytest.mark.parametrize("jitter", [0.0, 0.3])
def test_tdpa_keeps_a_slow_press_into_the_soft_object_passive(jitter: float):
    """The stability map's worst tdpa cells: the stiff follower on 500 N/m through 500 ms (47 mJ
    generated with damping alone; with 30 % jitter 0.28 mJ before a port in deficit kept what
    entered and backed its reference out): passive now, and master and slave meet at the end."""
    from telesar.bilateral.stability import ENERGY_FLOOR
    from telesar.experiments.stability_map import run_cell

    row = run_cell({"rtt_s": 0.5, "env_stiffness_n_per_m": 500.0, "jitter_rel": jitter, "loss": 0.0,
                    "method": "tdpa", "architecture": "force_reflecting",
                    "slave_stiffness_n_per_m": 1500.0})  # fmt: skip
    assert row["stable"] and row["energy_generated_j"] <= ENERGY_FLOOR  # [J]
    assert row["final_drift_m"] <= 5e-3 and row["peak_force_n"] > 5.0  # [m], [N]: pressed
