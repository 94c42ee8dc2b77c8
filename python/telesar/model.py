"""Building an :class:`ArmModel` from MJCF or a ``mujoco.MjModel``.

MuJoCo is used here only to parse and compile the model; the resulting
:class:`ArmModel` is a pure C++ object. The arm is a serial chain of hinge joints
(:mod:`telesar.chain`: from a base body to the tool site, every other joint locked): bodies
without a joint of the chain are welded to their nearest ancestor that has one (their inertia
is merged into it) and several hinges in one body are split into massless links, exactly as
MuJoCo composes them.
"""

from __future__ import annotations

import os
from collections.abc import Mapping

import mujoco
import numpy as np

import telesar._core as _core
from telesar.chain import Chain, find_chain, owner, world_poses
from telesar.data import ARM_XML
from telesar.mjcf import (
    JOINT_TRANSMISSIONS,
    Inertia,
    body_inertia,
    element_id,
    is_motor,
    name,
    site_id,
)

# Tendon wraps that name an object: joint (fixed tendons), site, geom (spatial tendons).
_WRAP_OBJ = {
    int(mujoco.mjtWrap.mjWRAP_JOINT): mujoco.mjtObj.mjOBJ_JOINT,
    int(mujoco.mjtWrap.mjWRAP_SITE): mujoco.mjtObj.mjOBJ_SITE,
    int(mujoco.mjtWrap.mjWRAP_SPHERE): mujoco.mjtObj.mjOBJ_GEOM,
    int(mujoco.mjtWrap.mjWRAP_CYLINDER): mujoco.mjtObj.mjOBJ_GEOM,
}


def _touches(m: mujoco.MjModel, chain: Chain, obj: mujoco.mjtObj, i: int) -> bool:
    """Whether a joint, body, site or geom ``i`` moves with the chain (or is one of its joints)."""
    if obj == mujoco.mjtObj.mjOBJ_JOINT:
        return i in chain.joints
    body = {
        mujoco.mjtObj.mjOBJ_BODY: lambda: i,
        mujoco.mjtObj.mjOBJ_SITE: lambda: int(m.site_bodyid[i]),
        mujoco.mjtObj.mjOBJ_GEOM: lambda: int(m.geom_bodyid[i]),
    }[obj]()
    return owner(m, chain, body) != 0


def _check_equalities(m: mujoco.MjModel, chain: Chain) -> None:
    """Equality constraints: refused if they act on the chain; a joint coupling of locked
    joints must hold at their locked positions (y - y0 = poly(x - x0), MuJoCo's)."""
    for e in range(m.neq):
        label = name(m, mujoco.mjtObj.mjOBJ_EQUALITY, e)
        kind, a, b = int(m.eq_type[e]), int(m.eq_obj1id[e]), int(m.eq_obj2id[e])
        if kind == mujoco.mjtEq.mjEQ_JOINT:
            if a in chain.joints or b in chain.joints:
                raise ValueError(f"equality '{label}' couples a joint of the chain; not supported")
            y = chain.qpos[m.jnt_qposadr[a]] - m.qpos0[m.jnt_qposadr[a]]
            x = chain.qpos[m.jnt_qposadr[b]] - m.qpos0[m.jnt_qposadr[b]] if b >= 0 else 0.0
            wanted = np.polyval(m.eq_data[e, 4::-1], x)
            if abs(y - wanted) > 1e-9:
                raise ValueError(
                    f"equality '{label}' does not hold at the locked positions: joint "
                    f"'{name(m, mujoco.mjtObj.mjOBJ_JOINT, a)}' is {y:g} from its reference, "
                    f"the coupling wants {wanted:g}: lock it there"
                )
            continue
        objtype = mujoco.mjtObj(int(m.eq_objtype[e]))
        if objtype not in (mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_SITE):
            raise ValueError(f"equality '{label}' ({mujoco.mjtEq(kind).name}) is not supported")
        if any(i >= 0 and _touches(m, chain, objtype, i) for i in (a, b)):
            raise ValueError(f"equality '{label}' constrains a body of the chain; not supported")


