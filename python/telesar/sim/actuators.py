"""The plant's actuators as torque motors, whatever the MJCF drives its joints with.

The controllers command joint torques [N m]. Published models often drive their
joints with servos (``<position>``, ``<velocity>``, ``general`` with a bias):
writing a torque into such an actuator's control would make it a position or
velocity target. :func:`as_torque_motors` makes every arm joint's actuator a
motor whose control is the joint torque (gear 1, gain 1, no bias), limited to the
joint's torque bound (a servo's force range is its motor's limit), and says
which ones it replaced; :func:`replaced_line` says it in one line.
"""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np

from telesar.mjcf import JOINT_TRANSMISSIONS, is_motor, name


class Replaced(NamedTuple):
    """An actuator :func:`as_torque_motors` made a torque motor; str() says it in a line."""

    actuator: str
    kind: str  # "position servo", "velocity servo" or "general actuator"
    joint: str
    limit: float  # [N m] the motor's bound, the servo's force range

    def __str__(self) -> str:
        return (
            f"actuator '{self.actuator}' ({self.kind}) on joint '{self.joint}' runs as a torque "
            f"motor, +-{self.limit:g} N m"
        )


def _kind(m: mujoco.MjModel, k: int) -> str | None:
    """None for a motor (fixed gain, no bias, no activation); else what the actuator is."""
    if is_motor(m, k):
        return None
    if m.actuator_biastype[k] == mujoco.mjtBias.mjBIAS_AFFINE and m.actuator_biasprm[k, 1] != 0:
        return "position servo"
    if m.actuator_biastype[k] == mujoco.mjtBias.mjBIAS_AFFINE and m.actuator_biasprm[k, 2] != 0:
        return "velocity servo"
    return "general actuator"


def as_torque_motors(m: mujoco.MjModel, torque_limits: np.ndarray) -> list[Replaced]:
    """Makes actuator i of ``m`` a torque motor of joint dof i, ctrl = tau [N m] limited to
    +-torque_limits[i] (dof,) [N m]; returns each servo replaced (none for motors,
    which are only normalised to gear 1). Raises ValueError naming the joint or actuator if the
    joints are not each driven by one joint actuator in order, or one has activation state."""
    dof = len(torque_limits)
    if not (m.nu == m.nv == dof):
        raise ValueError(
            f"the plant needs one actuator per joint: the model has {m.nv} joints and {m.nu} "
            "actuators"
        )
    replaced = []
    for k in range(m.nu):
        actuator = name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, k)
        j = int(m.actuator_trnid[k, 0])
        if int(m.actuator_trntype[k]) not in JOINT_TRANSMISSIONS or int(m.jnt_dofadr[j]) != k:
            raise ValueError(
                f"actuator '{actuator}' must drive joint {k} "
                f"('{name(m, mujoco.mjtObj.mjOBJ_JOINT, k)}') through a joint transmission: "
                "one actuator per joint, in joint order"
            )
        if m.actuator_actnum[k] > 0:
            raise ValueError(f"actuator '{actuator}' has activation state: not supported")
        kind = _kind(m, k)
        limit = float(torque_limits[k])
        if kind is not None:
            replaced.append(Replaced(actuator, kind, name(m, mujoco.mjtObj.mjOBJ_JOINT, j), limit))
        # A motor: joint torque = ctrl, within the joint's bound.
        m.actuator_gaintype[k] = mujoco.mjtGain.mjGAIN_FIXED
        m.actuator_biastype[k] = mujoco.mjtBias.mjBIAS_NONE
        m.actuator_dyntype[k] = mujoco.mjtDyn.mjDYN_NONE
        m.actuator_gainprm[k] = 0.0
        m.actuator_gainprm[k, 0] = 1.0
        m.actuator_biasprm[k] = 0.0
        m.actuator_gear[k] = 0.0
        m.actuator_gear[k, 0] = 1.0
        m.actuator_ctrllimited[k] = int(np.isfinite(limit))
        m.actuator_ctrlrange[k] = (-limit, limit) if np.isfinite(limit) else (0.0, 0.0)
        m.actuator_forcelimited[k] = 0
    return replaced


def replaced_line(model_name: str, replaced: list[Replaced]) -> str:
    """The one line a plant warns with for the actuators :func:`as_torque_motors` replaced,
    grouped by kind (a published arm's seven servos are said once, not seven times)."""
    kinds = dict.fromkeys(r.kind for r in replaced)
    groups = []
    for kind in kinds:
        of_kind = [r for r in replaced if r.kind == kind]
        limits = ", ".join(f"{r.actuator} +-{r.limit:g}" for r in of_kind)
        groups.append(f"{len(of_kind)} {kind}{'s' if len(of_kind) != 1 else ''} ({limits} N m)")
    return f"{model_name}: {' and '.join(groups)} run as torque motors of their force range"
