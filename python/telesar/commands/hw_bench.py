"""``telesar hw bench --sim``: the hosts' timing on this machine, beside its floor, in one run.

Cases, each for ``--duration`` seconds at the configuration's control rate:
- ``floor``: a bare C++ timer loop (telesar_timer_floor): what any loop gets here;
- ``cpp_gravity``, ``cpp_teleop``: the C++ host in its thread, against simulated drives
  in a process of their own (socketpairs, wall clock), teleop with the master stream at
  the control rate, Python reading the records at 100 Hz;
- ``python_gravity``, ``python_teleop``: the Python host in the same setting.
Each is exactly the ``telesar hw ... --sim wallclock`` command, measured from its run log:
wake-up latency after each tick's deadline (p50, p99, p99.9, max [us]), late ticks (woken
more than one period late), ticks; and the C++ tick's work (sleep excluded), split into its
frame and datagram system calls (io) and the rest (compute). Plus the ring's
drops and the heap allocations of the C++ tick (telesar_host_alloc).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import subprocess
import tempfile
from pathlib import Path

import numpy as np

import telesar._core as _core
import telesar.jsonio as jsonio
from telesar.commands.args import (
    STDOUT,
    Parser,
    cpu,
    json_option,
    outputs,
    positive_float,
    priority,
    write_json,
)
from telesar.hw.config import ROBOT_TOML, config_file, load_config, robot_name
from telesar.hw.runlog import load_log
from telesar.sim.robot import robot_plant

BIN = Path(_core.__file__).resolve().parent / "bin"
CASES = ("cpp_gravity", "cpp_teleop", "python_gravity", "python_teleop")


def add_parser(sub) -> None:
    """Adds ``bench`` to ``telesar hw``."""
    help_text = "timing of the C++ and Python hosts beside the machine's floor"
    p = sub.add_parser("bench", help=help_text, description=help_text)
    p.add_argument("--sim", action="store_true", required=True, help="simulated drives (needed)")
    p.add_argument("--config", type=config_file, default=str(ROBOT_TOML), metavar="TOML",
                   help="robot configuration: a TOML file, or a bundled robot's name")  # fmt: skip
    p.add_argument("--duration", type=positive_float, default=5.0, metavar="S", help="[s] per case")
    # The same options as every hw command's; their defaults real time, as a benchmark of the
    # real-time hosts measures them (the other hw commands default to no priority, no pinning).
    p.add_argument("--priority", type=priority, default=50,
                   help="SCHED_FIFO priority of the loops (here real time by default; 0 on "
                   "the other hw commands)")  # fmt: skip
    p.add_argument("--cpu", type=cpu, default=1 if (os.cpu_count() or 1) > 1 else 0,
                   help="CPU of the loops, the drives get another (here pinned by default; -1, "
                   "none, on the other hw commands)")  # fmt: skip
    json_option(p, "the results")
    outputs(p, files=("json",), inputs=("config",))
    p.set_defaults(func=run)


def _wakeups(lateness_s: np.ndarray, period: float) -> dict:
    us = np.asarray(lateness_s, dtype=float) * 1e6
    return {
        "wakeup_us_p50": float(np.quantile(us, 0.5)),
        "wakeup_us_p99": float(np.quantile(us, 0.99)),
        "wakeup_us_p999": float(np.quantile(us, 0.999)),
        "wakeup_us_max": float(us.max()),
        "late_ticks": int(np.sum(us > period * 1e6)),
        "ticks": int(us.size),
    }


def _floor(rate: float, duration: float, priority: int, cpu: int) -> tuple[dict | None, str]:
    exe = BIN / "telesar_timer_floor"
    if not exe.exists():
        return None, f"{exe} is missing (built with TELESAR_BUILD_BENCHMARKS)"
    out = subprocess.run([str(exe), str(rate), str(duration), str(priority), str(cpu)],
                         capture_output=True, text=True, check=True).stdout  # fmt: skip
    floor = json.loads(out)
    return floor, f"floor: SCHED_FIFO {floor['sched_fifo']}, affinity {floor['affinity']}"


def _case(case: str, args, folder: Path) -> tuple[dict, dict]:
    """Runs one case as its hw command; (its run log's timing, the command's result)."""
    from telesar.commands.hw import add_parser as add_hw
    from telesar.commands.hw import run as run_hw

    host, command = case.split("_")
    log = folder / f"{case}.csv"
    argv = ["hw", command, "--sim", "wallclock", "--host", host, "--config", str(args.config),
            "--duration", str(args.duration), "--log", str(log), "--overwrite"]  # fmt: skip
    if host == "cpp":
        argv += ["--priority", str(args.priority), "--cpu", str(args.cpu), "--lock-memory"]
    if command == "teleop":
        argv += ["--port", "0"]
    parser = Parser(prog="telesar")  # the hw commands alone, as `telesar hw` parses them
    add_hw(parser.add_subparsers(dest="command", required=True))
    hw_args = parser.parse_args(argv)
    with contextlib.redirect_stdout(io.StringIO()):
        run_hw(hw_args)
    data = load_log(log)
    period = 1.0 / _config(args.config).control_rate
    timing = {**_wakeups(data["lateness"], period), "work": data["work"], "io": data["io"]}
    return timing, hw_args.result


def _config(path):
    """The configuration, loaded for the arm it names (its ``robot``)."""
    import warnings

    from telesar.models.robots import robot

    with warnings.catch_warnings():  # a published model's servos run as motors: said by hw runs
        warnings.simplefilter("ignore", UserWarning)
        arm = robot_plant(robot(robot_name(path))).arm
    return load_config(path, arm)


def run(args: argparse.Namespace) -> int:
    config = _config(args.config)
    rate = config.control_rate
    out: dict = {"control_rate_hz": rate, "duration_s": args.duration, "notes": []}
    floor, note = _floor(rate, args.duration, args.priority, args.cpu)
    out["floor"] = floor
    out["notes"].append(note)
    drops, granted = 0, None
    with tempfile.TemporaryDirectory() as folder:
        for case in CASES:
            timing, result = _case(case, args, Path(folder))
            work, io_s = timing.pop("work"), timing.pop("io")
            out[case] = timing
            drops += result["drops"]
            if case.startswith("cpp"):
                out[f"{case}_work_us_p50"] = float(np.quantile(work, 0.5) * 1e6)
                out[f"{case}_work_us_p999"] = float(np.quantile(work, 0.999) * 1e6)
                out[f"{case}_io_us_p50"] = float(np.quantile(io_s, 0.5) * 1e6)
                out[f"{case}_compute_us_p50"] = float(np.quantile(work - io_s, 0.5) * 1e6)
                granted = bool(result["realtime"]["priority"]["granted"])
            out["notes"].append(
                f"{case}: supervisor {result['state']}, faults {result['latched'] or 'none'}"
            )
    out["rt_priority_granted"] = granted
    out["cpp_tick_work_us_p50"] = out["cpp_teleop_work_us_p50"]
    out["cpp_tick_work_us_p999"] = out["cpp_teleop_work_us_p999"]
    out["ring_drops"] = drops
    out["allocations_in_loop"] = _allocations()
    if args.json != STDOUT:
        _print(out)
    if args.json:
        write_json(args.json, jsonio.dumps(out))
    return 0


def _allocations() -> int | None:
    exe = BIN / "telesar_host_alloc"
    if not exe.exists():
        return None
    text = subprocess.run([str(exe)], capture_output=True, text=True).stdout
    return int(text.rsplit("allocations=", 1)[1].split()[0])


def _print(out: dict) -> None:
    head = f"{'p50 us':>9}{'p99 us':>9}{'p99.9 us':>10}{'max us':>9}{'late':>6}{'ticks':>7}"
    print(f"{'case':<16}{head}")
    for case in ("floor", *CASES):
        r = out[case]
        if r is None:
            print(f"{case:<16} (not run)")
            continue
        print(f"{case:<16}{r['wakeup_us_p50']:>9.0f}{r['wakeup_us_p99']:>9.0f}"
              f"{r['wakeup_us_p999']:>10.0f}{r['wakeup_us_max']:>9.0f}{r['late_ticks']:>6}"
              f"{r['ticks']:>7}")  # fmt: skip
    print(
        f"C++ tick work: gravity p50 {out['cpp_gravity_work_us_p50']:.1f} us, "
        f"p99.9 {out['cpp_gravity_work_us_p999']:.1f} us; teleop p50 "
        f"{out['cpp_teleop_work_us_p50']:.1f} us, p99.9 {out['cpp_teleop_work_us_p999']:.1f} us; "
        f"of which frame/datagram system calls p50 {out['cpp_gravity_io_us_p50']:.1f} / "
        f"{out['cpp_teleop_io_us_p50']:.1f} us (the rest, the computing: "
        f"{out['cpp_gravity_compute_us_p50']:.1f} / {out['cpp_teleop_compute_us_p50']:.1f} us); "
        f"ring drops {out['ring_drops']}; allocations in the loop {out['allocations_in_loop']}; "
        f"SCHED_FIFO {'granted' if out['rt_priority_granted'] else 'refused'}"
    )
    for note in out["notes"]:
        print(f"  {note}")
