"""telesar replay: a run log of `telesar hw impedance --sim --log` played offscreen and in a
window (children, tests/display.py); experiment CSVs refused; the subcommand's arguments."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from display import run_child, virtual_display  # noqa: F401 (the fixture)
from PIL import Image

from telesar.commands.replay import add_parser, command
from telesar.viewer.replay import replay


@pytest.fixture(scope="module")
def run_log(tmp_path_factory) -> Path:
    """A 0.3 s run log (300 ticks at 1 kHz) of the impedance command on simulated drives."""
    path = tmp_path_factory.mktemp("replay") / "impedance.csv"
    argv = ["hw", "impedance", "--sim", "--duration", "0.3", "--log", str(path)]
    done = subprocess.run(
        [sys.executable, "-m", "telesar", *argv], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    return path


def _parse(argv: list[str]) -> argparse.Namespace:
    """argv parsed by a parser holding only `replay`, as `telesar` adds it."""
    parser = argparse.ArgumentParser(prog="telesar")
    add_parser(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(argv)


def test_an_experiment_csv_is_refused_naming_what_it_lacks(tmp_path):
    fig7 = tmp_path / "fig7.csv"
    fig7.write_text("t,x_master,x_slave,error\n0,0.1,0.1,0\n0.001,0.1,0.1,0\n")
    with pytest.raises(ValueError, match=r"fig7 CSV.*no q0, q1, .*hw \.\.\. --log"):
        replay(fig7, headless=True)


def test_the_replay_subcommand_and_its_defaults(run_log, tmp_path):
    args = _parse(["replay", str(run_log)])
    assert (args.func, args.run, args.pace, args.headless) == (command, run_log, 1.0, False)
    assert args.screenshot is None and args.max_seconds is None and not args.lite
    png = tmp_path / "last.png"
    argv = ["replay", str(run_log), "--pace", "50", "--headless", "--screenshot", str(png)]
    args = _parse(argv + ["--max-seconds", "2", "--lite"])
    assert (args.pace, args.headless, args.screenshot, args.max_seconds) == (50.0, True, png, 2.0)
    with pytest.raises(SystemExit):
        _parse(["replay", str(run_log), "--pace", "0"])


# The command (argv[3:] its extra options) at 1000x, then a replay at 0.01x cut at 0.3 s of
# wall time; the report of each as one JSON line. argv: log, PNG.
REPLAY = """
import argparse, json, sys
from telesar.commands.replay import add_parser
from telesar.viewer.replay import replay

log, png = sys.argv[1], sys.argv[2]
parser = argparse.ArgumentParser(prog="telesar")
add_parser(parser.add_subparsers(dest="command"))
args = parser.parse_args(["replay", log, "--pace", "1000", "--screenshot", png, *sys.argv[3:]])
code = args.func(args)
capped = replay(log, speed=0.01, max_seconds=0.3, headless=args.headless or None, lite=True)
print(json.dumps({"code": code, "capped": {**capped, "screenshot": None}}))
"""


def _check_replay(done, png: Path, view: str) -> None:
    """The child's verdicts: exit 0, the command's line, the whole log shown, the cut one."""
    assert done.returncode == 0, done.stderr
    *lines, report = done.stdout.strip().splitlines()
    out = json.loads(report)
    assert out["code"] == 0
    assert lines[-1].startswith("replayed 0.299 s of ") and f"({view}, " in lines[-1]
    assert lines[-1].endswith(f"; screenshot {png}")
    # The first and the last row at least, whatever the frame rate; the cut replay: a part.
    assert out["capped"]["view"] == view and out["capped"]["frames"] >= 1
    assert out["capped"]["duration_s"] < 0.299 and out["capped"]["wall_s"] < 30.0
    with Image.open(png) as image:
        pixels = np.asarray(image.convert("RGB"))
    assert pixels.shape[0] >= 300 and pixels.std() > 10.0  # a picture, not a blank


def test_a_headless_replay_plays_the_whole_log_offscreen(run_log, tmp_path):
    png = tmp_path / "last.png"
    done = run_child(REPLAY, str(run_log), str(png), "--headless", display=None)
    _check_replay(done, png, "offscreen")


def test_a_replay_under_xvfb_plays_in_a_window(run_log, tmp_path, virtual_display):  # noqa: F811
    if virtual_display is None:
        pytest.skip("Xvfb is not installed: no window test")
    png = tmp_path / "last.png"
    done = run_child(REPLAY, str(run_log), str(png), display=virtual_display)
    _check_replay(done, png, "window")
    assert "X Error" not in done.stderr