def _check_supported(m: mujoco.MjModel, chain: Chain) -> None:
    """Raises ValueError unless the chain is of hinge joints and nothing else acts on it: no
    tendon, equality or non-joint actuator touches it (off the chain they are locked away)."""
    if not chain.joints:
        raise ValueError("the chain has no joints; an arm needs at least one hinge joint")
    for j in chain.joints:
        if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
            kind = mujoco.mjtJoint(m.jnt_type[j]).name.removeprefix("mjJNT_").lower()
            raise ValueError(
                f"joint '{name(m, mujoco.mjtObj.mjOBJ_JOINT, j)}' is a {kind} joint; "
                "only hinge joints are supported in the chain (lock it to leave it out)"
            )
    if len(chain.joints) > _core.MAX_DOF:
        raise ValueError(
            f"the chain has {len(chain.joints)} joints; at most {_core.MAX_DOF} are supported"
        )
    for t in range(m.ntendon):
        wraps = range(m.tendon_adr[t], m.tendon_adr[t] + m.tendon_num[t])
        objects = [(_WRAP_OBJ[int(m.wrap_type[w])], int(m.wrap_objid[w])) for w in wraps
                   if int(m.wrap_type[w]) in _WRAP_OBJ]  # fmt: skip
        if any(_touches(m, chain, obj, i) for obj, i in objects):
            raise ValueError(
                f"tendon '{name(m, mujoco.mjtObj.mjOBJ_TENDON, t)}' acts on the chain; tendons "
                "couple joints and are not supported"
            )
    _check_equalities(m, chain)
    for k in range(m.nu):
        trn, target = int(m.actuator_trntype[k]), int(m.actuator_trnid[k, 0])
        if trn in JOINT_TRANSMISSIONS or trn == mujoco.mjtTrn.mjTRN_TENDON:
            continue  # on a locked joint: ignored; a tendon on the chain is refused above
        kind = mujoco.mjtTrn(trn).name.removeprefix("mjTRN_").lower()
        obj = (
            mujoco.mjtObj.mjOBJ_SITE
            if trn == mujoco.mjtTrn.mjTRN_SITE
            else mujoco.mjtObj.mjOBJ_BODY
        )
        if _touches(m, chain, obj, target):
            raise ValueError(
                f"actuator '{name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, k)}' has a {kind} "
                "transmission; only joint actuators are supported on the chain"
            )


def _check_passive(m: mujoco.MjModel, chain: Chain) -> None:
    """Raises ValueError for springs on the chain's joints and gravity compensation of a body
    that moves with it: forces MuJoCo applies that the core's dynamics leave out."""
    springs_on = not m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_SPRING
    for j in chain.joints:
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
        if m.body_gravcomp[b] != 0.0 and m.body_mass[b] > 0.0 and owner(m, chain, b):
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


def _tool_offset(offset) -> np.ndarray:
    """(4, 4) the tool's pose in its body: from a (3,) position [m] or a (4, 4) pose."""
    X = np.asarray(offset, dtype=float)
    if X.shape == (3,):
        X, X[:3, 3] = np.eye(4), X
    if X.shape != (4, 4) or not np.all(np.isfinite(X)):
        raise ValueError(
            f"tool_offset must be a finite (3,) position or (4, 4) pose, got {X.shape}"
        )
    R = X[:3, :3]
    if not (np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0) or np.any(
        X[3] != [0, 0, 0, 1]
    ):
        raise ValueError("tool_offset must be a rigid transform (a rotation, last row 0 0 0 1)")
    return X


