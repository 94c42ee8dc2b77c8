#include "telesar/gravity_compensation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "telesar/rnea.hpp"

namespace telesar {

GravityCompensation::GravityCompensation(const ArmModel& model, double damping)
    : model_(model), data_(model_), damping_(damping), zeros_(VectorXq::Zero(model.dof())) {
  if (!(std::isfinite(damping) && damping >= 0.0))
    throw std::invalid_argument("damping must be finite and >= 0 N m s/rad, got " + std::to_string(damping));
  out_.tau = VectorXq::Zero(model.dof());
}

void GravityCompensation::set_wrist_sensor(const WristSensor& sensor) {
  check_wrist_sensor(sensor);
  sensor_ = sensor;
  has_sensor_ = true;
}

const GravityStep& GravityCompensation::step_from_sensor(const VectorXq& q, const VectorXq& qd,
                                                         const Vector6d& wrench_S) {
  const int n = model_.dof();
  out_.tau.setZero();
  out_.F_ext_WT.setZero();
  out_.saturated = 0;
  out_.finite = q.size() == n && qd.size() == n && q.allFinite() && qd.allFinite() && wrench_S.allFinite();
  if (!out_.finite) return out_;
  // The torque: gravity less joint damping, clamped.
  gravity_torques(model_, data_, q);
  for (int i = 0; i < n; ++i) {
    const double limit = model_.link(i).tau_max, tau = data_.tau[i] - damping_ * qd[i];
    if (std::abs(tau) > limit) out_.saturated |= 1u << i;
    out_.tau[i] = std::clamp(tau, -limit, limit);
  }
  // The measured wrench, the hand compensated (at rest: qdd = 0), on the kinematics at q that
  // gravity_torques computed.
  if (has_sensor_) out_.F_ext_WT = estimate_external_wrench(model_, sensor_, data_, qd, zeros_, wrench_S);
  out_.finite = out_.tau.allFinite() && out_.F_ext_WT.allFinite();
  if (!out_.finite) out_.tau.setZero();
  return out_;
}

}  // namespace telesar
