"""`telesar hw bench --sim`: every documented key, from real runs of each host (short)."""

from __future__ import annotations

import json

from telesar.cli import main

KEYS = ("wakeup_us_p50", "wakeup_us_p99", "wakeup_us_p999", "wakeup_us_max", "late_ticks", "ticks")
WORK = ("cpp_tick_work_us_p50", "cpp_tick_work_us_p999", "cpp_gravity_work_us_p50",
        "cpp_gravity_work_us_p999", "cpp_teleop_work_us_p50",
        "cpp_teleop_work_us_p999")  # fmt: skip


def test_hw_bench_writes_the_documented_json(tmp_path, capsys):
    path = tmp_path / "hw.json"
    assert main(["hw", "bench", "--sim", "--duration", "0.3", "--json", str(path)]) == 0
    out = json.loads(path.read_text())
    assert out["control_rate_hz"] == 1000.0 and out["duration_s"] == 0.3
    assert isinstance(out["rt_priority_granted"], bool)
    for case in ("floor", "cpp_gravity", "cpp_teleop", "python_gravity", "python_teleop"):
        assert set(KEYS) <= set(out[case]), case
        # About duration x rate: the C++ thread runs until Python stops it.
        assert 250 <= out[case]["ticks"] <= 360 and out[case]["wakeup_us_p50"] >= 0.0
    assert all(out[key] > 0.0 for key in WORK)
    # Python reads the ring at 100 Hz: nothing dropped; the tick allocates nothing.
    assert out["ring_drops"] == 0 and out["allocations_in_loop"] == 0
    assert "floor" in capsys.readouterr().out
