"""The C++ test programs built with the wheel (TELESAR_BUILD_BENCHMARKS in pyproject.toml,
CMakeLists.txt): the control, teleop and host ticks' allocation counts and the core's argument
checks."""

from __future__ import annotations

from pathlib import Path


def program(name: str) -> Path:
    """The path of the C++ program ``name`` installed with the package (telesar/bin)."""
    from telesar import _core

    exe = Path(_core.__file__).resolve().parent / "bin" / name
    assert exe.exists(), f"{name} is built with TELESAR_BUILD_BENCHMARKS (pyproject.toml)"
    return exe
