"""The telesar command line."""

from __future__ import annotations

import argparse
import io
import os
import subprocess
import sys
from importlib import metadata
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import telesar
from telesar.cli import _print_table, build_parser, main, progress
from telesar.experiments.reproduce import summary

# Each bad value: the command, the option, what the error says was expected.
BAD_OPTIONS = [
    (["hw", "gravity", "--sim"], "--duration", "inf", "a finite number > 0"),
    (["hw", "gravity", "--sim"], "--duration", "nan", "a finite number > 0"),
    (["hw", "gravity", "--sim"], "--duration", "0", "a finite number > 0"),
    (["hw", "gravity", "--sim"], "--duration", "-1", "a finite number > 0"),
    (["hw", "impedance", "--sim"], "--duration", "two", "a number"),
    (["hw", "bench", "--sim"], "--duration", "inf", "a finite number > 0"),
    (["fig5", "--out", "unused"], "--jobs", "-1", "an integer >= 0"),
    (["fig5", "--out", "unused"], "--scheduler", "nowhere", "a scheduler address"),
    (["bilateral", "--out", "unused"], "--scheduler", "tcp://a", "a scheduler address"),
    (["bilateral", "--out", "unused"], "--slave-stiffness", "0", "a finite number > 0"),
    (["hw", "teleop", "--sim"], "--playout", "-1", "a number >= 0"),
    (["reproduce", "--out", "unused"], "--scheduler", "a b:1", "a scheduler address"),
    (["validate"], "--states", "0", "an integer >= 1"),
    (["sim"], "--pace", "1e-9", "a pace in [0.001, 1e+06]"),
    (["validate"], "--seed", "-1", "an integer >= 0"),
    (["hw", "impedance", "--sim"], "--Md", "nan", "a finite number > 0"),
    (["hw", "impedance", "--sim"], "--Bd", "inf", "a finite number > 0"),
    (["hw", "impedance", "--sim"], "--Kd", "-300", "a finite number > 0"),
    (["hw", "teleop", "--sim"], "--port", "65536", "an integer in 0..65535"),
    (["hw", "gravity", "--sim"], "--cpu", str(os.cpu_count()), "an integer in -1.."),
    (["hw", "gravity", "--sim"], "--priority", "100", "an integer in 0..99"),
    (["hw", "bench", "--sim"], "--priority", "-1", "an integer in 0..99"),
    (["hw", "gravity", "--sim"], "--config", "/no/robot.toml", "a configuration file or a bundled"),
    (["info"], "--model", "/no/arm.xml", "an existing file"),
    (["bench", "--native"], "--arm", "/no/arm.txt", "an existing file"),
    (["bench", "--native"], "--repeat", "10", "an integer >= 10000"),
    (["hw", "gravity", "--sim"], "--log", "/no/folder/run.csv", "a file in an existing folder"),
    (["bench"], "--json", "/no/folder/b.json", "a file in an existing folder"),
    (["export-arm"], "--out", "/", "a file to write"),
]


def test_bilateral_refuses_a_method_or_stiffness_its_architecture_has_not(tmp_path, capsys):
    base = ["bilateral", "--out", str(tmp_path), "--scenario", "wall"]
    assert main([*base, "--method", "wave"]) == 2  # every architecture: wave is force reflection's
    assert "needs --architecture force_reflecting" in capsys.readouterr().err
    argv = [*base, "--architecture", "impedance_bilateral", "--slave-stiffness", "1500"]
    assert main(argv) == 2
    assert "following slave" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())  # refused before anything ran


def test_info_prints_joints_limits_and_tool_pose(capsys):
    assert main(["info"]) == 0
    out = capsys.readouterr().out
    for name in telesar.load_arm().joint_names:
        assert name in out
    assert "tool pose at keyframe 'fig4': position [m] [ 0.36 -0.2   1.1 ]" in out
    assert "145.0" in out  # elbow flexion limit [deg]


def test_validate_passes_on_the_bundled_arm(capsys):
    assert main(["validate", "--states", "200", "--seed", "3"]) == 0
    out = capsys.readouterr().out
    assert "200 random states" in out and "FAIL" not in out
    assert "mass_matrix" in out


