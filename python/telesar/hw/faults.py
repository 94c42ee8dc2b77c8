"""A fault injector around a python-can bus: drop, delay, duplicate, truncate frames; black out.

Wraps the host's side of a bus, so the host sees what a failing bus would
deliver. Seeded; every decision is counted in ``counts``.
"""

from __future__ import annotations

import time
from collections import Counter, deque

import can
import numpy as np


class FaultyBus:
    """Args (probabilities per received frame): drop, duplicate, truncate (DLC cut: a malformed
    frame), delay (held back until the next receive call after ``delay_s``)."""

    def __init__(
        self,
        bus: can.BusABC,
        drop: float = 0.0,
        duplicate: float = 0.0,
        truncate: float = 0.0,
        delay: float = 0.0,
        delay_s: float = 0.002,
        seed: int = 0,
        clock=time.monotonic,
    ) -> None:
        self.bus, self.clock = bus, clock  # clock [s]: the wall, or the simulated drives'
        self.drop, self.duplicate, self.truncate, self.delay = drop, duplicate, truncate, delay
        self.delay_s = delay_s
        self._rng = np.random.default_rng(seed)
        self._held: deque[tuple[float, can.Message]] = deque()
        self._pending: deque[can.Message] = deque()
        self._blackout_until = 0.0
        self.counts: Counter[str] = Counter()

    def blackout(self, seconds: float) -> None:
        """Every received frame is lost for the next ``seconds`` of the clock."""
        self._blackout_until = self.clock() + seconds

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        self.bus.send(msg, timeout)

    def recv(self, timeout: float | None = None) -> can.Message | None:
        now = self.clock()
        if self._held and self._held[0][0] <= now:
            return self._held.popleft()[1]
        if self._pending:
            return self._pending.popleft()
        msg = self.bus.recv(timeout=timeout)
        if msg is None:
            return None
        if now < self._blackout_until:
            self.counts["blacked_out"] += 1
            return None
        r = self._rng.random()
        if r < self.drop:
            self.counts["dropped"] += 1
            return None
        r -= self.drop
        if r < self.duplicate:
            self.counts["duplicated"] += 1
            self._pending.append(msg)
        elif r - self.duplicate < self.truncate and msg.dlc > 0:
            self.counts["truncated"] += 1
            msg = can.Message(
                arbitration_id=msg.arbitration_id, data=bytes(msg.data)[:-1], is_extended_id=False
            )
        elif r - self.duplicate - self.truncate < self.delay:
            self.counts["delayed"] += 1
            self._held.append((now + self.delay_s, msg))
            return None
        return msg

    def shutdown(self) -> None:
        self.bus.shutdown()
