#include "telesar/wrist_sensor.hpp"

#include <cmath>
#include <stdexcept>

#include "telesar/assert.hpp"
#include "telesar/checks.hpp"
#include "telesar/kinematics.hpp"
#include "telesar/so3.hpp"

namespace telesar {

void check_wrist_sensor(const WristSensor& s) {
  if (!is_rotation(s.X_BS.R) || !s.X_BS.p.allFinite())
    throw std::invalid_argument("WristSensor: X_BS is not a rigid transform");
  if (!(std::isfinite(s.hand_mass) && s.hand_mass >= 0.0))
    throw std::invalid_argument("WristSensor: hand_mass must be finite and >= 0");
  if (!s.hand_com_S.allFinite()) throw std::invalid_argument("WristSensor: hand_com_S is not finite");
  if (!is_psd(s.hand_I_com_S))
    throw std::invalid_argument("WristSensor: hand_I_com_S must be symmetric positive semi-definite");
}

Vector6d estimate_external_wrench(const ArmModel& model, const WristSensor& sensor, ArmData& data, const VectorXq& qd,
                                  const VectorXq& qdd, const Vector6d& wrench_S) {
  TELESAR_ASSERT_DATA(model, data);
  TELESAR_ASSERT_SIZE(qd, model.dof(), "qd");
  TELESAR_ASSERT_SIZE(qdd, model.dof(), "qdd");
  // Hand motion; the world accelerates at -g so a_c below is a_c - g.
  forward_motion(model, data, qd, qdd, -model.gravity_W());
  const int k = model.tool_link();
  const Pose X_WS = data.X_WB[k] * sensor.X_BS;
  const Vector3d p_c = X_WS.p + X_WS.R * sensor.hand_com_S;
  const Vector3d& w = data.omega_W[k];
  const Vector3d& alpha = data.alpha_W[k];
  const Vector3d r = p_c - data.anchor_W[k];
  const Vector3d a_c_minus_g = data.a_anchor_W[k] + alpha.cross(r) + w.cross(w.cross(r));
  const Matrix3d I_W = X_WS.R * sensor.hand_I_com_S * X_WS.R.transpose();

  // Newton-Euler on the hand, sensor wrench rotated into W.
  const Vector3d f_S = X_WS.R * wrench_S.head<3>();
  const Vector3d t_S = X_WS.R * wrench_S.tail<3>();
  Vector6d F;
  F.head<3>() = sensor.hand_mass * a_c_minus_g - f_S;
  const Vector3d& p_T = data.X_WT.p;
  F.tail<3>() = I_W * alpha + w.cross(I_W * w) - t_S - (X_WS.p - p_c).cross(f_S) - (p_T - p_c).cross(F.head<3>());
  return F;
}

}  // namespace telesar
