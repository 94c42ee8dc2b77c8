"""``telesar bench``: the benchmark suite on the terminal and as JSON; ``--native``: the C++
program alone (``telesar_bench``, installed in ``telesar/bin``), on the bundled arm or
``--arm``."""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import telesar.jsonio as jsonio
from telesar.commands.args import STDOUT, existing_file, int_range, json_option, outputs, write_json

NATIVE_REPEAT = 200000  # calls per case of `telesar bench --native` (the program's default)
QUICK_REPEAT = 20000  # with --quick (the program needs at least 10000)


def native(args: argparse.Namespace) -> int:
    """Runs the installed C++ benchmark program; prints its table, or writes its JSON."""
    from telesar.bench.native import PROGRAM
    from telesar.model import load_arm

    if not PROGRAM.is_file():
        raise OSError(
            f"the C++ benchmark program is not installed: no {PROGRAM} (the wheel builds it with "
            "TELESAR_BUILD_BENCHMARKS=ON, the default of pyproject.toml: pip install . again)"
        )
    repeat = args.repeat or (QUICK_REPEAT if args.quick else NATIVE_REPEAT)
    with tempfile.TemporaryDirectory() as folder:
        arm = args.arm
        if arm is None:
            arm = Path(folder) / "arm.txt"
            load_arm().save(arm)
        cmd = [str(PROGRAM), str(arm), "--repeat", str(repeat), "--warmup", str(repeat // 10)]
        run = subprocess.run([*cmd, *(["--json"] if args.json else [])], capture_output=True,
                             text=True)  # fmt: skip
    if run.returncode != 0:
        raise RuntimeError(f"{PROGRAM.name} failed ({run.returncode}): {run.stderr.strip()}")
    if args.arm is None:  # the temporary file's name says nothing
        run.stdout = run.stdout.replace(str(arm), "the bundled arm")
    if not args.json:
        print(run.stdout, end="")
        return 0
    write_json(args.json, run.stdout)
    return 0


def bench(args: argparse.Namespace) -> int:
    """Runs the suite; prints the table; writes JSON with --json."""
    if args.native:
        return native(args)
    if args.arm is not None or args.repeat is not None:
        raise ValueError("--arm and --repeat are options of --native (the C++ program alone)")
    from telesar.bench.suite import format_table, run

    result = run(
        quick=args.quick, pinocchio=not args.no_pinocchio, log=lambda s: print(s, file=sys.stderr)
    )
    if args.json != STDOUT:
        print(format_table(result))
    if args.json:
        write_json(args.json, jsonio.dumps(result))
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
        "machine, and every C++ part under 'cpp'. With --native: the C++ program's own report.",
    )
    json_option(sub, "the results")
    outputs(sub, files=("json",), inputs=("arm",))
    sub.add_argument("--quick", action="store_true", help="fewer repetitions (a smoke run)")
    sub.add_argument(
        "--no-pinocchio",
        action="store_true",
        help="skip the comparison with Pinocchio (its C++ build and its Python tick; the pin "
        "package need not be installed)",
    )
    sub.add_argument(
        "--native",
        action="store_true",
        help="only the C++ program (telesar_bench, no Python in its process): the tick and its "
        "parts, median and p99.9 [ns], allocations",
    )
    sub.add_argument("--arm", type=existing_file, metavar="FILE", help="with --native: arm "
                     "file (telesar export-arm) (default: the bundled arm)")  # fmt: skip
    sub.add_argument("--repeat", type=int_range(10000), metavar="N",
                     help=f"with --native: calls per case (default: {NATIVE_REPEAT}, "
                     f"{QUICK_REPEAT} with --quick)")  # fmt: skip
    sub.set_defaults(func=bench)
