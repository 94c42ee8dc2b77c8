"""--viewer on the experiments and on telesar hw --sim (telesar.viewer.watch): the run shown as it
goes (children, tests/display.py), paced, and its numbers the same as unwatched."""

from __future__ import annotations

import time

import numpy as np
import pytest
from display import run_child, virtual_display  # noqa: F401 (the fixture)

from telesar.cli import main
from telesar.models import keyframe
from telesar.sim import MujocoArm
from telesar.sim.pace import Pace

TELESAR = "import sys; from telesar.cli import main; sys.exit(main(sys.argv[1:]))"


def test_a_watched_experiment_gives_the_same_numbers(tmp_path):
    watched, unwatched = tmp_path / "watched", tmp_path / "unwatched"
    argv = ["elbow", "--profile", "ideal"]
    done = run_child(TELESAR, *argv, "--out", str(watched), "--viewer", "--pace", "50")
    assert done.returncode == 0, done.stderr
    line = next(ln for ln in done.stdout.splitlines() if ln.startswith("viewer:"))
    frames = int(line.split()[1])
    assert frames > 10 and "offscreen" in line  # no display in the child: offscreen frames
    rtf = float(done.stdout.split("real-time factor of the control loop: ")[1].split()[0])
    assert rtf <= 50.5  # paced: at most 50 simulated s per wall s (unpaced it is ~100)
    assert run_child(TELESAR, *argv, "--out", str(unwatched)).returncode == 0
    csvs = sorted(p.name for p in unwatched.glob("*.csv"))
    assert len(csvs) == 3
    for name in csvs:
        assert (watched / name).read_bytes() == (unwatched / name).read_bytes(), name


@pytest.mark.slow
def test_a_simulated_hw_run_watched_in_a_window(virtual_display):  # noqa: F811
    if virtual_display is None:
        pytest.skip("no Xvfb: the window is tested where Debian's xvfb is installed")
    argv = ["hw", "impedance", "--sim", "--duration", "1.0", "--viewer"]
    start = time.monotonic()
    done = run_child(TELESAR, *argv, display=virtual_display)
    assert done.returncode == 0, done.stderr
    assert "in a window" in done.stdout
    assert time.monotonic() - start > 1.0  # paced: never faster than real time


def test_viewer_refusals(capsys):
    assert main(["hw", "gravity", "--duration", "0.1", "--viewer"]) == 2
    assert "--viewer shows the simulated drives' arm: add --sim" in capsys.readouterr().err
    assert main(["fig5", "--out", "unused", "--viewer", "--jobs", "2"]) == 2
    assert "drop --jobs" in capsys.readouterr().err


def test_a_paced_plant_never_runs_ahead_of_the_wall_clock():
    plant = MujocoArm("ideal")
    plant.reset(keyframe("fig4"))
    plant.pace = 10.0
    tau = plant.arm.gravity_torques(keyframe("fig4"))
    start = time.monotonic()
    for _ in range(300):  # 0.3 s simulated: at least 30 ms at 10x
        plant.step(tau)
    assert time.monotonic() - start >= 0.3 / 10.0 - 2e-3
    for bad in (-1.0, np.nan, np.inf, True):
        with pytest.raises(ValueError, match="pace"):
            Pace(bad)
    assert Pace().factor == 0.0
