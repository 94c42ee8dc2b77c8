#include "telesar/jacobian.hpp"

#include "telesar/assert.hpp"

namespace telesar {

void tool_jacobian(const ArmModel& model, ArmData& data) {
  TELESAR_ASSERT_DATA(model, data);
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
  TELESAR_ASSERT_DATA(model, data);
  TELESAR_ASSERT_SIZE(qd, model.dof(), "qd");
  // d/dt of column i: axis_i turns at omega_i, the anchor moves at v_anchor_i, the tool at
  // v_T = J qd; so Jdot_i = [(omega_i x a_i) x (p_T - anchor_i) + a_i x (v_T - v_anchor_i); omega_i x a_i].
  const int k = model.tool_link();
  const Vector3d p_WT = data.X_WT.p;
  Vector3d v_T = Vector3d::Zero();
  for (int i = 0; i <= k; ++i) v_T += data.J_WT.col(i).head<3>() * qd[i];
  Vector3d omega = Vector3d::Zero(), v_anchor = Vector3d::Zero();
  Vector3d a_lin = Vector3d::Zero(), a_ang = Vector3d::Zero();
  for (int i = 0; i <= k; ++i) {
    const Vector3d a = data.axis_W[i];
    const Vector3d anchor = data.anchor_W[i];
    if (i > 0) v_anchor += omega.cross(Vector3d(anchor - data.anchor_W[i - 1]));
    omega += a * qd[i];
    const Vector3d a_dot = omega.cross(a);
    const Vector3d r = p_WT - anchor;
    const Vector3d dv = v_T - v_anchor;
    a_ang += a_dot * qd[i];
    a_lin += (a_dot.cross(r) + a.cross(dv)) * qd[i];
  }
  data.Jdot_qd_WT.head<3>() = a_lin;
  data.Jdot_qd_WT.tail<3>() = a_ang;
}

}  // namespace telesar
