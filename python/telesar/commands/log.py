"""``telesar log summary | plot | export``: a run log or an experiment CSV, opened anywhere."""

from __future__ import annotations

import argparse
from pathlib import Path

import telesar.jsonio as jsonio
from telesar.commands.args import STDOUT, existing_file, json_option, new_file, outputs, write_json


def summary(args: argparse.Namespace) -> int:
    """Prints duration, faults and when, tracking and loop timing of a log."""
    from telesar.logs import open_log
    from telesar.logs.summary import print_summary, summarize

    log = open_log(args.run)
    numbers = summarize(log)
    print_summary(log, numbers, as_json=args.json == STDOUT)
    if args.json not in (None, STDOUT):
        write_json(args.json, jsonio.dumps(numbers | {"path": str(log.path)}))
    return 0


def plot(args: argparse.Namespace) -> int:
    """Writes the PNG figures of a log into a folder."""
    from telesar.logs import open_log
    from telesar.logs.plot import plot_log

    paths = plot_log(open_log(args.run), args.out)
    print(f"wrote {', '.join(p.name for p in paths)} in {args.out}")
    return 0


def export(args: argparse.Namespace) -> int:
    """Writes a run log as an MCAP file (Foxglove, ROS 2 tools)."""
    from telesar.logs import open_log
    from telesar.logs.mcap_export import export_mcap

    counts = export_mcap(open_log(args.run), args.mcap)
    total = sum(counts.values())
    print(f"wrote {args.mcap}: {len(counts)} channels, {total} messages, metadata telesar.run")
    return 0


def add_parser(commands) -> None:
    """Adds ``telesar log`` and its subcommands to the ``telesar`` parser's ``commands``."""
    help_text = "summarise, plot or export a run log (hw --log) or an experiment's CSV"
    parser = commands.add_parser("log", help=help_text, description=help_text)
    sub = parser.add_subparsers(dest="log_command", required=True, metavar="COMMAND")
    run_help = "a run log of `telesar hw ... --log`, or a fig5, fig7 or bilateral CSV"
    for name, func, text in (
        ("summary", summary, "duration, faults and when, tracking [mm], loop timing [us]"),
        ("plot", plot, "PNGs: tracking, torques, wrench, supervisor state, timing"),
        ("export", export, "an MCAP file of a run log, for Foxglove and the ROS 2 tools"),
    ):
        p = sub.add_parser(name, help=text, description=text)
        p.add_argument("run", type=existing_file, metavar="RUN", help=run_help)
        p.set_defaults(func=func)
    json_option(sub.choices["summary"], "one object (keys carry units: _s, _mm, _us)")
    outputs(sub.choices["summary"], files=("json",), inputs=("run",))
    sub.choices["plot"].add_argument(
        "--out", required=True, type=Path, metavar="DIR", help="folder of the PNGs (created)"
    )
    outputs(sub.choices["plot"], folders=("out",), inputs=("run",))
    sub.choices["export"].add_argument(
        "--mcap", required=True, type=new_file, metavar="FILE", help="MCAP file to write"
    )
    outputs(sub.choices["export"], files=("mcap",), inputs=("run",))
