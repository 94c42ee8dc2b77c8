"""Cross-check of the C++ core against MuJoCo on random states.

For every state the core's answer is compared with MuJoCo's own functions
(``site_xpos``/``site_xmat``, ``mj_jacSite``, ``mj_jacDot``, ``mj_rne``,
``mj_inverse``, ``mj_fullM``, ``mj_applyFT``); the error of one quantity in
one state is ``max|core - mujoco| / max|mujoco|``, and the report keeps the
largest over all states.

The dynamics are compared with what the controller relies on: the torque that
produces the acceleration in MuJoCo, ``M qacc + qfrc_bias`` less the position-
dependent passive forces (``qfrc_spring``, ``qfrc_gravcomp``), which ``mj_rne``
alone leaves out. Viscous damping and friction are not in the core's inverse
dynamics by design (``Link.damping``) and stay out of the comparison.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping

import mujoco
import numpy as np

from telesar.chain import find_chain
from telesar.mjcf import site_id
from telesar.model import ArmModel

QUANTITIES = (
    "tool_position",
    "tool_rotation",
    "jacobian",
    "jacobian_dot_qdot",
    "inverse_dynamics_rne",
    "inverse_dynamics_inverse",
    "gravity_torques",
    "mass_matrix",
)

# mj_inverse then returns M qacc + bias - springs - gravcomp: no dampers or constraints.
_NO_DAMPER_OR_CONSTRAINT = (
    mujoco.mjtDisableBit.mjDSBL_DAMPER | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
)


def _relative_error(ours: np.ndarray, reference: np.ndarray) -> float:
    scale = max(float(np.max(np.abs(reference))), 1e-12)
    return float(np.max(np.abs(np.asarray(ours) - reference))) / scale


def full_mass_matrix(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Dense (nv, nv) mass matrix from ``mj_fullM`` (signature of MuJoCo 3 or 4)."""
    M = np.zeros((model.nv, model.nv))
    try:
        mujoco.mj_fullM(model, data, M)
    except TypeError:
        mujoco.mj_fullM(model, M, data.qM)
    return M


def random_state(arm: ArmModel, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    """A random state: q (dof,) within the joint limits, else in `[-pi, pi]` [rad],
    qd (dof,) [rad/s], qdd (dof,) [rad/s^2] and a wrench F_ext_WT (6,) [N; N m]."""
    lo = np.where(np.isfinite(arm.lower_limits), arm.lower_limits, -np.pi)
    hi = np.where(np.isfinite(arm.upper_limits), arm.upper_limits, np.pi)
    q = rng.uniform(lo, hi)
    qd = rng.normal(0.0, 2.0, arm.dof)
    qdd = rng.normal(0.0, 10.0, arm.dof)
    F_ext_WT = np.concatenate([rng.normal(0.0, 20.0, 3), rng.normal(0.0, 2.0, 3)])
    return q, qd, qdd, F_ext_WT


def compare_with_mujoco(
    model: mujoco.MjModel,
    tool_site: str = "tool",
    n_states: int = 1000,
    seed: int = 0,
    arm: ArmModel | None = None,
    base_body: str | None = None,
    locked: Mapping[str, object] | None = None,
) -> dict[str, float]:
    """Largest relative error of each quantity in ``QUANTITIES`` over ``n_states`` random states.

    The chain and its locked joints as :meth:`ArmModel.from_mujoco` takes them (``base_body``,
    ``locked``): MuJoCo runs on the whole model with the locked joints at their positions and
    at rest, and the chain's dofs are compared. ``arm`` defaults to that ArmModel; pass another
    to check a core model against this MuJoCo model. ValueError if ``n_states < 1``.
    """
    if isinstance(n_states, bool) or not isinstance(n_states, int) or n_states < 1:
        raise ValueError(f"n_states must be an integer >= 1, got {n_states!r}")
    if arm is None:
        arm = ArmModel.from_mujoco(model, tool_site, base_body, locked)
    chain = find_chain(model, site_id(model, tool_site), base_body, locked)
    dofs = list(chain.dofs)
    qadr = [int(model.jnt_qposadr[j]) for j in chain.joints]
    inv_model = copy.copy(model)
    inv_model.opt.disableflags |= _NO_DAMPER_OR_CONSTRAINT
    data, inv_data = mujoco.MjData(model), mujoco.MjData(inv_model)
    site = chain.site
    body = int(model.site_bodyid[site])
    rng = np.random.default_rng(seed)
    worst = dict.fromkeys(QUANTITIES, 0.0)
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    rne, qfrc_ext = np.zeros(model.nv), np.zeros(model.nv)
    qvel, qacc = np.zeros(model.nv), np.zeros(model.nv)

    def record(name: str, ours: np.ndarray, reference: np.ndarray) -> None:
        worst[name] = max(worst[name], _relative_error(ours, reference))

    for _ in range(n_states):
        # The chain's joints at a random state, the locked ones where locked and at rest.
        q, qd, qdd, F_ext_WT = random_state(arm, rng)
        qvel[dofs], qacc[dofs] = qd, qdd
        data.qpos[:] = chain.qpos
        data.qpos[qadr], data.qvel[:] = q, qvel
        mujoco.mj_forward(model, data)
        data.qacc[:] = qacc
        p_tool = data.site_xpos[site].copy()

        # Kinematics: pose, Jacobian and Jdot qd at the tool site.
        T = arm.tool_pose(q)
        record("tool_position", T[:3, 3], p_tool)
        record("tool_rotation", T[:3, :3], data.site_xmat[site].reshape(3, 3))
        mujoco.mj_jacSite(model, data, jacp, jacr, site)
        record("jacobian", arm.jacobian(q), np.vstack([jacp, jacr])[:, dofs])
        mujoco.mj_jacDot(model, data, jacp, jacr, p_tool, body)
        record("jacobian_dot_qdot", arm.jacobian_dot_qdot(q, qd), np.vstack([jacp, jacr]) @ qvel)

        # Dynamics: the wrench enters through MuJoCo's own J^T F (mj_applyFT).
        qfrc_ext[:] = 0.0
        mujoco.mj_applyFT(model, data, F_ext_WT[:3], F_ext_WT[3:], p_tool, body, qfrc_ext)
        # Springs and gravcomp (functions of q, from mj_forward) enter the reference.
        position_passive = data.qfrc_spring + data.qfrc_gravcomp
        tau = arm.inverse_dynamics(q, qd, qdd, F_ext_WT)
        mujoco.mj_rne(model, data, 1, rne)
        rne_reference = rne + model.dof_armature * qacc - position_passive - qfrc_ext
        record("inverse_dynamics_rne", tau, rne_reference[dofs])
        inv_data.qpos[:], inv_data.qvel[:], inv_data.qacc[:] = data.qpos, qvel, qacc
        mujoco.mj_inverse(inv_model, inv_data)
        record("inverse_dynamics_inverse", tau, (inv_data.qfrc_inverse - qfrc_ext)[dofs])
        M = full_mass_matrix(model, data)
        record("mass_matrix", arm.mass_matrix(q), M[np.ix_(dofs, dofs)])
        data.qvel[:] = 0.0
        mujoco.mj_comVel(model, data)
        mujoco.mj_rne(model, data, 0, rne)
        record("gravity_torques", arm.gravity_torques(q), (rne - position_passive)[dofs])
    return worst
