"""From the estimated swivel to the slave's shoulder-yaw target (telesar.teleop.mapping)."""

from __future__ import annotations

import numpy as np
import pytest

import telesar
from telesar.teleop.mapping import PaperMapping, SwivelMapping, slave_geometry
from telesar.teleop.swivel import solve_ik

FIG4_Q = telesar.keyframe("fig4")


@pytest.fixture(scope="module")
def geometry():
    return slave_geometry()


def test_paper_mapping_is_one_to_one_and_swings_the_same_way(geometry):
    mapping = PaperMapping(geometry, FIG4_Q)
    X = geometry.hand.tool_pose(FIG4_Q)
    assert mapping(0.0, X, FIG4_Q) == pytest.approx(FIG4_Q[2])
    yaw = mapping(-0.2, X, FIG4_Q)
    assert abs(yaw - FIG4_Q[2]) == pytest.approx(0.2)
    # Moving yaw that way with the hand held (the self-motion) moves the swivel negative too.
    null = np.linalg.svd(geometry.hand.jacobian(FIG4_Q))[2][-1]
    step = null * (yaw - FIG4_Q[2]) / null[2] * 0.01
    assert geometry.swivel(FIG4_Q + step) < geometry.swivel(FIG4_Q)


def test_swivel_mapping_matches_the_slave_swivel(geometry):
    mapping = SwivelMapping(geometry)
    X = geometry.hand.tool_pose(FIG4_Q)
    for psi in (-0.4, -0.1, 0.2):
        yaw = mapping(psi, X, FIG4_Q)
        assert not mapping.clamped
        q, ok = solve_ik(geometry, X, psi, FIG4_Q)
        assert ok and yaw == pytest.approx(q[2], abs=1e-8)


def test_swivel_mapping_clamps_to_joint_limits(geometry):
    mapping = SwivelMapping(geometry)
    X = geometry.hand.tool_pose(FIG4_Q)
    yaw = mapping(1.2, X, FIG4_Q)  # far in: beyond what the wrist allows
    assert mapping.clamped
    q = mapping._q
    assert np.all(q >= geometry.hand.lower_limits) and np.all(q <= geometry.hand.upper_limits)
    assert 0.0 < geometry.swivel(q) < 1.2 and q[2] == yaw
