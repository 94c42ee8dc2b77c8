"""Wave variables on their own (telesar._core.WavePort / WaveSide, telesar/wave.hpp): the energy
bookkeeping against the integral of the waves, the channel between two ports passive for a
constant delay and, energy-bounded, under jitter and loss, the contact's closed-form offset
T F / b, no drift from loss, the playout against jitter. In the bilateral session (force
reflection, the stability map): tests/test_stability_map.py."""

from __future__ import annotations

import numpy as np
import pytest

from telesar import _core, load_arm
from telesar.bilateral.control import Side, follower_gains

DT = 1e-3  # [s]
B = 60.0  # [N s/m] the wave impedance


def _stream(n: int, rng) -> np.ndarray:
    """(n, 3) a smooth random velocity [m/s]: a few sines."""
    t = np.arange(n)[:, None] * DT
    f, a, p = rng.uniform(0.2, 3, (3, 3)), rng.uniform(0.01, 0.1, (3, 3)), rng.uniform(0, 6, (3, 3))
    return sum(a[i] * np.sin(2 * np.pi * f[i] * t + p[i]) for i in range(3))


def _link(n: int, seed: int, delay: int, jitter: int = 0, loss: float = 0.0,
          energy_limit: bool = True, K: float = 800.0, Bs: float = 40.0):  # fmt: skip
    """A master port driven at a random velocity and a slave port whose tool is a 2 kg mass held
    by its coupling (K [N/m], Bs [N s/m]), through packets delayed by ``delay`` ticks plus up to
    ``jitter`` (uniform, reordering), ``loss`` lost; the receiver keeps the newest by sequence.
    Returns the power into the channel at the master and out of it at the slave (n,) [W]."""
    rng = np.random.default_rng(seed)
    master, slave = _core.WavePort(DT, B, energy_limit), _core.WavePort(DT, B, energy_limit)
    Vm = _stream(n, rng)
    x_s, v_s, x_sd = np.zeros(3), np.zeros(3), np.zeros(3)
    sent = {"m": [], "s": []}  # (arrival tick, seq, W, E)
    newest = {"m": None, "s": None}
    P_in, P_out = np.zeros(n), np.zeros(n)
    for k in range(n):
        for key in ("m", "s"):  # what has arrived by now, the newest by sequence
            for arrive, seq, W, E in sent[key]:
                if arrive <= k and (newest[key] is None or seq > newest[key][0]):
                    newest[key] = (seq, W, E)
        Ws, Es = newest["s"][1:] if newest["s"] else (np.zeros(3), 0.0)
        Wm, Em = newest["m"][1:] if newest["m"] else (np.zeros(3), 0.0)
        F_m = master.master(Vm[k], Ws, Es)
        V_sd = slave.slave(x_sd - x_s, v_s, K, Bs, Wm, Em)
        P_in[k], P_out[k] = F_m @ Vm[k], slave.force @ V_sd
        # The slave's tool: a mass pulled by the coupling.
        v_s = v_s + slave.force / 2.0 * DT
        x_s, x_sd = x_s + v_s * DT, x_sd + V_sd * DT
        for key, port in (("m", master), ("s", slave)):
            if rng.random() >= loss:
                arrive = k + delay + (rng.integers(0, jitter + 1) if jitter else 0)
                sent[key].append((arrive, k, port.sent_integral.copy(), port.sent_energy))
    return P_in, P_out, master, slave


def test_the_energy_sent_is_the_integral_of_the_waves():
    port = _core.WavePort(DT, B)
    V = _stream(400, np.random.default_rng(0))
    u = np.sqrt(2 * B) * V  # nothing received: the master's wave is sqrt(2b) V
    for v in V:
        F = port.master(v, np.zeros(3), 0.0)
        np.testing.assert_allclose(F, B * v, rtol=1e-12)  # F_m = b V with no returning wave
    np.testing.assert_allclose(port.sent_integral, u.sum(axis=0) * DT, rtol=1e-12)
    assert port.sent_energy == pytest.approx(0.5 * np.sum(u**2) * DT, rel=1e-12)


@pytest.mark.parametrize("seed", [0, 1])
def test_a_constant_delay_channel_is_passive(seed):
    """What the channel has given out at the slave never exceeds what the master put in."""
    P_in, P_out, *_ = _link(3000, seed, delay=40)
    stored = np.cumsum(P_in - P_out) * DT  # [J] in the channel
    assert stored.min() > -1e-12 and np.abs(P_in).sum() * DT > 1e-3


def test_jitter_and_loss_stay_passive_only_with_the_energy_bound():
    """Reordering and loss lump the waves; rebuilt from the integral alone the channel gives
    out energy it never received (active); bounded by the energy received it stays passive."""
    args = {"n": 3000, "seed": 3, "delay": 20, "jitter": 15, "loss": 0.2}
    free = _link(**args, energy_limit=False)
    bound = _link(**args, energy_limit=True)
    assert (np.cumsum(free[0] - free[1]) * DT).min() < -1e-4  # [J] active
    assert (np.cumsum(bound[0] - bound[1]) * DT).min() > -1e-12
    assert bound[2].limited + bound[3].limited > 0  # what the bound held back


