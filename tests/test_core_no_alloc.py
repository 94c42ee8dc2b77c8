"""The control tick in C++: no allocation (operator new is counted) and the NaN fail-safe."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted((ROOT / "cpp" / "src").glob("*.cpp"))


def _eigen_include() -> Path:
    prefix = subprocess.run(
        [sys.executable, "-m", "cmeel", "cmake"], capture_output=True, text=True, check=True
    ).stdout.strip()
    return Path(prefix) / "include" / "eigen3"


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("g++") is None, reason="needs a C++ compiler")
def test_tick_does_not_allocate_and_fails_safe(tmp_path):
    exe = tmp_path / "no_alloc"
    compile_cmd = [
        "g++",
        "-std=c++17",
        "-O1",
        "-Wall",
        "-Wextra",
        f"-I{ROOT / 'cpp' / 'include'}",
        f"-I{_eigen_include()}",
        str(ROOT / "tests" / "cpp" / "no_alloc.cpp"),
        *map(str, SOURCES),
        "-o",
        str(exe),
    ]
    subprocess.run(compile_cmd, check=True, capture_output=True, text=True)
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "allocations=0" in run.stdout
    assert "failsafe=1 failsafe_f=1 recovers=1 needs_sensor=1" in run.stdout
