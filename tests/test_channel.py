"""The link's network channel (telesar.bilateral.channel, telesar/link_channel.hpp): delay,
jitter, loss, duplication and rate against what they promise, seeds, and a bilateral run
through it."""

from __future__ import annotations

import numpy as np
import pytest

from telesar import _core
from telesar.bilateral.channel import Network, deliver
from telesar.bilateral.control import Packet
from telesar.bilateral.link import MASTER_TO_SLAVE, LinkEnd, encode

DT = 1e-3  # [s] the control period the datagrams are sent at


def _arrivals(channel, n: int, horizon: float = 2.0) -> list[tuple[int, float]]:
    """Sends datagrams 0..n-1 every DT; (index, arrival time on the DT grid) in arrival order."""
    out = []
    for k in range(int((n * DT + horizon) / DT) + 1):
        t = k * DT
        if k < n:
            channel.send(k.to_bytes(4, "little"), t)
        while (d := channel.receive(t)) is not None:
            out.append((int.from_bytes(d, "little"), t))
    return out


def test_without_settings_every_datagram_arrives_when_sent_in_order():
    channel = _core.Channel()
    got = _arrivals(channel, 100)
    assert got == [(k, k * DT) for k in range(100)]
    assert channel.stats == {"offered": 100, "sent": 100, "lost": 0, "duplicated": 0,
                             "delivered": 100, "overflowed": 0}  # fmt: skip


def test_a_constant_delay_delays_each_datagram_by_it():
    channel = _core.Channel(delay=0.025)
    channel.send(b"a", 1.0)
    assert channel.receive(1.0249999) is None
    assert channel.receive(1.025) == b"a" and channel.in_flight == 0


def test_jitter_spreads_within_its_bounds_and_reorders():
    delay, jitter = 0.05, 0.015
    channel = _core.Channel(delay=delay, jitter=jitter, seed=3)
    got = _arrivals(channel, 2000)
    latency = np.array([t - k * DT for k, t in got])
    assert latency.min() >= delay - jitter - 1e-12 and latency.max() <= delay + jitter + DT
    # Uniform: its mean and spread (std of U(-J, J) is J / sqrt(3); +DT/2 for the grid).
    assert latency.mean() == pytest.approx(delay + DT / 2, abs=1e-3)
    assert latency.std() == pytest.approx(jitter / np.sqrt(3), rel=0.05)
    order = [k for k, _ in got]
    assert sorted(order) == list(range(2000)) and order != sorted(order)  # reordered, none lost
    # The receiver's sequence check takes the newest and rejects what comes behind it.
    still = Packet(np.eye(4), np.zeros(6), np.zeros(6))
    end = LinkEnd(MASTER_TO_SLAVE, still)
    sender = _core.Channel(delay=delay, jitter=jitter, seed=3)
    for k in range(2000):
        sender.send(encode(MASTER_TO_SLAVE, k + 1, k * DT, still), k * DT)
        deliver(sender, k * DT, end)
    assert end.rejected.get("out_of_order", 0) > 0


def test_loss_duplication_and_rate_at_their_probabilities():
    n = 20000
    channel = _core.Channel(loss=0.1, duplicate=0.05, seed=11, capacity=2 * n)
    for k in range(n):
        channel.send(b"x", k * DT)
    s = channel.stats
    for count, p in ((s["lost"], 0.1), (s["duplicated"], 0.05 * 0.9)):
        assert abs(count - p * n) < 4 * np.sqrt(n * p * (1 - p))  # binomial, 4 sigma
    assert channel.in_flight == n - s["lost"] + s["duplicated"]
    slow = _core.Channel(rate=0.54)
    sent = []
    for k in range(1000):
        slow.send(b"y", k * DT)
        sent.append(slow.stats["sent"])
    assert sent[-1] == 540 and max(np.diff(sent)) == 1  # evenly spread, never two at once


def test_a_seed_gives_the_same_datagrams_and_the_loss_does_not_move_the_others():
    def arrivals(**kw):
        return _arrivals(_core.Channel(delay=0.02, jitter=0.01, **kw), 500)

    assert arrivals(seed=5) == arrivals(seed=5) != arrivals(seed=6)
    lossless, lossy = dict(arrivals(seed=5)), dict(arrivals(seed=5, loss=0.3))
    assert 0 < len(lossy) < len(lossless)
    assert all(lossless[k] == t for k, t in lossy.items())


def test_a_full_pool_drops_and_counts_and_bad_settings_are_refused():
    channel = _core.Channel(delay=1.0, capacity=2)
    for _ in range(3):
        channel.send(b"z", 0.0)
    assert channel.stats["overflowed"] == 1 and channel.in_flight == 2
    for bad in ({"delay": -1.0}, {"jitter": float("nan")}, {"loss": 1.0}, {"duplicate": -0.1},
                {"rate": 0.0}, {"rate": 1.5}, {"capacity": 0}):  # fmt: skip
        with pytest.raises(ValueError):
            _core.Channel(**bad)
    with pytest.raises(ValueError, match="0..512 bytes"):
        channel.send(bytes(513), 0.0)
    with pytest.raises(ValueError, match="finite"):
        channel.send(b"z", float("inf"))
    for bad in ({"rtt": -0.1}, {"jitter_rel": float("inf")}, {"loss": 1.0}, {"rate": 0.0}):
        with pytest.raises(ValueError):
            Network(**bad)


def test_a_bilateral_run_through_the_network():
    """No delay: the run of the direct link to the bit, whatever the seed; a 40 ms round trip
    delays the slave behind the master in free motion."""
    from telesar.bilateral.session import run

    kw = {"profile": "ideal", "duration": 2.6}  # the first 5 cm move: 1.5-2.5 s
    direct = run("free", "impedance_bilateral", **kw)
    seeded = run("free", "impedance_bilateral", network=Network(seed=9), **kw)
    np.testing.assert_array_equal(direct.xs, seeded.xs)
    np.testing.assert_array_equal(direct.fh, seeded.fh)
    delayed = run("free", "impedance_bilateral", network=Network(rtt=0.04), **kw)
    lag = lambda log: np.abs(log.xm[:, 0] - log.xs[:, 0]).max()  # noqa: E731
    assert lag(delayed) > 5 * lag(direct)
