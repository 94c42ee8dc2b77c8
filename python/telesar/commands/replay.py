"""``telesar replay RUN``: a run log of ``telesar hw ... --log`` played back in the viewer
(:func:`telesar.viewer.replay.replay`)."""

from __future__ import annotations

import argparse

from telesar.commands.args import existing_file, new_file, outputs, pace_option, positive_float
from telesar.viewer.replay import replay


def command(args: argparse.Namespace) -> int:
    """``telesar replay``: plays the log, prints what was shown."""
    done = replay(
        args.run,
        speed=args.pace,
        headless=True if args.headless else None,
        screenshot=args.screenshot,
        max_seconds=args.max_seconds,
        lite=args.lite,
    )
    print(
        f"replayed {done['duration_s']:.3f} s of {args.run} in {done['frames']} frames "
        f"({done['view']}, {done['wall_s']:.1f} s)"
        + (f"; screenshot {done['screenshot']}" if done["screenshot"] else "")
    )
    return 0


def add_parser(commands) -> None:
    """Adds ``telesar replay`` to the ``telesar`` parser's ``commands``."""
    help_text = "play a run log (hw --log) back in MuJoCo's viewer"
    parser = commands.add_parser("replay", help=help_text, description=help_text)
    parser.add_argument("run", type=existing_file, metavar="RUN", help="run log of hw --log")
    pace_option(parser, "log", old="--speed")
    parser.add_argument(
        "--headless", action="store_true", help="render offscreen (no window; MUJOCO_GL=egl)"
    )
    parser.add_argument("--screenshot", type=new_file, metavar="PNG", help="last frame to write")
    outputs(parser, files=("screenshot",), inputs=("run",))
    parser.add_argument("--max-seconds", type=positive_float, metavar="S", help="wall time cap")
    parser.add_argument("--lite", action="store_true", help="no shadows nor reflections")
    parser.set_defaults(func=command)
