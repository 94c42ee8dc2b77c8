"""Random serial arms as MJCF, generated from a seed, for testing the core against MuJoCo.

Each arm has 3 to 9 hinge joints with random axes (some not aligned with any frame
axis, some along +-x, y or z as in real arms), random joint positions (some at the
body origin), body offsets and orientations, full or rotated
diagonal inertias, armature, damping and friction, a tilted base posed away
from the origin and a non-standard gravity vector. Some arms also have welded
intermediate bodies, a welded side branch, two hinges in one body, joint
``ref`` offsets, and the tool on a body that is not the last.
"""

from __future__ import annotations

import numpy as np


def _vec(v: np.ndarray) -> str:
    return " ".join(f"{x:.17g}" for x in v)


def _unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def _quat(rng: np.random.Generator) -> np.ndarray:
    return _unit4(rng.normal(size=4))


def _unit4(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _rotation(rng: np.random.Generator) -> np.ndarray:
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q * np.sign(np.diag(R))
    return Q if np.linalg.det(Q) > 0 else -Q


def _inertial(rng: np.random.Generator) -> str:
    """An <inertial> with principal moments that satisfy the triangle inequality."""
    mass = rng.uniform(0.1, 3.0)
    a, b = rng.uniform(0.002, 0.05, 2)
    c = rng.uniform(abs(a - b) + 1e-4, a + b - 1e-4)
    pos = rng.uniform(-0.1, 0.1, 3)
    if rng.random() < 0.5:
        R = _rotation(rng)
        I = R @ np.diag([a, b, c]) @ R.T
        full = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
        return f'<inertial pos="{_vec(pos)}" mass="{mass:.17g}" fullinertia="{_vec(full)}"/>'
    return (
        f'<inertial pos="{_vec(pos)}" quat="{_vec(_quat(rng))}" mass="{mass:.17g}" '
        f'diaginertia="{_vec([a, b, c])}"/>'
    )


def _joint(rng: np.random.Generator, name: str) -> str:
    # Frame-aligned axes and anchors at the origin take the core's fast paths: test both.
    axis = _unit(rng)
    if rng.random() < 0.4:
        axis = np.eye(3)[rng.integers(3)] * rng.choice([-1.0, 1.0])
    pos = rng.uniform(-0.05, 0.05, 3) if rng.random() < 0.7 else np.zeros(3)
    attrs = [
        f'name="{name}"',
        'type="hinge"',
        f'axis="{_vec(axis)}"',
        f'pos="{_vec(pos)}"',
        f'armature="{rng.uniform(0.0, 0.1):.17g}"',
        f'damping="{rng.uniform(0.0, 1.0):.17g}"',
        f'frictionloss="{rng.uniform(0.0, 0.5):.17g}"',
    ]
    if rng.random() < 0.3:
        attrs.append(f'ref="{rng.uniform(-1.0, 1.0):.17g}"')
    if rng.random() < 0.7:
        lo = rng.uniform(-3.0, -0.2)
        attrs.append(f'range="{lo:.17g} {rng.uniform(0.2, 3.0):.17g}"')
    return f"<joint {' '.join(attrs)}/>"


def _body_open(rng: np.random.Generator, name: str) -> str:
    offset = _unit(rng) * rng.uniform(0.05, 0.4)
    return f'<body name="{name}" pos="{_vec(offset)}" quat="{_vec(_quat(rng))}">'


def random_arm_xml(seed: int) -> str:
    """MJCF text of a random serial arm; tool site ``tool``."""
    rng = np.random.default_rng(seed)
    n_joints = int(rng.integers(3, 10))
    gravity = _unit(rng) * rng.uniform(3.0, 15.0)
    base_pos = rng.uniform(-1.0, 1.0, 3) + np.array([0.0, 0.0, 1.0])
    parts = [
        '<mujoco model="random_arm">',
        '<compiler angle="radian"/>',
        f'<option gravity="{_vec(gravity)}"/>',
        "<worldbody>",
        f'<body name="base" pos="{_vec(base_pos)}" quat="{_vec(_quat(rng))}">',
        _inertial(rng),
    ]
    closes, joint, body = 1, 0, 0
    tool_early = n_joints > 3 and rng.random() < 0.25
    tool_placed = False
    while joint < n_joints:
        parts.append(_body_open(rng, f"b{body}"))
        closes += 1
        parts.append(_inertial(rng))
        hinges = 2 if (joint + 2 <= n_joints and rng.random() < 0.2) else 1
        for _ in range(hinges):
            parts.append(_joint(rng, f"j{joint}"))
            joint += 1
        if tool_early and joint == n_joints - 1:
            # The tool on the second-to-last joint's body: the last column of J is zero.
            parts.append(f'<site name="tool" pos="{_vec(rng.uniform(-0.1, 0.1, 3))}"/>')
            tool_early = False
            tool_placed = True
        # A welded side branch (e.g. a motor housing) or a welded link in the chain.
        if rng.random() < 0.3:
            parts += [_body_open(rng, f"w{body}"), _inertial(rng), "</body>"]
        if joint < n_joints and rng.random() < 0.3:
            parts += [_body_open(rng, f"fixed{body}"), _inertial(rng)]
            closes += 1
        body += 1
    # The tool on the last body or on a welded hand beyond it.
    if not tool_placed:
        if rng.random() < 0.5:
            parts += [_body_open(rng, "hand"), _inertial(rng)]
            closes += 1
        tool_quat = _quat(rng)
        parts.append(
            f'<site name="tool" pos="{_vec(rng.uniform(-0.1, 0.1, 3))}" quat="{_vec(tool_quat)}"/>'
        )
    parts += ["</body>"] * closes
    parts += ["</worldbody>", "<actuator>"]
    for j in range(n_joints):
        if rng.random() < 0.5:
            limit = rng.uniform(1.0, 100.0)
            parts.append(f'<motor joint="j{j}" ctrlrange="{-limit:.17g} {limit:.17g}"/>')
    parts += ["</actuator>", "</mujoco>"]
    return "\n".join(parts)
