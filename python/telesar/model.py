"""Building an :class:`ArmModel` from MJCF or a ``mujoco.MjModel``.

MuJoCo is used here only to parse and compile the model; the resulting
:class:`ArmModel` is a pure C++ object. A supported model is a serial chain of
hinge joints: bodies without joints are welded to their nearest jointed
ancestor (their inertia is merged into it) and several hinges in one body are
split into massless links, exactly as MuJoCo composes them.
"""

from __future__ import annotations

import os

import mujoco
import numpy as np

from telesar import _core
from telesar.mjcf import (
    JOINT_TRANSMISSIONS,
    Inertia,
    body_inertia,
    is_motor,
    jointed_ancestor,
    name,
    pose_between,
    site_id,
    site_pose,
)
from telesar.models import ARM_XML


def _check_supported(m: mujoco.MjModel) -> None:
    """Raises ValueError unless the model is a serial chain of hinge joints."""
    if m.njnt == 0:
        raise ValueError("model has no joints; an arm needs at least one hinge joint")
    for j in range(m.njnt):
        if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
            kind = mujoco.mjtJoint(m.jnt_type[j]).name.removeprefix("mjJNT_").lower()
            raise ValueError(
                f"joint '{name(m, mujoco.mjtObj.mjOBJ_JOINT, j)}' is a {kind} joint; "
                "only hinge joints are supported"
            )
    if m.ntendon:
        raise ValueError(
            f"model has {m.ntendon} tendon(s); tendons couple joints and are not supported"
        )
    if m.neq:
        raise ValueError(f"model has {m.neq} equality constraint(s); they are not supported")
    for k in range(m.nu):
        if int(m.actuator_trntype[k]) not in JOINT_TRANSMISSIONS:
            kind = mujoco.mjtTrn(m.actuator_trntype[k]).name.removeprefix("mjTRN_").lower()
            raise ValueError(
                f"actuator '{name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, k)}' has a {kind} "
                "transmission; only joint actuators are supported"
            )
    if m.njnt > _core.MAX_DOF:
        raise ValueError(f"model has {m.njnt} joints; at most {_core.MAX_DOF} are supported")
    # Each jointed body must descend from the previous one: no branches.
    bodies = list(dict.fromkeys(int(b) for b in m.jnt_bodyid))
    for prev, nxt in zip(bodies, bodies[1:], strict=False):
        b = nxt
        while b not in (prev, 0):
            b = int(m.body_parentid[b])
        if b != prev:
            raise ValueError(
                "model is not a serial chain: bodies "
                f"'{name(m, mujoco.mjtObj.mjOBJ_BODY, prev)}' and "
                f"'{name(m, mujoco.mjtObj.mjOBJ_BODY, nxt)}' carry joints on separate branches"
            )


def _check_passive(m: mujoco.MjModel) -> None:
    """Raises ValueError for joint springs and gravity compensation: forces MuJoCo applies
    that the core's gravity_torques and inverse_dynamics leave out."""
    springs_on = not m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_SPRING
    for j in range(m.njnt):
        if springs_on and (m.jnt_stiffness[j] != 0.0 or np.any(m.jnt_stiffnesspoly[j] != 0.0)):
            spring_ref = float(m.qpos_spring[m.jnt_qposadr[j]])
            raise ValueError(
                f"joint '{name(m, mujoco.mjtObj.mjOBJ_JOINT, j)}' has a spring (stiffness "
                f"{m.jnt_stiffness[j]:g} N m/rad about springref {spring_ref:g} rad); joint "
                "springs are not in the core's dynamics: set stiffness to 0 or disable springs"
            )
    gravity_on = not m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY
    if not gravity_on or not np.any(m.opt.gravity):
        return
    for b in range(1, m.nbody):
        if m.body_gravcomp[b] != 0.0 and m.body_mass[b] > 0.0 and jointed_ancestor(m, b):
            raise ValueError(
                f"body '{name(m, mujoco.mjtObj.mjOBJ_BODY, b)}' has gravcomp "
                f"{m.body_gravcomp[b]:g}; gravity compensation is not in the core's dynamics: "
                "remove it"
            )


def _actuator_limit(m: mujoco.MjModel, k: int) -> float:
    """Bound [N m] of actuator k's joint torque: gear times its forcerange, or, for a motor
    (fixed gain, no bias, no activation dynamics), gear times gain times its ctrlrange."""
    limit = np.inf
    if m.actuator_forcelimited[k]:
        limit = float(min(abs(m.actuator_forcerange[k])))
    if is_motor(m, k) and m.actuator_ctrllimited[k]:
        gain = abs(m.actuator_gainprm[k, 0])
        limit = min(limit, gain * float(min(abs(m.actuator_ctrlrange[k]))))
    return abs(float(m.actuator_gear[k, 0])) * limit


def _torque_limit(m: mujoco.MjModel, j: int) -> float:
    """Symmetric torque bound [N m] of joint j: the sum of its actuators' bounds, clamped
    by the joint's actuatorfrcrange; inf for a joint with neither (no actuator, no range).

    Raises ValueError naming the actuator if one has no bound and the joint no
    actuatorfrcrange: a servo (e.g. ``<position>``) is bounded only by its forcerange.
    """
    joint = name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
    total, any_actuator = 0.0, False
    for k in range(m.nu):
        if int(m.actuator_trntype[k]) not in JOINT_TRANSMISSIONS or m.actuator_trnid[k, 0] != j:
            continue
        any_actuator = True
        limit = _actuator_limit(m, k)
        if not np.isfinite(limit) and not m.jnt_actfrclimited[j]:
            raise ValueError(
                f"actuator '{name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, k)}' on joint '{joint}' has no "
                "torque bound: give it a forcerange (a motor: a ctrlrange), or give the joint an "
                "actuatorfrcrange"
            )
        total += limit
    bounds = [total] if any_actuator else []
    if m.jnt_actfrclimited[j]:
        bounds.append(float(min(abs(m.jnt_actfrcrange[j]))))
    tau_max = min(bounds, default=np.inf)
    if not tau_max > 0.0:
        raise ValueError(
            f"joint '{joint}' has a torque range that excludes zero or is asymmetric about it; "
            "not supported"
        )
    return float(tau_max)


