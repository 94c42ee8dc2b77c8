"""The simulated arm's sensors (C++ SensorModel) against a plain numpy model of the same."""

from __future__ import annotations

import numpy as np
import pytest

from telesar.sim import SensorModel

DT = 1e-3  # [s]


class NumpySensors:
    """Encoders, velocity filter, noise and delay written out in numpy: the oracle."""

    def __init__(self, counts: int, from_encoders: bool, alpha: float, delay: int) -> None:
        self.counts, self.from_encoders, self.alpha, self.delay = (
            counts,
            from_encoders,
            alpha,
            delay,
        )

    def encoder(self, q):
        c = self.counts
        return q.copy() if c == 0 else np.round(q * c / (2 * np.pi)) * (2 * np.pi / c)

    def reset(self, q, qd):
        self.prev, self.filtered, self.readings = self.encoder(q), qd.copy(), []

    def sense(self, t, q, qd, wrench, noise, tau):
        q = self.encoder(q)
        if self.from_encoders:
            self.filtered += self.alpha * ((q - self.prev) / DT - self.filtered)
            qd = self.filtered.copy()
        self.prev = q
        self.readings = (self.readings + [(t, q, qd.copy(), wrench + noise, tau.copy())])[
            -(self.delay + 1) :
        ]
        return self.readings[0]


@pytest.mark.parametrize(
    "counts, from_encoders, alpha, delay",
    [
        (0, False, 1.0, 0),
        (524288, True, 0.715, 1),
        (4096, True, 1.0, 3),
        (0, True, 0.2, 0),
        (2**17, False, 1.0, 15),
    ],
)
def test_sensor_model_matches_numpy(counts, from_encoders, alpha, delay):
    rng = np.random.default_rng(counts + delay)
    cpp = SensorModel(7, counts, from_encoders, alpha, delay, DT)
    oracle = NumpySensors(counts, from_encoders, alpha, delay)
    q, qd = rng.uniform(-2, 2, 7), rng.uniform(-1, 1, 7)
    cpp.reset(q, qd)
    oracle.reset(q, qd)
    for k in range(300):
        qd = qd + rng.normal(0, 0.05, 7)
        q = q + qd * DT
        args = (k * DT, q, qd, rng.normal(0, 5, 6), rng.normal(0, 0.05, 6), rng.normal(0, 3, 7))
        for ours, theirs in zip(cpp.sense(*args), oracle.sense(*args), strict=True):
            np.testing.assert_array_equal(ours, theirs)


def test_bad_sensor_settings_are_refused():
    for args, message in [
        ((7, -1, False, 1.0, 0, DT), "encoder_counts_per_rev"),
        ((7, 0, True, 0.0, 0, DT), "velocity_alpha"),
        ((7, 0, True, 1.0, 16, DT), "delay_ticks"),
        ((7, 0, True, 1.0, 0, 0.0), "dt"),
        ((0, 0, True, 1.0, 0, DT), "dof"),
    ]:
        with pytest.raises(ValueError, match=message):
            SensorModel(*args)
    with pytest.raises(ValueError, match=r"q must have shape \(7,\)"):
        SensorModel(7, 0, False, 1.0, 0, DT).reset(np.zeros(6), np.zeros(7))
