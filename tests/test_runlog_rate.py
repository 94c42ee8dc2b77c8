"""Streaming run logs that survive a kill, and the fixed-rate loop's own measurements."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

from telesar.hw.rate import RateLoop
from telesar.hw.runlog import RunLog, load_log


def test_log_round_trip(tmp_path):
    path = tmp_path / "run.csv"
    with RunLog(path, ["t", "q0", "tau0"]) as log:
        for k in range(250):
            log.append(k * 1e-3, np.sin(k), -k)
    data = load_log(path)
    assert data.dtype.names == ("t", "q0", "tau0") and len(data) == 250
    np.testing.assert_allclose(data.tau0, -np.arange(250))
    with pytest.raises(ValueError, match="start with 't'"):
        RunLog(tmp_path / "x.csv", ["q", "t"])
    with pytest.raises(ValueError, match="needs 3 values"):
        RunLog(tmp_path / "y.csv", ["t", "a", "b"]).append(0.0)


def test_log_survives_the_process_being_killed(tmp_path):
    # A child logs 1 kHz rows (by their own time stamps) and kills itself with SIGKILL.
    path = tmp_path / "killed.csv"
    child = textwrap.dedent(f"""
        import os, signal
        from telesar.hw.runlog import RunLog
        log = RunLog({str(path)!r}, ["t", "x"])
        for k in range(1234):
            log.append(k * 1e-3, 2.0 * k)
        os.kill(os.getpid(), signal.SIGKILL)
    """)
    done = subprocess.run([sys.executable, "-c", child], capture_output=True)
    assert done.returncode != 0  # it really died
    data = load_log(path)
    lost = 1234 - len(data)
    assert 0 <= lost <= 100  # at most the last 100 ms
    np.testing.assert_allclose(data.x, 2.0 * np.arange(len(data)))


class FakeTime:
    """A clock that advances only when slept on or spun (1 us per read)."""

    def __init__(self) -> None:
        self.now = 0.0

    def clock(self) -> float:
        self.now += 1e-6
        return self.now

    def sleep(self, dt: float) -> None:
        self.now += dt


def test_rate_loop_counts_overruns_and_measures_jitter():
    fake = FakeTime()
    loop = RateLoop(1000.0, clock=fake.clock, sleep=fake.sleep)
    late = []
    for k in loop.ticks(200):
        late.append(loop.lateness)
        fake.now += 2.5e-3 if k == 100 else 3e-4  # one tick takes 2.5 periods
    stats = loop.stats()
    assert loop.overruns == 1 and stats["ticks"] == 200
    assert late[101] == pytest.approx(1.5e-3, rel=0.05) and max(late[:100]) < 1e-4
    assert stats["period_mean_s"] == pytest.approx(1e-3, rel=0.02)
    assert stats["jitter_max_s"] == pytest.approx(1.5e-3, rel=0.05)  # the long tick
    with pytest.raises(ValueError, match="rate"):
        RateLoop(0.0)
