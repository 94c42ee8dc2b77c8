#include "telesar/kinematics.hpp"

namespace telesar {

void forward_kinematics(const ArmModel& model, ArmData& data, const VectorXq& q) {
  const Pose world;
  for (int i = 0; i < model.dof(); ++i) {
    const Link& link = model.link(i);
    const Pose& X_WP = (i == 0) ? world : data.X_WB[i - 1];
    // Body frame before the joint moves, then the joint axis and anchor in W.
    const Pose X_WB0 = X_WP * link.X_PB;
    data.axis_W[i] = X_WB0.R * link.axis_B;
    data.anchor_W[i] = X_WB0.p + X_WB0.R * link.anchor_B;
    // Rotate the body about its anchor by q - q_ref.
    Pose& X_WB = data.X_WB[i];
    X_WB.R = X_WB0.R * Eigen::AngleAxisd(q[i] - link.q_ref, link.axis_B).toRotationMatrix();
    X_WB.p = data.anchor_W[i] - X_WB.R * link.anchor_B;
    data.com_W[i] = X_WB.p + X_WB.R * link.com_B;
  }
  data.X_WT = data.X_WB[model.tool_link()] * model.X_BT();
}

void forward_motion(const ArmModel& model, ArmData& data, const VectorXq& qd, const VectorXq& qdd,
                    const Vector3d& a_base_W) {
  // State of the parent at its reference point (world origin for link 0).
  Vector3d omega = Vector3d::Zero();
  Vector3d alpha = Vector3d::Zero();
  Vector3d a_ref = a_base_W;
  Vector3d p_ref = Vector3d::Zero();
  for (int i = 0; i < model.dof(); ++i) {
    // The anchor is a point of both parent and child: carry it on the parent.
    const Vector3d r = data.anchor_W[i] - p_ref;
    data.a_anchor_W[i] = a_ref + alpha.cross(r) + omega.cross(omega.cross(r));
    // Add the joint's rotation.
    const Vector3d w_joint = data.axis_W[i] * qd[i];
    data.alpha_W[i] = alpha + data.axis_W[i] * qdd[i] + omega.cross(w_joint);
    data.omega_W[i] = omega + w_joint;
    omega = data.omega_W[i];
    alpha = data.alpha_W[i];
    const Vector3d c = data.com_W[i] - data.anchor_W[i];
    data.a_com_W[i] = data.a_anchor_W[i] + alpha.cross(c) + omega.cross(omega.cross(c));
    a_ref = data.a_anchor_W[i];
    p_ref = data.anchor_W[i];
  }
}

}  // namespace telesar