def links_from_mujoco(m: mujoco.MjModel, tool_site: str = "tool"):
    """The links, tool link, X_BT (4, 4) and gravity (3,) [m/s^2] of an MjModel."""
    _check_supported(m)
    _check_passive(m)
    site = site_id(m, tool_site)

    # Link index of each jointed body: its last joint carries the body's mass.
    last_link = {int(m.jnt_bodyid[j]): j for j in range(m.njnt)}
    inertias = {b: Inertia() for b in last_link}
    for b in range(1, m.nbody):
        owner = jointed_ancestor(m, b)
        if owner:
            inertias[owner].add(*body_inertia(m, b, pose_between(m, owner, b)))

    links, prev_body = [], 0
    for j in range(m.njnt):
        body = int(m.jnt_bodyid[j])
        link = _core.Link()
        link.joint_name = name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        first_in_body = j == m.body_jntadr[body]
        link.X_PB = pose_between(m, prev_body, body) if first_in_body else np.eye(4)
        link.axis_B = m.jnt_axis[j]
        link.anchor_B = m.jnt_pos[j]
        link.q_ref = float(m.qpos0[m.jnt_qposadr[j]])
        if last_link[body] == j:
            inertia = inertias[body]
            link.mass, link.com_B, link.I_com_B = inertia.mass, inertia.com, inertia.inertia
        dof = m.jnt_dofadr[j]
        link.armature = float(m.dof_armature[dof])
        link.damping = float(m.dof_damping[dof])
        link.friction_loss = float(m.dof_frictionloss[dof])
        if m.jnt_limited[j]:
            link.q_min, link.q_max = (float(x) for x in m.jnt_range[j])
        link.tau_max = _torque_limit(m, j)
        links.append(link)
        prev_body = body

    site_body = int(m.site_bodyid[site])
    owner = jointed_ancestor(m, site_body)
    if owner == 0:
        raise ValueError(f"site '{tool_site}' is not moved by any joint")
    X_BT = pose_between(m, owner, site_body) @ site_pose(m, site)
    gravity = np.zeros(3)
    if not m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY:
        gravity = np.array(m.opt.gravity, dtype=float)
    return links, last_link[owner], X_BT, gravity


class ArmModel(_core.ArmModel):
    """A serial arm of hinge joints (C++ core): the model, its workspace, MJCF constructors.

    One Python object holds what the C++ core keeps apart: the constant model (C++
    ``telesar::ArmModel``: links, tool frame X_BT, gravity) and the workspace its
    algorithms write (C++ ``telesar::ArmData``). Each method runs a C++ algorithm on the
    object's own ArmData (``tool_pose``: forward_kinematics, ``jacobian``: tool_jacobian,
    ``inverse_dynamics``: rnea, ``mass_matrix``: crba) and returns new arrays. The
    controller and the supervisor copy the model and keep workspaces of their own.

    All quantities are in the world frame W. 6-vectors are [linear; angular];
    the Jacobian maps qd to [tool-point velocity; angular velocity]; a wrench
    ``F_ext_WT`` is [force [N]; torque [N m] about the tool-site origin] in W, exerted
    by the environment on the tool.
    """

    @classmethod
    def from_mujoco(cls, model: mujoco.MjModel, tool_site: str = "tool") -> ArmModel:
        """Builds the arm of a compiled ``mujoco.MjModel`` with its tool at ``tool_site``."""
        if not isinstance(model, mujoco.MjModel):
            raise ValueError(f"model must be a mujoco.MjModel, got {type(model).__name__}")
        links, tool_link, X_BT, gravity = links_from_mujoco(model, tool_site)
        return cls(links, tool_link, X_BT, gravity)

    @classmethod
    def from_mjcf(cls, path: str | os.PathLike, tool_site: str = "tool") -> ArmModel:
        """Builds the arm of an MJCF file with its tool at ``tool_site``."""
        if not os.path.isfile(path):
            raise ValueError(f"no MJCF file at '{path}'")
        return cls.from_mujoco(mujoco.MjModel.from_xml_path(os.fspath(path)), tool_site)

    def save(self, path: str | os.PathLike) -> None:
        """Writes the arm as a text file that C++ programs load (``telesar/model_io.hpp``)."""
        super().save(os.fspath(path))

    @classmethod
    def load(cls, path: str | os.PathLike) -> ArmModel:
        """Reads an arm file written by :meth:`save` (the C++ programs' format)."""
        return cls(*_core.read_arm_file(os.fspath(path)))

    def __repr__(self) -> str:
        return f"ArmModel(dof={self.dof}, joints={self.joint_names})"


def load_arm() -> ArmModel:
    """The bundled 7-DOF slave arm (``telesar/models/telesar_arm.xml``), tool site ``tool``."""
    return ArmModel.from_mjcf(ARM_XML)