def test_in_contact_the_channel_is_a_spring_of_b_over_T():
    """The slave's tool fixed (a rigid wall; its coupling K and a damper), the master pushed to X
    and held (a velocity source): the target settles at X / (1 + T K / b) and both sides feel
    K x_sd (closed form for the wave channel)."""
    T, K, X = 50, 2000.0, 0.01  # [ticks], [N/m], [m]
    master, slave = _core.WavePort(DT, B), _core.WavePort(DT, B)
    to_slave, to_master = [], []
    x_m, x_sd = 0.0, np.zeros(3)
    for k in range(20000):
        Vm = np.array([X / 0.5 if k < 500 else 0.0, 0.0, 0.0])  # to X in 0.5 s, then held
        x_m += Vm[0] * DT
        Ws, Es = to_master[k - T] if k >= T else (np.zeros(3), 0.0)
        Wm, Em = to_slave[k - T] if k >= T else (np.zeros(3), 0.0)
        F_m = master.master(Vm, Ws, Es)
        x_sd = x_sd + slave.slave(x_sd, np.zeros(3), K, 50.0, Wm, Em) * DT  # damped locally
        to_slave.append((master.sent_integral.copy(), master.sent_energy))
        to_master.append((slave.sent_integral.copy(), slave.sent_energy))
    expected = X / (1 + T * DT * K / B)
    assert x_sd[0] == pytest.approx(expected, rel=1e-3)
    assert F_m[0] == pytest.approx(K * expected, rel=1e-3) == slave.force[0]


def test_lost_packets_leave_no_drift_behind_the_playout():
    """A free target (no coupling) follows the master's wave; with 20 % of the packets lost and a
    10-tick playout (longer than any run of losses here) it ends where the lossless one does."""
    rng = np.random.default_rng(5)
    V = _stream(2000, rng)
    ends = []
    for loss in (0.0, 0.2):
        master = _core.WavePort(DT, B)
        slave = _core.WaveSide(DT, B, 1.0, playout=10 * DT, drift_gain=0.0)
        slave.start(np.eye(4))
        packets = []
        X = np.eye(4)
        for k in range(len(V)):
            master.master(V[k], np.zeros(3), 0.0)
            if packets:
                t_sent, W, E = packets[-1]
                slave.receive(t_sent, W, E, k * DT)
            else:
                slave.play(k * DT)
            X, _ = slave.slave(X, np.zeros(6), np.zeros(2), np.zeros(2), np.eye(4))
            if rng.random() >= loss:
                W6 = np.r_[master.sent_integral, np.zeros(3)]
                packets.append((k * DT, W6, np.array([master.sent_energy, 0.0])))
        ends.append(X[:3, 3])
        assert slave.port(0).limited < 1e-9  # [J]: nothing had to be held back
    np.testing.assert_allclose(ends[1], ends[0], atol=2e-5)  # [m]
    assert np.linalg.norm(ends[0]) > 1e-3


def test_without_a_playout_jitter_starves_the_waves():
    """A steady wave through a jittered channel (newest by sequence): played at once, the lumps
    cost more energy than arrives and the bound cuts the wave; played out at a constant delay
    beyond the spread, all of it comes through (but for the first packets, while the least
    latency is being learnt)."""
    rng = np.random.default_rng(0)
    n, u = 3000, 1.0
    arrive = np.arange(n) * DT + 0.05 + rng.uniform(-0.015, 0.015, n)
    used = []
    for playout in (0.0, 0.032):
        side = _core.WaveSide(DT, B, 1.0, playout=playout)
        newest = -1
        for k in range(n):
            arrived = np.nonzero(arrive <= k * DT)[0]
            newest = max(newest, arrived.max()) if len(arrived) else newest
            if newest < 0:
                side.play(k * DT)
                continue
            W = np.r_[u * (newest + 1) * DT, np.zeros(5)]
            E = np.array([0.5 * u**2 * (newest + 1) * DT, 0.0])
            side.receive(newest * DT, W, E, k * DT)
            side.master(np.zeros(6))
        used.append(side.port(0).limited)
    assert used[0] > 1.0 and used[1] < 1e-3 * used[0]  # [J] held back


def test_bad_input_is_refused_or_faults():
    for bad in ({"dt": 0.0, "b": B}, {"dt": DT, "b": 0.0}, {"dt": DT, "b": np.nan}):
        with pytest.raises(ValueError):
            _core.WavePort(**bad)
    with pytest.raises(ValueError, match="drift_gain"):
        _core.WaveSide(DT, B, 1.0, drift_gain=-1.0)
    with pytest.raises(ValueError, match="delay"):
        _core.WaveSide(DT, B, 1.0, playout=-1.0)
    port = _core.WavePort(DT, B)
    with pytest.raises(ValueError, match="V"):
        port.master([np.nan, 0, 0], np.zeros(3), 0.0)
    with pytest.raises(ValueError, match="shape"):
        port.master([0, 0], np.zeros(3), 0.0)
    with pytest.raises(ValueError, match="K and B"):
        port.slave(np.zeros(3), np.zeros(3), -1.0, 0.0, np.zeros(3), 0.0)
    side = _core.WaveSide(DT, B, 1.0)
    with pytest.raises(ValueError, match="homogeneous"):
        side.start(np.zeros((4, 4)))
    with pytest.raises(ValueError, match="k must be"):
        side.port(2)
    assert port.sent_energy == 0.0  # nothing accumulated by the refusals


def test_the_side_takes_wave_on_force_reflection_only():
    arm = load_arm()
    with pytest.raises(ValueError, match="force_reflecting"):
        Side(arm, None, "shoulder_yaw_pd", "slave", "impedance_bilateral", method="wave",
             pd_joint="shoulder_yaw")  # fmt: skip
    with pytest.raises(ValueError, match="Coupling"):
        Side(arm, None, "shoulder_yaw_pd", "slave", "impedance_bilateral", slave_stiffness=1e3,
             pd_joint="shoulder_yaw")  # fmt: skip
    with pytest.raises(ValueError, match="slave_stiffness"):
        follower_gains(-5.0)
    g = follower_gains(1500.0)  # the paper's damping ratio: 30 / (2 sqrt(300 * 1.5))
    assert g["Bd"] / (2 * np.sqrt(g["Kd"] * 1.5)) == pytest.approx(30 / (2 * np.sqrt(450)))
