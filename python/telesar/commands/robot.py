"""Which arm a command runs on: ``--robot NAME`` or ``--model PATH [--tool-site S] [--base B]``,
and ``--redundant-joint J`` (fig5, fig7, elbow, sim); see :mod:`telesar.models.robots`."""

from __future__ import annotations

import argparse
import dataclasses

from telesar.commands.args import existing_file
from telesar.models.robots import ROBOTS, Robot, robot


def add_robot_options(p: argparse.ArgumentParser) -> None:
    """Adds the options that choose the arm."""
    p.add_argument("--robot", choices=ROBOTS, default="telesar",
                   help="the bundled arm or an arm of OpenArm (its published model)")  # fmt: skip
    p.add_argument("--model", type=existing_file, metavar="PATH",
                   help="MJCF of another arm instead (a wrist F/T sensor at site ft_sensor, a "
                   "keyframe fig4 to start from) (default: the --robot's)")  # fmt: skip
    p.add_argument("--tool-site", metavar="NAME", help="--model's tool site (default: tool)")
    p.add_argument("--base", metavar="BODY",
                   help="--model's body the arm starts below; every joint off the path to the "
                   "tool is locked (default: the world, one serial chain)")  # fmt: skip
    p.add_argument("--redundant-joint", metavar="JOINT",
                   help="the joint the elbow drives (the PD joint) (default: the robot's, or "
                   "--model's <text name=telesar_redundant_joint>)")  # fmt: skip


def robot_from_args(args: argparse.Namespace) -> Robot:
    """The arm the options chose; ValueError for --tool-site or --base without --model."""
    if args.model is None:
        if args.tool_site is not None or args.base is not None:
            raise ValueError("--tool-site and --base choose within --model: give --model PATH")
        chosen = robot(args.robot)
        if args.redundant_joint is not None:
            chosen = dataclasses.replace(chosen, redundant_joint=args.redundant_joint)
        return chosen
    return Robot.from_model(args.model, args.tool_site or "tool", args.base, args.redundant_joint)
