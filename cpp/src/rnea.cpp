#include "telesar/rnea.hpp"

#include "telesar/assert.hpp"
#include "telesar/kinematics.hpp"

namespace telesar {

void rnea(const ArmModel& model, ArmData& data, const VectorXq& q, const VectorXq& qd, const VectorXq& qdd,
          const Vector6d& F_ext_WT) {
  TELESAR_ASSERT_DATA(model, data);
  TELESAR_ASSERT_SIZE(q, model.dof(), "q");
  TELESAR_ASSERT_SIZE(qd, model.dof(), "qd");
  TELESAR_ASSERT_SIZE(qdd, model.dof(), "qdd");
  forward_kinematics(model, data, q);
  rnea_from_kinematics(model, data, qd, qdd, F_ext_WT);
}

void rnea_from_kinematics(const ArmModel& model, ArmData& data, const VectorXq& qd, const VectorXq& qdd,
                          const Vector6d& F_ext_WT) {
  TELESAR_ASSERT_DATA(model, data);
  TELESAR_ASSERT_SIZE(qd, model.dof(), "qd");
  TELESAR_ASSERT_SIZE(qdd, model.dof(), "qdd");
  // Forward pass: gravity enters as an upward acceleration of the world.
  forward_motion(model, data, qd, qdd, -model.gravity_W());

  // Backward pass: wrench each link receives through its joint, about its anchor.
  const int n = model.dof();
  for (int i = n - 1; i >= 0; --i) {
    const Link& link = model.link(i);
    // Euler's equation in body axes: N = R (I_B alpha_B + omega_B x I_B omega_B).
    const Matrix3d& R = data.X_WB[i].R;
    const Vector3d w_B = R.transpose() * data.omega_W[i];
    const Vector3d alpha_B = R.transpose() * data.alpha_W[i];
    const Vector3d N = R * (link.I_com_B * alpha_B + w_B.cross(link.I_com_B * w_B));
    const Vector3d F = link.mass * data.a_com_W[i];
    Vector3d& f = data.f_W[i];
    Vector3d& m = data.n_W[i];
    f = F;
    m = N + (data.com_W[i] - data.anchor_W[i]).cross(F);
    if (i + 1 < n) {
      f += data.f_W[i + 1];
      m += data.n_W[i + 1] + (data.anchor_W[i + 1] - data.anchor_W[i]).cross(data.f_W[i + 1]);
    }
    if (i == model.tool_link()) {
      const Vector3d f_ext = F_ext_WT.head<3>();
      f -= f_ext;
      m -= F_ext_WT.tail<3>() + (data.X_WT.p - data.anchor_W[i]).cross(f_ext);
    }
    data.tau[i] = data.axis_W[i].dot(m) + link.armature * qdd[i];
  }
}

void gravity_torques(const ArmModel& model, ArmData& data, const VectorXq& q) {
  TELESAR_ASSERT_DATA(model, data);
  TELESAR_ASSERT_SIZE(q, model.dof(), "q");
  const VectorXq zero = VectorXq::Zero(model.dof());
  rnea(model, data, q, zero, zero, Vector6d::Zero());
}

}  // namespace telesar