def links_from_mujoco(
    m: mujoco.MjModel,
    tool_site: str | None = "tool",
    base_body: str | None = None,
    locked: Mapping[str, object] | None = None,
    tool_body: str | None = None,
    tool_offset=None,
):
    """The links, tool link, X_BT (4, 4) and gravity (3,) [m/s^2] of the chain of an MjModel
    (:func:`telesar.chain.find_chain`), every other joint locked and its bodies merged. The tool
    is ``tool_site``, or with ``tool_body`` (``tool_site`` then None or its default) that body's
    frame moved by ``tool_offset`` ((3,) [m] or (4, 4), in the body frame; default none)."""
    if tool_body is None:
        if tool_offset is not None:
            raise ValueError("tool_offset moves a tool_body's frame: give tool_body")
        chain = find_chain(m, site_id(m, tool_site), base_body, locked)
    else:
        if tool_site not in (None, "tool"):  # "tool": the default, not a choice
            raise ValueError("give the tool as tool_site or as tool_body, not both")
        tool_id = element_id(m, mujoco.mjtObj.mjOBJ_BODY, tool_body, "tool body")
        offset = np.eye(4) if tool_offset is None else _tool_offset(tool_offset)
        chain = find_chain(m, -1, base_body, locked, tool_body=tool_id)
    _check_supported(m, chain)
    _check_passive(m, chain)
    X_W, X_W_site = world_poses(m, chain)

    # Link index of each chain body: its last chain joint carries the rigid mass below it.
    last_link = {int(m.jnt_bodyid[j]): i for i, j in enumerate(chain.joints)}
    inertias = {b: Inertia() for b in last_link}
    for b in range(1, m.nbody):
        o = owner(m, chain, b)
        if o:
            inertias[o].add(*body_inertia(m, b, np.linalg.solve(X_W[o], X_W[b])))

    links, prev_body = [], 0
    for i, j in enumerate(chain.joints):
        body = int(m.jnt_bodyid[j])
        link = _core.Link()
        link.joint_name = name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        link.X_PB = np.linalg.solve(X_W[prev_body], X_W[body]) if body != prev_body else np.eye(4)
        link.axis_B = m.jnt_axis[j]
        link.anchor_B = m.jnt_pos[j]
        link.q_ref = float(m.qpos0[m.jnt_qposadr[j]])
        if last_link[body] == i:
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

    if tool_body is None:
        tool, X_WT = int(m.site_bodyid[chain.site]), X_W_site[chain.site]
    else:
        tool, X_WT = tool_id, X_W[tool_id] @ offset
    o = owner(m, chain, tool)
    if o == 0:
        raise ValueError(f"the tool ({tool_site or tool_body}) is not moved by any joint")
    X_BT = np.linalg.solve(X_W[o], X_WT)
    gravity = np.zeros(3)
    if not m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY:
        gravity = np.array(m.opt.gravity, dtype=float)
    return links, last_link[o], X_BT, gravity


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
    def from_mujoco(
        cls,
        model: mujoco.MjModel,
        tool_site: str | None = "tool",
        base_body: str | None = None,
        locked: Mapping[str, object] | None = None,
        tool_body: str | None = None,
        tool_offset=None,
    ) -> ArmModel:
        """Builds the arm of a compiled ``mujoco.MjModel``: the chain of hinges from
        ``base_body`` (default: the world) to ``tool_site``. Joints off the chain (another
        arm, a lifter, fingers) must be locked: ``locked={name: position}``, those not named at
        their reference (``locked={}``: all of them); their bodies move rigidly with the chain
        link they hang from (:mod:`telesar.chain`). The tool frame: ``tool_site``, or the body
        ``tool_body``'s frame moved by ``tool_offset`` ((3,) [m] or (4, 4) in the body frame).
        ValueError naming the joint or body."""
        if not isinstance(model, mujoco.MjModel):
            raise ValueError(f"model must be a mujoco.MjModel, got {type(model).__name__}")
        tool = (tool_body, tool_offset)
        links, tool_link, X_BT, gravity = links_from_mujoco(
            model, tool_site, base_body, locked, *tool
        )
        return cls(links, tool_link, X_BT, gravity)

    @classmethod
    def from_mjcf(
        cls,
        path: str | os.PathLike,
        tool_site: str | None = "tool",
        base_body: str | None = None,
        locked: Mapping[str, object] | None = None,
        tool_body: str | None = None,
        tool_offset=None,
    ) -> ArmModel:
        """Builds the arm of an MJCF (or URDF) file, as :meth:`from_mujoco`."""
        if not os.path.isfile(path):
            raise ValueError(f"no MJCF file at '{path}'")
        model = mujoco.MjModel.from_xml_path(os.fspath(path))
        return cls.from_mujoco(model, tool_site, base_body, locked, tool_body, tool_offset)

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
