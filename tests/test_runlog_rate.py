"""Streaming run logs that survive a kill, and the fixed-rate loop's own measurements."""

from __future__ import annotations

import csv
import subprocess
import sys
import textwrap
import time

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
    with RunLog(tmp_path / "y.csv", ["t", "a", "b"]) as short:
        with pytest.raises(ValueError, match="needs 3 values"):
            short.append(0.0)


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


@pytest.mark.parametrize("stamp", ["float('nan')", "0.0", "-k * 1e-3"])
def test_log_bounds_the_loss_whatever_t_holds(tmp_path, stamp):
    # NaN, constant or decreasing t: the rows still reach the file before the kill.
    path = tmp_path / "killed.csv"
    child = textwrap.dedent(f"""
        import os, signal
        from telesar.hw.runlog import RunLog
        log = RunLog({str(path)!r}, ["t", "x"])
        for k in range(1234):
            log.append({stamp}, 2.0 * k)
        os.kill(os.getpid(), signal.SIGKILL)
    """)
    done = subprocess.run([sys.executable, "-c", child], capture_output=True)
    assert done.returncode == -9  # SIGKILL
    data = load_log(path)
    assert 1234 - 100 <= len(data) <= 1234  # at most flush_rows = 100 rows lost
    np.testing.assert_allclose(data.x, 2.0 * np.arange(len(data)))


def test_log_flushes_on_the_wall_clock(tmp_path):
    log = RunLog(tmp_path / "slow.csv", ["t", "x"], flush_every=0.05, flush_rows=10**9)
    log.append(float("nan"), 1.0)
    assert log.rows_written == 0
    time.sleep(0.06)
    log.append(float("nan"), 2.0)  # 0.06 s of wall time after the last flush
    assert log.rows_written == 2
    log.close()
    with pytest.raises(ValueError, match="flush_rows must be an integer >= 1, got 0"):
        RunLog(tmp_path / "z.csv", ["t"], flush_rows=0)


@pytest.mark.parametrize("torn", ["0.003,1.5,", "0.003,1.5,2", "0.003,1.", "0"])
def test_load_log_drops_a_torn_last_line(tmp_path, torn):
    path = tmp_path / "torn.csv"
    with RunLog(path, ["t", "a", "b"], comment="gains: Kd 300") as log:
        for k in range(3):
            log.append(k * 1e-3, 1.5, 2.25)
    with open(path, "a") as f:
        f.write(torn)  # the writer killed inside its next line, even right after a comma
    data = load_log(path)
    assert len(data) == 3 and np.all(data.b == 2.25)
    with open(path, newline="") as f:  # a standard CSV after its comment lines
        rows = list(csv.reader(ln for ln in f if not ln.startswith("#")))
    assert rows[0] == ["t", "a", "b"] and rows[1] == ["0", "1.5", "2.25"]


def test_pandas_reads_a_log(tmp_path):
    pandas = pytest.importorskip("pandas")
    with RunLog(tmp_path / "run.csv", ["t", "q0"], comment="gains: Kd 300\nversion 1") as log:
        for k in range(5):
            log.append(k * 1e-3, float("nan") if k == 2 else -k)
    frame = pandas.read_csv(tmp_path / "run.csv", comment="#")
    assert list(frame.columns) == ["t", "q0"] and frame.q0.isna().tolist()[2]
    np.testing.assert_array_equal(frame.q0.to_numpy(), load_log(tmp_path / "run.csv").q0)


def test_load_log_refuses_a_broken_line_and_an_empty_file(tmp_path):
    path = tmp_path / "broken.csv"
    path.write_text("t,a\n0,1\n0.001,oops\n0.002,3\n")
    with pytest.raises(ValueError, match="data line 2 must hold 2 numbers, got '0.001,oops'"):
        load_log(path)
    path.write_text("")
    with pytest.raises(ValueError, match="has no header line"):
        load_log(path)


@pytest.mark.parametrize("name", ["x,y", "x\ny", 'x"', ""])
def test_column_names_that_would_split_the_header_are_refused(tmp_path, name):
    with pytest.raises(ValueError, match="must be non-empty and hold no comma, newline or quote"):
        RunLog(tmp_path / "bad.csv", ["t", name])
    with pytest.raises(TypeError, match="column names must be str, got int"):
        RunLog(tmp_path / "bad.csv", ["t", 3])
    assert not (tmp_path / "bad.csv").exists()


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
