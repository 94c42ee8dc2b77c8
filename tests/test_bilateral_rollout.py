"""The bilateral loop in C++ (telesar.bilateral.session.run(engine="cpp"), cpp/sim/
bilateral_rollout.hpp) against the Python loop, the reference, on the same inputs: free space
and the wall, every architecture, every method, with and without a delayed, jittered, lossy
network, the ideal and the realistic profiles.

The two loops run the same C++ pieces (controllers, ports, waves, teleop tick, link, channels)
but not the same arithmetic around them (numpy's matrix products and Eigen's, the contact force
from ``cfrc_ext`` where the Python loop sums ``mj_contactForce``). Measured on these cases: the
positions agree to 1e-13 m after 1 s in free space and to 6e-11 m after 3 s at the wall (its press
begun: the contact force to 1.5e-7 N, the hand's force to 2e-8 N), growing on as the closed loop
amplifies the last bits (on a full 8.5 s tdpa run at the wall: 1e-10 m at 6 s, then a branch (the
contact's, a passivity band's) taken a tick apart on release, 3e-5 m). Hence short runs, and
bounds about a hundred times what was measured.
"""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
from cpp_programs import program

from telesar.bilateral.channel import Network
from telesar.bilateral.session import run

NETWORK = Network(rtt=0.1, jitter_rel=0.3, loss=0.1)
TOLERANCE = {  # the largest differences allowed (measured at most: 6e-11 m, 1.5e-7 N, 2e-11 rad)
    "xm": 1e-8, "xs": 1e-8, "x_intended": 0.0,  # [m]
    "fh": 1e-5, "fe": 1e-5,  # [N]; fh's hand inertia: a second difference of xm / dt^2
    "operator_swivel": 0.0, "estimated_swivel": 1e-8, "slave_swivel": 1e-8,  # [rad]
}  # fmt: skip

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
def test_the_cpp_loop_agrees_with_the_python_loop(scenario, profile, architecture, method, network,
                                                  duration):  # fmt: skip
    kw = {"profile": profile, "method": method, "network": network, "duration": duration}
    reference = run(scenario, architecture, engine="python", **kw)
    fast = run(scenario, architecture, engine="cpp", **kw)
    assert len(fast.t) == len(reference.t) == round(duration * 1000)
    np.testing.assert_array_equal(fast.t, reference.t)
    for name, tolerance in TOLERANCE.items():
        a, b = getattr(fast, name), getattr(reference, name)
        assert np.all(np.isfinite(a)), name
        error = float(np.max(np.abs(a - b)))
        assert error <= tolerance, f"{name}: {error:.3g} > {tolerance:g}"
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
