"""Typed arguments of the ``telesar`` command line, shared by every subcommand.

Each helper is an argparse ``type``: it returns the value or raises
:class:`argparse.ArgumentTypeError`, which argparse reports as
``telesar fig5: error: argument --jobs: expected an integer >= 1, got '0'`` (exit code 2).
:class:`Parser` shows every option's default in its help.
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable
from pathlib import Path


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Appends "(default: ...)" to each option's help, unless the help already states its
    default or there is none to state (None, or False of a flag)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if "default" in text or action.default is None or action.default is False:
            return text
        return super()._get_help_string(action)


class _Renamed(argparse.Action):
    """An option's former name: stores into the new option's dest and warns (one line) that
    the name changed, so yesterday's command lines still run."""

    def __init__(self, option_strings, dest, new: str = "", **kwargs) -> None:
        self.new = new
        super().__init__(option_strings, dest, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        import warnings

        warnings.warn(f"{option_string} is now {self.new}: {option_string} will go",
                      FutureWarning, stacklevel=2)  # fmt: skip
        setattr(namespace, self.dest, values)


def renamed(p: argparse.ArgumentParser, old: str, new: str, dest: str, type_) -> None:
    """Keeps ``old`` (hidden from --help) as a deprecated spelling of the option ``new``."""
    p.add_argument(old, dest=dest, type=type_, action=_Renamed, new=new, help=argparse.SUPPRESS,
                   default=argparse.SUPPRESS)  # fmt: skip


PACE_RANGE = (1e-3, 1e6)  # simulated s per wall s: slower would seem to hang, faster is none


def pace(text: str) -> float:
    """A pace in PACE_RANGE (simulated or logged s per wall s)."""
    value = positive_float(text)
    lo, hi = PACE_RANGE
    if not lo <= value <= hi:
        raise argparse.ArgumentTypeError(f"expected a pace in [{lo:g}, {hi:g}], got {text!r}")
    return value


def pace_option(
    p: argparse.ArgumentParser,
    what: str,
    default: float | None = 1.0,
    help_tail: str = "",
    old: str | None = None,
) -> None:
    """``--pace X``: the one name of "how many simulated (or logged) seconds per wall second"
    on every command that shows a run in the viewer; ``old`` its former name there."""
    p.add_argument("--pace", type=pace, default=default, metavar="X",
                   help=f"{what} s per wall s{help_tail}")  # fmt: skip
    if old:
        renamed(p, old, "--pace", "pace", pace)


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose help gives the defaults; its subparsers are Parsers too."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)


def _number(text: str, kind: type) -> float | int:
    """``text`` as a ``kind`` (int or float), or the argparse error naming what was expected."""
    try:
        return kind(text)
    except ValueError:
        what = "an integer" if kind is int else "a number"
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None


def finite_float(text: str) -> float:
    """A finite number (not inf or nan)."""
    value = _number(text, float)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def nonnegative_float(text: str) -> float:
    """A finite number >= 0."""
    value = finite_float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return value


def probability(text: str) -> float:
    """A number in [0, 1)."""
    value = finite_float(text)
    if not 0.0 <= value < 1.0:
        raise argparse.ArgumentTypeError(f"expected a probability in [0, 1), got {text!r}")
    return value


def positive_float(text: str) -> float:
    """A finite number > 0: durations [s], gains (Md [kg], Bd [N s/m], Kd [N/m])."""
    value = _number(text, float)
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return value


def int_range(low: int, high: int | None = None, meaning: str = "") -> Callable[[str], int]:
    """An integer in [low, high] (no upper bound for high=None); ``meaning`` explains the range
    in the error, e.g. "-1: not pinned"."""

    def parse(text: str) -> int:
        value = _number(text, int)
        if value < low or (high is not None and value > high):
            bounds = f">= {low}" if high is None else f"in {low}..{high}"
            note = f" ({meaning})" if meaning else ""
            raise argparse.ArgumentTypeError(f"expected an integer {bounds}{note}, got {text!r}")
        return value

    parse.__name__ = f"int_range({low}, {high})"
    return parse


positive_int = int_range(1)
nonnegative_int = int_range(0)
port = int_range(0, 65535, "0: any free port")
priority = int_range(0, 99, "SCHED_FIFO priority, 0: none")
cpu = int_range(-1, (os.cpu_count() or 1) - 1, f"-1: not pinned, else one of {os.cpu_count()} CPUs")


def address(text: str) -> tuple[str, int]:
    """HOST:PORT (a UDP peer), the port in 1..65535."""
    host, sep, number = text.rpartition(":")
    if not sep or not host:
        raise argparse.ArgumentTypeError(f"expected HOST:PORT, got {text!r}")
    return host, int_range(1, 65535)(number)


def scheduler_address(text: str) -> str:
    """A Dask scheduler's address, [scheme://]host:port (telesar.experiments.sweep)."""
    from telesar.experiments.cells import check_address

    try:
        return check_address(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def can_interface(text: str) -> str:
    """The name of a python-can interface ("socketcan", "pcan", "virtual", ...)."""
    from can.interfaces import VALID_INTERFACES

    if text not in VALID_INTERFACES:
        names = ", ".join(sorted(VALID_INTERFACES))
        raise argparse.ArgumentTypeError(f"expected a python-can interface ({names}), got {text!r}")
    return text


def existing_file(text: str) -> Path:
    """The path of a file that exists."""
    path = Path(text)
    if not path.is_file():
        reason = ("is a folder" if path.is_dir() else
                  "is not a regular file" if path.exists() else "does not exist")  # fmt: skip
        raise argparse.ArgumentTypeError(f"expected an existing file, got {text!r} ({reason})")
    return path


def new_file(text: str) -> Path:
    """The path of a file to write, in a folder that exists."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"expected a file to write, got {text!r} (a folder)")
    if not path.parent.is_dir():
        raise argparse.ArgumentTypeError(
            f"expected a file in an existing folder, got {text!r} (no folder {str(path.parent)!r})"
        )
    return path


STDOUT = "-"  # --json without a file: the JSON alone on stdout


def json_target(text: str) -> Path | str:
    """``-`` (stdout) or a file to write (:func:`new_file`)."""
    return STDOUT if text == STDOUT else new_file(text)


def json_option(p: argparse.ArgumentParser, what: str) -> None:
    """``--json [FILE]``, one option on every command that reports JSON: ``what`` into FILE
    (the table still printed), or alone on stdout without one (``-`` too)."""
    p.add_argument("--json", nargs="?", const=STDOUT, type=json_target, metavar="FILE",
                   help=f"{what} as JSON: into FILE, or alone on stdout without one")  # fmt: skip


def write_json(target: Path | str, text: str) -> None:
    """JSON ``text`` to ``--json``'s target: stdout, or the file (then says where)."""
    if target == STDOUT:
        print(text, end="")
        return
    Path(target).write_text(text)
    print(f"wrote {target}")


def outputs(p: argparse.ArgumentParser, files: tuple[str, ...] = (),
            folders: tuple[str, ...] = (), inputs: tuple[str, ...] = ()) -> None:  # fmt: skip
    """Declares the options of ``p`` (by dest) that name what the command writes: ``files``
    and ``folders``; and the ``inputs`` it reads. :func:`check_outputs` applies the rule of
    every command: an existing file, or a folder with something in it, is refused unless
    ``--overwrite`` (which this adds) is given, and an input is never written onto."""
    p.add_argument("--overwrite", action="store_true",
                   help="replace existing outputs (default: refuse them)")  # fmt: skip
    p.set_defaults(output_files=files, output_folders=folders, input_files=inputs)


PACKAGE = Path(__file__).resolve().parents[1]  # the installed package (telesar): its bundled files


def _same(a: Path, b: Path) -> bool:
    """One file under two names: the same path, or a hard or symbolic link to it."""
    if a.resolve() == b.resolve():
        return True
    return a.exists() and b.exists() and os.path.samefile(a, b)


def _inside_package(path: Path) -> bool:
    return path.resolve() == PACKAGE or PACKAGE in path.resolve().parents


def _output_files(args: argparse.Namespace) -> dict[str, Path]:
    """option -> the file it writes; ValueError for one that exists, without --overwrite."""
    written = {}
    for dest in getattr(args, "output_files", ()):
        if (path := getattr(args, dest, None)) not in (None, STDOUT):
            written[_option(dest)] = Path(path)
            if Path(path).exists() and not args.overwrite:
                raise ValueError(f"{_option(dest)} {path} exists: choose another or --overwrite")
    return written


def _output_folders(args: argparse.Namespace) -> dict[str, Path]:
    """option -> the folder it writes into; ValueError for a file, or for a folder with files
    in it without --overwrite."""
    written = {}
    for dest in getattr(args, "output_folders", ()):
        if (path := getattr(args, dest, None)) is None:
            continue
        folder = written[_option(dest)] = Path(path)
        if folder.exists() and not folder.is_dir():
            raise ValueError(f"{_option(dest)} {path} is a file: an output folder is a folder")
        if folder.is_dir() and any(folder.iterdir()) and not args.overwrite:
            raise ValueError(f"{_option(dest)} {path} holds files already: choose an "
                             "empty or new folder, or --overwrite")  # fmt: skip
    return written


def check_outputs(args: argparse.Namespace) -> None:
    """ValueError (one line) where a command's outputs (:func:`outputs`) break the rule; the
    bundled files of the package (its models, robots, profiles) are never written either."""
    written = _output_files(args) | _output_folders(args)
    for option, path in written.items():
        if _inside_package(path):
            raise ValueError(f"{option} {path} is inside the telesar package ({PACKAGE}): its "
                             "bundled files are never written, even with --overwrite")  # fmt: skip
    sources = [(d, getattr(args, d, None)) for d in getattr(args, "input_files", ())]
    for dest, source in (s for s in sources if s[1] is not None):
        for option, path in written.items():
            if _same(path, Path(source)):
                raise ValueError(f"{option} {path} is the input {_option(dest)}: never written "
                                 "onto, even with --overwrite")  # fmt: skip


def _option(dest: str) -> str:
    """How the user wrote the option of ``dest`` ("--json"; a positional as its name)."""
    return dest.upper() if dest == "run" else "--" + dest.replace("_", "-")


def network_options(p: argparse.ArgumentParser, what: str) -> None:
    """--delay, --jitter, --loss: a network emulated at the master's end (telesar.bilateral.
    channel.Network)."""
    p.add_argument("--delay", type=nonnegative_float, default=0.0, metavar="S",
                   help=f"[s] round-trip delay ({what})")  # fmt: skip
    p.add_argument("--jitter", type=nonnegative_float, default=0.0, metavar="R",
                   help="each way's latency spread, a fraction of its delay")  # fmt: skip
    p.add_argument("--loss", type=probability, default=0.0, metavar="P",
                   help="fraction of packets lost, each way")  # fmt: skip


def viewer_options(p: argparse.ArgumentParser) -> None:
    """``--viewer`` and ``--pace`` (formerly ``--viewer-pace``) of a command that runs a
    simulation (:func:`telesar.viewer.watch.watching` shows it)."""
    help_text = "watch it run in MuJoCo's viewer (paced; offscreen frames without a display)"
    p.add_argument("--viewer", action="store_true", help=help_text)
    pace_option(p, "with --viewer: simulated", old="--viewer-pace")
