"""telesar sim as a person uses it: a scripted Ctrl + right drag on the hand (the mouse's path,
through the view's perturb) and key presses, in lockstep, offscreen and in an Xvfb window
(children, tests/display.py); the screenshot has the arm; the logged response is the theory's.
"""

from __future__ import annotations

import argparse
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from display import run_child, virtual_display  # noqa: F401 (the fixture)
from PIL import Image

from telesar.commands.sim import add_parser
from telesar.logs import open_log
from telesar.logs.summary import summarize

SIM = "import sys; from telesar.cli import main; sys.exit(main(['sim', *sys.argv[1:]]))"
PULL_MM = 50  # [mm] the hand's grab point dragged along +x from 0.3 s to 1.2 s
SCRIPT = ["--lockstep", "--duration", "2.0", "--pull", "hand:0.05,0,0@0.3-1.2",
          "--key", "1.4:Down", "--key", "1.5:=", "--key", "1.6:-"]  # fmt: skip


def _parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="telesar")
    add_parser(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(argv)


def _arm_pixels(png) -> int:
    """Pixels of the arm's grey links and skin-coloured hand in a screenshot (the floor and the
    sky are blue)."""
    rgb = np.asarray(Image.open(png).convert("RGB")).astype(int)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    grey = (np.abs(r - g) < 12) & (np.abs(g - b) < 12) & (r > 90)
    skin = (r > 150) & (r > b + 40)
    return int(np.sum(grey | skin))


def _check_run(log_path, png) -> None:
    log = open_log(log_path)
    assert log.kind == "run" and log.meta["command"].startswith("sim")
    d, t = log.data, log.data["t"]
    p = log.stack("p_WT_", "xyz")
    p0, theory = log.stack("p_WT0_", "xyz"), log.stack("p_theory_", "xyz")
    F = log.stack("F_ext_WT_", ("fx", "fy", "fz"))
    pulled = (t > 0.4) & (t < 1.2)
    # The drag reached the controller as the force the wrist sensor measures, along +x.
    assert F[pulled, 0].max() > 2.0 and np.all(
        np.abs(F[pulled, 1:]).max(axis=0) < 0.5 * F[pulled, 0].max()
    )
    assert (p - p0)[pulled, 0].max() > 5e-3  # the hand gave way: mm
    # The response is the theory's (eq. 2 driven by the measured force): 5 % of the deflection.
    deflection = np.abs(p - p0)[:, 0].max()
    assert np.abs(p - theory)[:, 0].max() < 0.05 * deflection
    # Released, it came back; the keys: Bd / 1.25 at 1.4 s, the strategy at 1.5, the observer.
    assert abs(p[-1, 0] - p0[-1, 0]) < 0.1 * deflection
    np.testing.assert_allclose(d["Bd"][t < 1.3], 30.0)
    np.testing.assert_allclose(d["Bd"][t > 1.45], 30.0 / 1.25)
    assert set(d["strategy"][t < 1.4]) == {0} and set(d["strategy"][t > 1.55]) == {1}
    assert not d["observer"][t < 1.55].any() and d["observer"][t > 1.65].all()
    # The log tools read it.
    assert summarize(log)["ticks"] == len(d) > 1900
    assert _arm_pixels(png) > 2000


def test_a_scripted_push_offscreen_follows_the_theory(tmp_path):
    log, png = tmp_path / "sim.csv", tmp_path / "sim.png"
    done = run_child(SIM, *SCRIPT, "--headless", "--log", str(log), "--screenshot", str(png))
    assert done.returncode == 0, done.stderr
    assert "offscreen" in done.stdout and "screenshot" in done.stdout
    assert done.stdout.count("tool-target [mm]") >= 4  # the terminal lines, every 0.5 s
    _check_run(log, png)


@pytest.mark.slow
def test_a_scripted_push_in_a_window_under_xvfb(tmp_path, virtual_display):  # noqa: F811
    if virtual_display is None:
        pytest.skip("no Xvfb: the window is tested where Debian's xvfb is installed")
    log, png = tmp_path / "sim.csv", tmp_path / "window.png"
    shot = ["--screenshot", str(png), "--screenshot-at", "0.9"]  # mid-pull: the force drawn
    done = run_child(SIM, *SCRIPT, "--log", str(log), *shot, display=virtual_display)
    assert done.returncode == 0, done.stderr
    assert "window" in done.stdout
    _check_run(log, png)
    # TELESAR_SCREENSHOTS=docs/images pytest ... : the README's picture, from this run.
    if os.environ.get("TELESAR_SCREENSHOTS"):
        shutil.copy(png, Path(os.environ["TELESAR_SCREENSHOTS"]) / "telesar_sim.png")


def test_the_arguments_are_checked():
    args = _parse(["sim", "--pull", "hand:0.01,0,0@0.5-1", "--key", "2:Up"])
    assert args.pull[0].body == "hand" and args.pull[0].end == 1.0
    assert args.key == [(2.0, "Up")] and args.profile == "ideal" and args.pace is None
    bad_pulls = (["--pull", "hand:0.01,0@0.5-1"], ["--pull", "hand:0.01,0,0@1-0.5"])
    bad_others = (["--key", "1:F13"], ["--key", "x:Up"], ["--Bd", "-1"], ["--pace", "0"])
    for bad in bad_pulls + bad_others:
        with pytest.raises(SystemExit):
            _parse(["sim", *bad])


def test_openarm_pushed_offscreen(tmp_path):
    log_path, png = tmp_path / "openarm.csv", tmp_path / "openarm.png"
    argv = ["--robot", "openarm-left", "--lockstep", "--duration", "1.5", "--headless",
            "--pull", "hand:0.05,0,0@0.2-1.0", "--log", str(log_path), "--screenshot", str(png),
            "--screenshot-at", "0.8"]  # fmt: skip
    done = run_child(SIM, *argv)
    assert done.returncode == 0, done.stderr
    assert "position servo" in done.stderr  # OpenArm's servos run as motors, and it is said
    log = open_log(log_path)
    t = log.data["t"]
    e = (log.stack("p_WT_", "xyz") - log.stack("p_WT0_", "xyz"))[:, 0]
    theory = (log.stack("p_theory_", "xyz") - log.stack("p_WT0_", "xyz"))[:, 0]
    assert e[(t > 0.5) & (t < 1.0)].min() > 0.01  # the hand gave way along the pull: > 10 mm
    assert np.abs(e - theory).max() < 0.05 * np.abs(e).max()
    frame = np.asarray(Image.open(png).convert("L"), dtype=float)
    assert frame.std() > 10  # the arm against the background, not an empty frame


@pytest.mark.parametrize(
    ("body", "why"),
    [("nobody", "is not in the scene"), ("world", "is not a body of the arm that a joint moves"),
     ("base", "is not a body of the arm that a joint moves")],
)  # fmt: skip
def test_a_pull_on_a_body_it_cannot_move_is_refused_by_name(capsys, body, why):
    from telesar.cli import main

    argv = ["sim", "--headless", "--lockstep", "--duration", "0.1", "--pull", f"{body}:0,1,0@0-0.1"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--pull: body '{body}' {why}: pull one of [" in err
    assert "'hand'" in err


def test_lockstep_is_never_paced_and_refuses_a_pace(capsys):
    from telesar.cli import main

    assert main(["sim", "--headless", "--lockstep", "--pace", "0.01", "--duration", "0.1"]) == 2
    assert "--pace paces a run on the wall clock; --lockstep gates it" in capsys.readouterr().err
