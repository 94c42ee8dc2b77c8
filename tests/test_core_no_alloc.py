"""The control tick in C++: no allocation (operator new is counted) and the NaN fail-safe."""

from __future__ import annotations

import subprocess

from cpp_programs import program


def test_tick_does_not_allocate_and_fails_safe():
    """telesar_core_alloc (tests/cpp/no_alloc.cpp, built with the wheel)."""
    run = subprocess.run([str(program("telesar_core_alloc"))], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "allocations=0" in run.stdout
    assert "failsafe=1 failsafe_f=1 recovers=1 needs_sensor=1" in run.stdout
