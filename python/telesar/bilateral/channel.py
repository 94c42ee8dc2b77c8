"""The network between master and slave: each direction a seeded channel (the C++ core's
``telesar._core.Channel``, cpp/include/telesar/link_channel.hpp) carrying the link's datagrams.

A channel delays each datagram by ``delay`` [s], spread uniformly within +- ``jitter`` [s]
(clamped at 0: datagrams may reorder, the receiver's sequence check rejects the late ones),
loses it with probability ``loss``, sends it twice with probability ``duplicate`` and sends
only a fraction ``rate`` of what it is offered (a sender slower than the control rate). The
same seed and settings give the same datagrams at the same times. :class:`Network` makes the
two directions of a round trip.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import telesar._core as _core

SEED_STRIDE = 1  # the slave-to-master direction's seed is the network's seed + this


@dataclass(frozen=True)
class Network:
    """Both directions of the link: round-trip delay ``rtt`` [s] (half each way), ``jitter_rel``
    of each way's delay, ``loss`` and ``duplicate`` probabilities, the senders' ``rate`` and the
    ``seed`` (the slave-to-master direction's is seed + SEED_STRIDE)."""

    rtt: float = 0.0  # [s]
    jitter_rel: float = 0.0
    loss: float = 0.0
    duplicate: float = 0.0
    rate: float = 1.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("rtt", "jitter_rel"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {value}")
        for name in ("loss", "duplicate"):
            value = getattr(self, name)
            if not 0.0 <= value < 1.0:
                raise ValueError(f"{name} must be a probability in [0, 1), got {value}")
        if not 0.0 < self.rate <= 1.0:
            raise ValueError(f"rate must be in (0, 1], got {self.rate}")

    @property
    def ideal(self) -> bool:
        """No delay, jitter, loss, duplication or rate mismatch: the link as it was."""
        return self == Network(seed=self.seed)

    def channels(self) -> tuple[_core.Channel, _core.Channel]:
        """(master to slave, slave to master), fresh."""
        delay = 0.5 * self.rtt
        jitter = self.jitter_rel * delay
        kw = {"delay": delay, "jitter": jitter, "loss": self.loss, "duplicate": self.duplicate,
              "rate": self.rate}  # fmt: skip
        return (_core.Channel(**kw, seed=self.seed),
                _core.Channel(**kw, seed=self.seed + SEED_STRIDE))  # fmt: skip


def deliver(channel: _core.Channel, t: float, end) -> int:
    """Hands every datagram arrived by ``t`` [s] to ``end`` (a LinkEnd, received at t);
    returns how many."""
    count = 0
    while (datagram := channel.receive(t)) is not None:
        end.receive(datagram, t)
        count += 1
    return count
