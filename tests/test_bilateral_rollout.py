"""The bilateral loop in C++ (telesar.bilateral.session.run(engine="cpp"), cpp/sim/
bilateral_rollout.hpp) against the Python loop, the reference, on the same inputs: free space
and the wall, every architecture, every method, with and without a delayed, jittered, lossy
network, the ideal and the realistic profiles.

Both loops run the same C++ pieces (each side's controller, ports, waves and supervisor, the
operator, the teleop tick, the link, the channels, the tool's kinematics) and read the same
MuJoCo arrays (the contact force from the tool body's ``cfrc_ext``), so every logged array is
the same, bit for bit, however long the run.
"""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
from cpp_programs import program

from telesar.bilateral.channel import Network
from telesar.bilateral.session import run

NETWORK = Network(rtt=0.1, jitter_rel=0.3, loss=0.1)
# Every logged array: one implementation of each piece (the sides, the operator, the supervisors,
# the kinematics) in both loops, so the same numbers, bit for bit.
LOGGED = ("xm", "xs", "x_intended", "fh", "fe", "operator_swivel", "estimated_swivel",
          "slave_swivel")  # fmt: skip

CASES = [  # scenario, profile, architecture, method, network, duration [s]
    ("free", "ideal", "unilateral", "none", None, 1.0),
    ("free", "ideal", "force_reflecting", "none", NETWORK, 1.0),
    ("free", "ideal", "force_reflecting", "tdpa", None, 1.0),
    ("free", "ideal", "impedance_bilateral", "none", None, 1.0),
    ("free", "ideal", "impedance_bilateral", "tdpa", NETWORK, 1.0),
    ("free", "realistic", "force_reflecting", "wave", NETWORK, 1.0),
    ("free", "realistic", "impedance_bilateral", "none", NETWORK, 1.0),
    ("wall", "realistic", "unilateral", "none", NETWORK, 3.0),
    ("wall", "realistic", "force_reflecting", "tdpa", NETWORK, 3.0),
    ("wall", "realistic", "force_reflecting", "wave", None, 3.0),
    ("wall", "ideal", "force_reflecting", "wave", NETWORK, 3.0),
    ("wall", "realistic", "impedance_bilateral", "tdpa", None, 3.0),
]


@pytest.mark.parametrize("scenario, profile, architecture, method, network, duration", CASES)
def test_the_cpp_loop_is_the_python_loop_bit_for_bit(scenario, profile, architecture, method,
                                                      network, duration):  # fmt: skip
    kw = {"profile": profile, "method": method, "network": network, "duration": duration}
    reference = run(scenario, architecture, engine="python", **kw)
    fast = run(scenario, architecture, engine="cpp", **kw)
    assert len(fast.t) == len(reference.t) == round(duration * 1000)
    np.testing.assert_array_equal(fast.t, reference.t)
    for name in LOGGED:
        a, b = getattr(fast, name), getattr(reference, name)
        assert np.all(np.isfinite(a)), name
        np.testing.assert_array_equal(a, b, err_msg=name)
    assert fast.safety == reference.safety
    assert (fast.env_stiffness, fast.phases) == (reference.env_stiffness, reference.phases)
    if scenario == "wall":  # the press is in the window: the contact force is compared
        assert np.abs(reference.fe[:, 0]).max() > 1.0


def test_an_unknown_engine_is_refused():
    with pytest.raises(ValueError, match="unknown engine"):
        run("free", "unilateral", duration=0.01, engine="fortran")


def test_bad_input_is_a_value_error_in_either_engine():
    """The set-up is shared: the checks are the Python session's, before any loop runs."""
    for engine in ("python", "cpp"):
        with pytest.raises(ValueError, match="architecture must be force_reflecting"):
            run("free", "impedance_bilateral", method="wave", duration=0.01, engine=engine)
        with pytest.raises(ValueError, match="unknown architecture"):
            run("free", "teleport", duration=0.01, engine=engine)


def test_a_zero_length_run_gives_an_empty_log():
    log = run("free", "force_reflecting", duration=0.0, engine="cpp")
    assert log.xm.shape == (0, 3) and log.slave_swivel.shape == (0,)


def test_the_loop_does_not_allocate(tmp_path):
    """telesar_bilateral_alloc (tests/cpp/bilateral_no_alloc.cpp, built with the wheel): the
    loop's ticks on stand-in plants, TDPA and waves, operator new counted."""
    from telesar import load_arm

    arm = tmp_path / "arm.txt"
    load_arm().save(arm)
    done = subprocess.run([str(program("telesar_bilateral_alloc")), str(arm)],
                          capture_output=True, text=True)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "allocations=0 rows=1" in done.stdout
