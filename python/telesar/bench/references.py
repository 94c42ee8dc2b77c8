"""The control tick composed from MuJoCo's and from Pinocchio's Python APIs: what a user would
write instead of telesar, and the benchmark's references (tested to give our torques).

Each reference computes the tick of ``ImpedanceController("shoulder_yaw_pd")`` away from
singularities: x = FK(q), J, Jdot qd; xdd* from eq. (2); the PD joint out of J and a 6 x 6
solve for qdd*; inverse dynamics with the wrench F_ext_WT on the tool.
"""

from __future__ import annotations

import mujoco
import numpy as np

from telesar.control import ImpedanceController
from telesar.data import ARM_XML


def _gains(controller: ImpedanceController) -> tuple:
    """(Md^-1, Bd, Kd) for translation and rotation, the PD joint index, kp, kd."""
    kp, kd = controller.joint_pd
    return (
        np.linalg.inv(controller.Md),
        controller.Bd,
        controller.Kd,
        np.linalg.inv(controller.Md_rot),
        controller.Bd_rot,
        controller.Kd_rot,
        controller.joint,
        kp,
        kd,
    )


def _law(gains: tuple, e: np.ndarray, V: np.ndarray, F: np.ndarray, a_bias: np.ndarray):
    """b = xdd* - Jdot qd from eq. (2) with V_WT0 = A_WT0 = 0 (shapes (6,))."""
    Md_inv, Bd, Kd, Mr_inv, Br, Kr = gains[:6]
    xdd = np.concatenate(
        [Md_inv @ (F[:3] - Bd @ V[:3] - Kd @ e[:3]), Mr_inv @ (F[3:] - Br @ V[3:] - Kr @ e[3:])]
    )
    return xdd - a_bias


def _solve(gains: tuple, J: np.ndarray, b: np.ndarray, q, qd, q_joint0: float) -> np.ndarray:
    """qdd* (n,): the PD joint's own law, the others from the 6 x 6 system."""
    j, kp, kd = gains[6:]
    qdd_j = kp * (q_joint0 - q[j]) + kd * (0.0 - qd[j])
    others = [i for i in range(J.shape[1]) if i != j]
    qdd = np.empty(J.shape[1])
    qdd[j] = qdd_j
    qdd[others] = np.linalg.solve(J[:, others], b - J[:, j] * qdd_j)
    return qdd


class MujocoTick:
    """The tick from ``mj_kinematics``, ``mj_comPos``, ``mj_comVel``, ``mj_jacSite``,
    ``mj_jacDot``, ``mj_rne`` and numpy, on the MJCF at ``xml`` (tool site ``tool``)."""

    def __init__(self, controller: ImpedanceController, xml=ARM_XML, site: str = "tool") -> None:
        self.m = mujoco.MjModel.from_xml_path(str(xml))
        self.d = mujoco.MjData(self.m)
        self.site = self.m.site(site).id
        self.body = int(self.m.site_bodyid[self.site])
        nv = self.m.nv
        self.jacp, self.jacr = np.zeros((3, nv)), np.zeros((3, nv))
        self.jdp, self.jdr = np.zeros((3, nv)), np.zeros((3, nv))
        self.rne = np.zeros(nv)
        self.quat, self.quat0, self.rotvec = np.zeros(4), np.zeros(4), np.zeros(3)
        self.gains = _gains(controller)

    def tau(self, q, qd, F_ext_WT, X_WT0, q_joint0: float = 0.0) -> np.ndarray:
        """tau (n,) [N m] for q, qd (n,), F_ext_WT (6,) [N; N m about the tool], X_WT0 (4, 4)."""
        m, d = self.m, self.d
        d.qpos[:], d.qvel[:] = q, qd
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_comVel(m, d)
        mujoco.mj_jacSite(m, d, self.jacp, self.jacr, self.site)
        p = d.site_xpos[self.site]
        mujoco.mj_jacDot(m, d, self.jdp, self.jdr, p, self.body)
        J = np.vstack([self.jacp, self.jacr])
        # Pose error: rotation vector of R R0^T in world axes (mju_subQuat gives it in R0's).
        mujoco.mju_mat2Quat(self.quat, d.site_xmat[self.site])
        mujoco.mju_mat2Quat(self.quat0, np.ascontiguousarray(X_WT0[:3, :3]).ravel())
        mujoco.mju_subQuat(self.rotvec, self.quat, self.quat0)
        e = np.concatenate([p - X_WT0[:3, 3], X_WT0[:3, :3] @ self.rotvec])
        a_bias = np.concatenate([self.jdp @ qd, self.jdr @ qd])
        qdd = _solve(self.gains, J, _law(self.gains, e, J @ qd, F_ext_WT, a_bias), q, qd, q_joint0)
        d.qacc[:] = qdd
        mujoco.mj_rne(m, d, 1, self.rne)
        return self.rne + m.dof_armature * qdd - J.T @ F_ext_WT


class PinocchioTick:
    """The tick from Pinocchio's Python API on the MJCF at ``xml`` (Pinocchio's own parser).

    Pinocchio's MJCF parser drops the pose of the root body (here the shoulder mount), so
    it is put back on the first joint from MuJoCo's compiled model, as a user would.
    """

    def __init__(self, controller: ImpedanceController, xml=ARM_XML, frame: str = "tool") -> None:
        import pinocchio as pin

        self.pin = pin
        self.model = pin.buildModelFromMJCF(str(xml))
        mj = mujoco.MjModel.from_xml_path(str(xml))
        root = int(mj.jnt_bodyid[0])
        while mj.body_parentid[root] != 0:
            root = int(mj.body_parentid[root])
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, mj.body_quat[root])
        X_root = pin.SE3(R.reshape(3, 3), mj.body_pos[root].copy())
        self.model.jointPlacements[1] = X_root * self.model.jointPlacements[1]
        self.data = self.model.createData()
        self.frame = self.model.getFrameId(frame)
        self.joint = self.model.frames[self.frame].parentJoint
        self.zero = np.zeros(self.model.nv)
        self.fext = [pin.Force.Zero() for _ in range(self.model.njoints)]
        self.gains = _gains(controller)

    def tau(self, q, qd, F_ext_WT, X_WT0, q_joint0: float = 0.0) -> np.ndarray:
        """tau (n,) [N m], arguments as :meth:`MujocoTick.tau`."""
        pin, model, data = self.pin, self.model, self.data
        world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        pin.forwardKinematics(model, data, q, qd, self.zero)
        pin.computeJointJacobians(model, data)
        X = pin.updateFramePlacement(model, data, self.frame)
        J = pin.getFrameJacobian(model, data, self.frame, world)
        a = pin.getFrameClassicalAcceleration(model, data, self.frame, world)
        e = np.concatenate([X.translation - X_WT0[:3, 3], pin.log3(X.rotation @ X_WT0[:3, :3].T)])
        qdd = _solve(
            self.gains, J, _law(self.gains, e, J @ qd, F_ext_WT, a.vector), q, qd, q_joint0
        )
        f = F_ext_WT[:3]
        F_W = pin.Force(f, F_ext_WT[3:] + np.cross(X.translation, f))
        self.fext[self.joint] = data.oMi[self.joint].actInv(F_W)
        return pin.rnea(model, data, q, qd, qdd, self.fext)
