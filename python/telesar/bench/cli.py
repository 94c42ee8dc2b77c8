"""``telesar bench``: the benchmark suite on the terminal and as JSON."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def bench(args: argparse.Namespace) -> int:
    """Runs the suite; prints the table; writes JSON with --json."""
    from telesar.bench.suite import format_table, run

    result = run(
        quick=args.quick, pinocchio=not args.no_pinocchio, log=lambda s: print(s, file=sys.stderr)
    )
    print(format_table(result))
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
        print(f"wrote {args.json}")
    return 0


def add_parser(commands) -> None:
    """Adds ``bench`` to the ``telesar`` command line."""
    sub = commands.add_parser(
        "bench",
        help="time the control tick (C++, Python) against MuJoCo and Pinocchio, and the simulation",
        description="JSON keys: tick_cpp_ns_median, tick_cpp_ns_p999, step_python_ns_median, "
        "ratio_vs_mujoco_python, ratio_vs_pinocchio_python, ratio_vs_pinocchio_cpp (ours / theirs; "
        "null without Pinocchio), sim_real_time_factor (Fig. 5), sim_real_time_factor_fig7, "
        "sim_real_time_factor_elbow (the teleoperation experiments), allocations_per_tick, "
        "machine, and every C++ part under 'cpp'.",
    )
    sub.add_argument("--json", metavar="FILE", help="write the results as JSON")
    sub.add_argument("--quick", action="store_true", help="fewer repetitions (a smoke run)")
    sub.add_argument("--no-pinocchio", action="store_true", help="skip the Pinocchio C++ build")
    sub.set_defaults(func=bench)
