"""Every optional dependency, hidden, is refused by the commands that need it in one line that
says what to install, with exit status 2 and no traceback; the main job needs none of them."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from telesar.optional import OPTIONAL, MissingDependency, install_hint, require

ROOT = Path(__file__).resolve().parents[1]
OPENARM_TOML = ROOT / "python" / "telesar" / "robots" / "openarm.toml"
SCHEDULER = ["--scheduler", "tcp://127.0.0.1:9"]
# (hidden module, a command that needs it); the command is refused before any work starts.
COMMANDS = [
    ("distributed", ["reproduce", "--out", "{tmp}", *SCHEDULER]),
    ("distributed", ["fig5", "--out", "{tmp}", *SCHEDULER]),
    ("distributed", ["bilateral", "--out", "{tmp}", *SCHEDULER]),
    ("distributed", ["stability-map", "--out", "{tmp}", *SCHEDULER]),
    ("pinocchio", ["bench", "--quick"]),
    ("openarm_mujoco", ["fig5", "--robot", "openarm-left", "--out", "{tmp}"]),
    ("openarm_mujoco", ["elbow", "--robot", "openarm-right", "--out", "{tmp}"]),
    ("openarm_mujoco", ["hw", "check", "--config", str(OPENARM_TOML), "--sim"]),
]
# A fresh interpreter with ``module`` hidden: `import module` raises ModuleNotFoundError.
HIDDEN = (
    "import sys; sys.modules[sys.argv[1]] = None; from telesar.cli import main; "
    "sys.exit(main(sys.argv[2:]))"
)


def _run_hidden(module: str, argv: list[str]) -> subprocess.CompletedProcess:
    command = [sys.executable, "-c", HIDDEN, module, *argv]
    return subprocess.run(command, capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize(("module", "argv"), COMMANDS, ids=lambda v: " ".join(v)[:40])
def test_a_command_without_its_optional_dependency_says_what_to_install(module, argv, tmp_path):
    run = _run_hidden(module, [a.replace("{tmp}", str(tmp_path / "out")) for a in argv])
    assert run.returncode == 2, run.stderr
    assert run.stdout == ""
    assert run.stderr.count("\n") == 1 and "Traceback" not in run.stderr, run.stderr
    assert run.stderr == f"telesar {argv[0]}: {install_hint(module)}\n"
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_every_optional_dependency_has_a_command_that_is_tested_without_it():
    assert {module for module, _ in COMMANDS} == set(OPTIONAL)


def test_every_hint_names_an_extra_that_installs_that_distribution():
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = extras["optional-dependencies"]
    for dep in OPTIONAL.values():
        assert any(r.startswith(dep.distribution) for r in extras[dep.extra]), dep
    # The tests install every extra, by name (one pin for each, in its extra).
    assert any(
        set(OPTIONAL[m].extra for m in OPTIONAL) <= set(_extras_of(r)) for r in extras["test"]
    )


def _extras_of(requirement: str) -> list[str]:
    """The extras of a requirement on telesar itself, "telesar[a,b]" -> ["a", "b"]."""
    name, _, rest = requirement.partition("[")
    return rest.rstrip("]").split(",") if name == "telesar" else []


def test_require_imports_or_says_how_to_install(monkeypatch):
    assert require("distributed").__name__ == "distributed"
    for name in ("openarm_mujoco", "openarm_mujoco.v2"):  # hidden, even if imported already
        monkeypatch.setitem(sys.modules, name, None)
    with pytest.raises(MissingDependency, match=r"pip install 'telesar\[openarm\]'$"):
        require("openarm_mujoco.v2")
    with pytest.raises(ValueError, match="'numpy' is not an optional dependency"):
        require("numpy")
