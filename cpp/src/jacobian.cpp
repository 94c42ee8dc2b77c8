#include "telesar/jacobian.hpp"

#include "telesar/kinematics.hpp"

namespace telesar {

void tool_jacobian(const ArmModel& model, ArmData& data) {
  const Vector3d& p_WT = data.X_WT.p;
  for (int i = 0; i < model.dof(); ++i) {
    if (i > model.tool_link()) {
      data.J_WT.col(i).setZero();
      continue;
    }
    data.J_WT.col(i).head<3>() = data.axis_W[i].cross(p_WT - data.anchor_W[i]);
    data.J_WT.col(i).tail<3>() = data.axis_W[i];
  }
}

void tool_jacobian_dot_qdot(const ArmModel& model, ArmData& data, const VectorXq& qd) {
  // Tool-link motion with qdd = 0 and a still world.
  forward_motion(model, data, qd, VectorXq::Zero(model.dof()), Vector3d::Zero());
  const int k = model.tool_link();
  const Vector3d& omega = data.omega_W[k];
  const Vector3d& alpha = data.alpha_W[k];
  const Vector3d r = data.X_WT.p - data.anchor_W[k];
  data.Jdot_qd_WT.head<3>() = data.a_anchor_W[k] + alpha.cross(r) + omega.cross(omega.cross(r));
  data.Jdot_qd_WT.tail<3>() = alpha;
}

}  // namespace telesar
