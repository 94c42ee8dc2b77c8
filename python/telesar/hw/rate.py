"""A fixed-rate loop that measures itself: period, jitter and overruns.

Each tick waits for its deadline (sleep, then a short spin); a tick that
starts more than one period late is an overrun and the schedule restarts from
now instead of bursting to catch up.
"""

from __future__ import annotations

import time

import numpy as np


class RateLoop:
    """Yields tick numbers at ``rate`` [Hz]; ``clock``/``sleep`` are injectable for tests."""

    SPIN = 2e-4  # [s] spun (not slept) before each deadline

    def __init__(self, rate: float, clock=time.perf_counter, sleep=time.sleep) -> None:
        if not rate > 0:
            raise ValueError("rate must be > 0 Hz")
        self.period, self.clock, self.sleep = 1.0 / rate, clock, sleep
        self.starts: list[float] = []
        self.overruns = 0
        self.lateness = 0.0  # [s] how late the current tick started (woke up) after its deadline

    def ticks(self, count: int):
        """Runs ``count`` ticks; each yield is the tick's index."""
        deadline = self.clock()
        for k in range(count):
            now, scheduled = self.clock(), deadline
            if now - deadline > self.period:  # late by more than a period
                self.overruns += 1
                deadline = now
            while True:
                wait = deadline - self.clock()
                if wait <= 0:
                    break
                if wait > self.SPIN:
                    self.sleep(wait - self.SPIN)
            self.starts.append(self.clock())
            self.lateness = max(self.starts[-1] - scheduled, 0.0)
            yield k
            deadline += self.period

    def stats(self) -> dict[str, float]:
        """Mean period [s], jitter (std and worst |period - nominal|) [s], overruns."""
        periods = np.diff(self.starts) if len(self.starts) > 1 else np.zeros(1)
        return {
            "period_mean_s": float(np.mean(periods)),
            "jitter_std_s": float(np.std(periods)),
            "jitter_max_s": float(np.max(np.abs(periods - self.period))),
            "overruns": self.overruns,
            "ticks": len(self.starts),
        }
