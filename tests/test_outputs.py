"""One rule for every output of the command line: an existing file, or a folder with something
in it, is refused unless --overwrite is given, and an input is never written onto."""

from __future__ import annotations

import argparse

import pytest

from telesar.cli import build_parser, main
from telesar.commands.args import check_outputs
from telesar.hw.config import ROBOT_TOML
from telesar.models import ARM_XML

FOLDER_COMMANDS = ["fig5", "fig7", "elbow", "bilateral", "stability-map", "reproduce"]
WRITES = ("out", "json", "log", "mcap", "screenshot")  # the options that name an output


def _file_commands(tmp_path) -> list[list[str]]:
    run = tmp_path / "run.csv"
    run.write_text("t\n0\n")
    return [
        ["export-arm", "--out"],
        ["bench", "--json"],
        ["hw", "bench", "--sim", "--json"],
        ["hw", "impedance", "--sim", "--log"],
        ["sim", "--log"],
        ["sim", "--screenshot"],
        ["replay", str(run), "--screenshot"],
        ["log", "export", str(run), "--mcap"],
    ]


def test_an_existing_output_file_is_refused_without_overwrite(tmp_path, capsys):
    existing = tmp_path / "existing"
    existing.write_text("keep me")
    for argv in _file_commands(tmp_path):
        assert main([*argv, str(existing)]) == 2, argv
        err = capsys.readouterr().err
        assert f"{argv[-1]} {existing} exists: choose another or --overwrite" in err, argv
        assert existing.read_text() == "keep me"


@pytest.mark.parametrize("command", FOLDER_COMMANDS)
def test_a_folder_with_files_is_refused_without_overwrite(tmp_path, capsys, command):
    (tmp_path / "kept.csv").write_text("keep me")
    assert main([command, "--out", str(tmp_path)]) == 2
    assert "holds files already: choose an empty or new folder, or --overwrite" in (
        capsys.readouterr().err
    )
    assert (tmp_path / "kept.csv").read_text() == "keep me"
    plot = ["log", "plot", str(tmp_path / "kept.csv"), "--out", str(tmp_path)]
    assert main(plot) == 2
    assert f"--out {tmp_path} holds files already" in capsys.readouterr().err


def test_an_input_is_never_written_onto_even_with_overwrite(tmp_path, capsys):
    run = tmp_path / "run.csv"
    run.write_text("t\n0\n")
    model = tmp_path / "arm.xml"
    model.write_text(ARM_XML.read_text())
    config = tmp_path / "robot.toml"
    config.write_text(ROBOT_TOML.read_text())
    for argv, option, source in [
        (["log", "export", str(run), "--mcap", str(run)], "--mcap", "RUN"),
        (["export-arm", "--model", str(model), "--out", str(model)], "--out", "--model"),
        (["hw", "impedance", "--sim", "--config", str(config), "--log", str(config)], "--log",
         "--config"),
        (["sim", "--model", str(model), "--log", str(model)], "--log", "--model"),
        (["replay", str(run), "--screenshot", str(run)], "--screenshot", "RUN"),
    ]:  # fmt: skip
        assert main([*argv, "--overwrite"]) == 2, argv
        err = capsys.readouterr().err
        assert f"{option} " in err and f"is the input {source}: never written onto" in err
    assert run.read_text() == "t\n0\n" and model.read_text() == ARM_XML.read_text()


def test_a_link_to_an_input_and_the_bundled_files_are_never_written(tmp_path, capsys):
    """An input under another name (a hard link) is the input; a bundled file of the package
    (the default arm export-arm reads, a robot's configuration) is never an output."""
    run = tmp_path / "run.csv"
    run.write_text("t\n0\n")
    (tmp_path / "h.mcap").hardlink_to(run)
    assert main(["log", "export", str(run), "--mcap", str(tmp_path / "h.mcap"), "--overwrite"]) == 2
    assert "is the input RUN: never written onto" in capsys.readouterr().err
    for argv in (["export-arm", "--out", str(ARM_XML)],
                 ["hw", "gravity", "--sim", "--log", str(ROBOT_TOML)]):  # fmt: skip
        # The rule alone (check_outputs): were it broken, nothing bundled is written here.
        args = build_parser().parse_args([*argv, "--overwrite"])
        with pytest.raises(ValueError, match="is inside the telesar package"):
            check_outputs(args)
    (tmp_path / "afile").write_text("x")
    assert main(["fig5", "--out", str(tmp_path / "afile")]) == 2
    assert "is a file: an output folder is a folder" in capsys.readouterr().err


def test_every_command_that_writes_declares_its_outputs():
    """Walks the whole command line: an option named like an output is declared (so the rule
    applies to it), and every command with outputs takes --overwrite."""
    missing = []
    for name, parser in _commands(build_parser()):
        declared = set(parser.get_default("output_files") or ()) | set(
            parser.get_default("output_folders") or ()
        )
        for action in parser._actions:
            if action.dest in WRITES and action.dest not in declared and _writes(action):
                missing.append(f"{name} --{action.dest}")
        if declared:
            assert any(a.dest == "overwrite" for a in parser._actions), name
    assert not missing, missing


def _writes(action: argparse.Action) -> bool:
    """An option that names a path to write (not `log summary --json`, a switch)."""
    return action.nargs != 0


def _commands(parser: argparse.ArgumentParser, prefix: str = "telesar"):
    """(name, parser) of every command and subcommand."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield f"{prefix} {name}", sub
                yield from _commands(sub, f"{prefix} {name}")
