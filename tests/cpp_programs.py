"""The C++ programs the tests run: the benchmark programs installed with the wheel (telesar/bin:
telesar_bench, telesar_timer_floor, telesar_host_alloc), and the tests' own programs (the control,
teleop and bilateral ticks' allocation counts, the core's argument checks), which users never get:
the tests build those from this checkout's sources, once a session, into build/cpp-tests
(CMakeLists.txt: TELESAR_BUILD_TESTS, without the Python module; incremental on a rerun)."""

from __future__ import annotations

import functools
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BUILD = ROOT / "build" / "cpp-tests"
TEST_PROGRAMS = (
    "telesar_core_alloc",
    "telesar_teleop_alloc",
    "telesar_bilateral_alloc",
    "telesar_core_checks",
)


def program(name: str) -> Path:
    """The path of the C++ program ``name``: a test program built here, or one of the wheel's."""
    if name in TEST_PROGRAMS:
        return _built() / name
    from telesar import _core

    exe = Path(_core.__file__).resolve().parent / "bin" / name
    assert exe.exists(), f"{name} is built with TELESAR_BUILD_BENCHMARKS (pyproject.toml)"
    return exe


def _which(name: str) -> str | None:
    """A tool of this environment (the test extra's cmake and ninja), else of the PATH."""
    return shutil.which(name, path=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")


def _cmake(*args: str) -> None:
    """Runs CMake; a failed build fails the test with the compiler's output."""
    cmake = _which("cmake")
    if cmake is None:
        pytest.fail("cmake builds the C++ test programs: pip install '.[test]'")
    run = subprocess.run([cmake, *args], capture_output=True, text=True)
    if run.returncode != 0:
        pytest.fail(f"cmake {' '.join(args)} failed:\n{run.stdout[-4000:]}\n{run.stderr[-4000:]}")


@functools.cache
def _built() -> Path:
    """The test programs, built (warnings as errors) the first time one is asked for."""
    if not (BUILD / "CMakeCache.txt").exists():
        ninja = _which("ninja")
        generator = ["-G", "Ninja", f"-DCMAKE_MAKE_PROGRAM={ninja}"] if ninja else []
        _cmake("-S", str(ROOT), "-B", str(BUILD), *generator, "-DCMAKE_BUILD_TYPE=Release",
               "-DTELESAR_PYTHON=OFF", "-DTELESAR_BUILD_TESTS=ON", "-DTELESAR_WERROR=ON",
               f"-DPython_EXECUTABLE={sys.executable}")  # fmt: skip
    _cmake("--build", str(BUILD), "--parallel", str(os.cpu_count() or 1),
           "--target", *TEST_PROGRAMS)  # fmt: skip
    return BUILD
