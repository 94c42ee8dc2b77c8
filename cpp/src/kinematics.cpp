#include "telesar/kinematics.hpp"

#include <cmath>

#include "telesar/assert.hpp"

namespace telesar {

void forward_kinematics(const ArmModel& model, ArmData& data, const VectorXq& q) {
  TELESAR_ASSERT_DATA(model, data);
  TELESAR_ASSERT_SIZE(q, model.dof(), "q");
  Matrix3d R_WP = Matrix3d::Identity();
  Vector3d p_WP = Vector3d::Zero();
  for (int i = 0; i < model.dof(); ++i) {
    const Link& link = model.link(i);
    // Body frame before the joint moves (its rotation skipped where X_PB has none).
    const Matrix3d R0 = model.X_PB_rotates(i) ? Matrix3d(R_WP * link.X_PB.R) : R_WP;
    const Vector3d p0 = p_WP + R_WP * link.X_PB.p;
    const int unit = model.unit_axis(i);  // k if axis_B is +-e_k, else -1
    const Vector3d a = unit >= 0 ? Vector3d(link.axis_B[unit] * R0.col(unit)) : Vector3d(R0 * link.axis_B);
    data.axis_W[i] = a;
    const bool at_origin = model.anchor_at_origin(i);
    data.anchor_W[i] = at_origin ? p0 : Vector3d(p0 + R0 * link.anchor_B);
    // Rotate by q - q_ref about the axis (Rodrigues on each column of R0):
    // R e_k = c R0 e_k + s a x R0 e_k + (1 - c) axis_B[k] a  (the axis column stays where it is).
    const double angle = q[i] - link.q_ref;
    const double s = std::sin(angle), c = std::cos(angle);
    Pose& X_WB = data.X_WB[i];
    for (int k = 0; k < 3; ++k) {
      if (k == unit) {
        X_WB.R.col(k) = R0.col(k);
      } else {
        X_WB.R.col(k) = c * R0.col(k) + s * a.cross(R0.col(k));
        if (unit < 0) X_WB.R.col(k) += ((1.0 - c) * link.axis_B[k]) * a;
      }
    }
    X_WB.p = at_origin ? data.anchor_W[i] : Vector3d(data.anchor_W[i] - X_WB.R * link.anchor_B);
    data.com_W[i] = X_WB.p + X_WB.R * link.com_B;
    R_WP = X_WB.R;
    p_WP = X_WB.p;
  }
  data.X_WT = data.X_WB[model.tool_link()] * model.X_BT();
}

void forward_motion(const ArmModel& model, ArmData& data, const VectorXq& qd, const VectorXq& qdd,
                    const Vector3d& a_base_W) {
  TELESAR_ASSERT_DATA(model, data);
  TELESAR_ASSERT_SIZE(qd, model.dof(), "qd");
  TELESAR_ASSERT_SIZE(qdd, model.dof(), "qdd");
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