def test_bad_model_is_reported_not_raised(capsys, tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body/></mujoco>")
    assert main(["info", "--model", str(bad)]) == 2
    assert "telesar info:" in capsys.readouterr().err
    assert main(["info", "--tool-site", "nope"]) == 2
    assert "unknown site 'nope'" in capsys.readouterr().err
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    assert main(["fig7", "--out", str(blocker / "sub"), "--profile", "ideal"]) == 2
    assert "telesar fig7:" in capsys.readouterr().err


def test_console_entry_point_runs():
    run = subprocess.run([sys.executable, "-m", "telesar", "info"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "shoulder_yaw" in run.stdout


def test_a_bad_mujoco_gl_is_one_line_not_a_traceback():
    """MuJoCo's import refuses MUJOCO_GL=foo: the command line says so in one line (exit 2), a
    program gets an ImportError saying what to set."""
    env = dict(os.environ, MUJOCO_GL="foo")
    script = Path(sys.executable).with_name("telesar")
    if script.exists():  # the console script of this environment
        run = subprocess.run([str(script), "info"], capture_output=True, text=True, env=env)
        assert run.returncode == 2 and run.stdout == ""
        assert run.stderr.splitlines() == [
            "telesar: MuJoCo could not be imported: invalid value for environment variable "
            "MUJOCO_GL: foo (set MUJOCO_GL to egl, glfw or osmesa, or unset it)"
        ]
    run = subprocess.run([sys.executable, "-c", "import telesar"], capture_output=True, text=True,
                         env=env)  # fmt: skip
    assert run.returncode == 1
    assert run.stderr.splitlines()[-1] == (
        "ImportError: telesar needs MuJoCo, which could not be imported: invalid value for "
        "environment variable MUJOCO_GL: foo (set MUJOCO_GL to egl, glfw or osmesa, or unset it)"
    )


def test_export_arm_writes_a_file_the_core_reads(tmp_path, capsys):
    path = tmp_path / "arm.txt"
    assert main(["export-arm", "--out", str(path)]) == 0
    arm, other = telesar.load_arm(), telesar.ArmModel.load(path)
    q = telesar.keyframe("fig4")
    np.testing.assert_array_equal(other.tool_pose(q), arm.tool_pose(q))
    assert "wrote" in capsys.readouterr().out


@pytest.mark.parametrize(("command", "option", "value", "expected"), BAD_OPTIONS)
def test_bad_option_is_an_argparse_error_naming_it(capsys, command, option, value, expected):
    with pytest.raises(SystemExit) as exit_:
        main([*command, f"{option}={value}"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert f"error: argument {option}: expected {expected}" in err
    assert f"got {value!r}" in err and "Traceback" not in err


def _options(parser: argparse.ArgumentParser, path: str = "telesar"):
    """(command path, action) of every option of every (sub)command."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _options(sub, f"{path} {name}")
        elif action.option_strings and action.dest not in ("help", "version"):
            yield path, action


def test_every_option_says_what_it_is_and_its_default():
    options = list(_options(build_parser()))
    assert len(options) > 60  # every command's
    for path, action in options:
        name = f"{path} {action.option_strings[0]}"
        if action.help == argparse.SUPPRESS:  # an option's former name (cli_args.renamed)
            continue
        assert action.help, f"{name} has no help"
        help_text = build_parser().formatter_class("telesar")._expand_help(action)
        if action.default not in (None, False):
            assert "default" in help_text, f"{name}: {help_text}"
        assert "None" not in help_text, f"{name}: {help_text}"
    units = {f"{p} {a.option_strings[0]}": a.help for p, a in options}
    assert units["telesar hw impedance --Bd"].startswith("[N s/m]")
    assert units["telesar hw gravity --duration"].startswith("[s]")


def test_one_name_and_one_meaning_per_idea_across_commands():
    """Defaults said one way; --jobs the same option wherever a sweep runs; the viewer's pace
    is --pace on every command that has one."""
    options = list(_options(build_parser()))
    for path, action in options:
        help_text = build_parser().formatter_class("telesar")._expand_help(action)
        assert "[default" not in help_text, f"{path} {action.option_strings[0]}: {help_text}"
    jobs = {p: a for p, a in options if "--jobs" in a.option_strings}
    sweeps = ("fig5", "bilateral", "stability-map", "reproduce")
    assert set(jobs) == {f"telesar {c}" for c in sweeps}
    assert len({(a.default, a.type) for a in jobs.values()}) == 1
    # --json: to stdout alone without a file, into the file with one, on every command.
    jsons = [a for _, a in options if "--json" in a.option_strings]
    assert len(jsons) == 3 and all(a.nargs == "?" and a.const == "-" for a in jsons)
    assert len({(a.type, a.metavar) for a in jsons}) == 1
    visible = {o for _, a in options if a.help != argparse.SUPPRESS for o in a.option_strings}
    assert "--pace" in visible and not {"--viewer-pace", "--speed"} & visible


def test_an_options_former_name_still_runs_and_says_the_new_one(tmp_path):
    with pytest.warns(FutureWarning, match="--viewer-pace is now --pace"):
        args = build_parser().parse_args(["fig5", "--out", "x", "--viewer-pace", "4"])
    assert args.pace == 4.0
    with pytest.warns(FutureWarning, match="--speed is now --pace"):
        run = tmp_path / "run.csv"
        run.write_text("t\n0\n")
        assert build_parser().parse_args(["replay", str(run), "--speed", "3"]).pace == 3.0


def test_version_is_the_package_metadata(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out == f"telesar {metadata.version('telesar')}\n"


def test_a_closed_pipe_ends_quietly():
    read, write = os.pipe()
    os.close(read)  # the reader is gone (`telesar info | head -0`)
    run = subprocess.run(
        [sys.executable, "-m", "telesar", "info"], stdout=write, stderr=subprocess.PIPE, text=True
    )
    os.close(write)
    assert run.returncode == 1 and run.stderr == ""


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_is_a_bar_on_a_terminal_and_lines_elsewhere():
    log, terminal = io.StringIO(), _Terminal()
    for stream in (log, terminal):
        progress(1, 4, "ideal x Bd=7.5", stream)
        progress(4, 4, "done", stream)
    assert log.getvalue() == "1/4 ideal x Bd=7.5\n4/4 done\n"
    assert terminal.getvalue().startswith("\r[#######.......................] 1/4 ideal")
    assert terminal.getvalue().count("\r") == 2 and terminal.getvalue().endswith("\n")


FIG5 = {"initial_displacement_m": 0.0309, "overshoot_measured": 0.5721,
        "overshoot_theory": 0.569, "rms_error_vs_theory": 0.0016, "settling_time_s": None,
        "off_axis_drift_m": 3e-5, "compensation": "none"}  # fmt: skip
FIG7 = {
    "max_error_m": 6.4e-4,
    "steady_state_error_m": 1e-5,
    "rms_error_m": 2.7e-4,
    "strategy": "pseudo_inverse",
    "mapping": None,
    "compensation": "momentum_observer",
}
ELBOW = {"hand_position_drift_m": 1.3e-3, "hand_orientation_drift_rad": np.radians(0.87),
         "swivel_amplitude_rad": np.radians(30.0), "swivel_tracking_rms_rad": np.radians(20.3),
         "mapping": None}  # fmt: skip


def test_tables_are_in_mm_and_deg_and_explain_their_columns(capsys):
    _print_table("fig5", ["profile", "axis"], [(["ideal", "x"], FIG5)])
    _print_table("elbow", ["profile", "variant"], [(["ideal", "pseudo_inverse"], ELBOW)])
    out = capsys.readouterr().out.splitlines()
    assert out[0].split() == [
        "profile",
        "axis",
        "x(0)",
        "[mm]",
        "overshoot",
        "theory",
        "rms",
        "error",
        "/",
        "x(0)",
        "settling",
        "[s]",
        "off-axis",
        "[mm]",
    ]
    assert out[1].split() == ["ideal", "x", "30.90", "0.572", "0.569", "0.0016", "-", "0.03"]
    notes = " ".join(out)
    assert "as a fraction of x(0)" in notes and "'-': not within the 2 s recorded" in notes
    row = next(line for line in out if line.startswith("ideal    pseudo_inverse"))
    assert row.split()[2:] == ["1.30", "0.87", "30.0", "20.30"]


def test_summary_has_no_python_none():
    case = SimpleNamespace(profile="ideal", axis="x", Bd=7.5, metrics=FIG5)
    fig7 = SimpleNamespace(profile="ideal", variant="pseudo_inverse", metrics=FIG7)
    elbow = SimpleNamespace(profile="ideal", variant="pseudo_inverse", metrics=ELBOW)
    text = summary([case], [fig7], [elbow], {"elbow": "strip_elbow.png"})
    assert "None" not in text
    assert "| ideal | none | x | 7.5 | 30.90 | 0.572 | 0.569 | 0.0016 | - | 0.03 |" in text
    assert "| ideal | pseudo_inverse | pseudo_inverse | none | momentum_observer | 0.64 |" in text
    assert "| ideal | pseudo_inverse | none | 1.30 | 0.87 | 30.0 | 20.30 |" in text
    assert "'-': not within the 2 s recorded" in text
