#include "telesar/safety.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "telesar/rnea.hpp"

namespace telesar {

SafetyLimits default_safety_limits(const ArmModel& model) {
  SafetyLimits limits;
  limits.qd_max = VectorXq::Constant(model.dof(), 2.0);
  limits.stop_damping = VectorXq::Constant(model.dof(), 2.0);
  return limits;
}

SafetySupervisor::SafetySupervisor(const ArmModel& model, const SafetyLimits& limits, double dt)
    : model_(model), data_(model_), limits_(limits), dt_(dt), tau_(VectorXq::Zero(model.dof())), target_(tau_) {
  const int n = model.dof();
  auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  if (!positive(dt)) throw std::invalid_argument("dt must be finite and > 0");
  if (limits.qd_max.size() != n || !(limits.qd_max.array() > 0.0).all() || !limits.qd_max.allFinite())
    throw std::invalid_argument("qd_max must hold one finite value > 0 per joint");
  if (limits.stop_damping.size() != n || !(limits.stop_damping.array() >= 0.0).all() ||
      !limits.stop_damping.allFinite())
    throw std::invalid_argument("stop_damping must hold one finite value >= 0 per joint");
  if (!positive(limits.torque_rate_max)) throw std::invalid_argument("torque_rate_max must be > 0");
  if (!positive(limits.force_transient) || !positive(limits.force_quasi_static) ||
      limits.force_quasi_static > limits.force_transient)
    throw std::invalid_argument("need 0 < force_quasi_static <= force_transient");
  if (!positive(limits.quasi_static_time) || !positive(limits.stop_time) || !positive(limits.still_velocity))
    throw std::invalid_argument("quasi_static_time, stop_time and still_velocity must be > 0");
  if (limits.stale_cycles < 1) throw std::invalid_argument("stale_cycles must be >= 1");
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(model.link(i).tau_max))
      throw std::invalid_argument("every joint needs a finite torque limit for the supervisor");
}

std::uint32_t SafetySupervisor::detect(const VectorXq& q, const VectorXq& qd, const Vector6d& F_ext_WT,
                                       std::uint32_t external, int feedback_age) {
  std::uint32_t f = external & kExternalFaults;
  if (!q.allFinite() || !qd.allFinite() || !F_ext_WT.allFinite()) return f | kNonFiniteInput;
  for (int i = 0; i < model_.dof(); ++i) {
    const Link& link = model_.link(i);
    if (q[i] < link.q_min || q[i] > link.q_max) f |= kPositionLimit;
    if (std::abs(qd[i]) > limits_.qd_max[i]) f |= kVelocityLimit;
  }
  const double force = F_ext_WT.head<3>().norm();
  if (force > limits_.force_transient) f |= kForceTransient;
  over_force_time_ = force > limits_.force_quasi_static ? over_force_time_ + dt_ : 0.0;
  if (over_force_time_ >= limits_.quasi_static_time) f |= kForceQuasiStatic;
  if (feedback_age > limits_.stale_cycles) f |= kFeedbackStale;
  return f;
}

void SafetySupervisor::limit_and_rate(const VectorXq& target) {
  const double step = limits_.torque_rate_max * dt_;
  for (int i = 0; i < model_.dof(); ++i) {
    const double limit = model_.link(i).tau_max;
    double t = target[i];
    if (t > limit || t < -limit) {
      t = std::clamp(t, -limit, limit);
      active_ |= kTorqueClamped;
    }
    if (std::abs(t - tau_[i]) > step) {
      t = tau_[i] + (t > tau_[i] ? step : -step);
      active_ |= kTorqueRateLimited;
    }
    tau_[i] = t;
  }
}

const VectorXq& SafetySupervisor::check(const VectorXq& q, const VectorXq& qd, const VectorXq& tau_command,
                                        const Vector6d& F_ext_WT, std::uint32_t external, int feedback_age) {
  active_ = detect(q, qd, F_ext_WT, external, feedback_age);
  if (state_ == SafetyState::kRunning && !tau_command.allFinite()) active_ |= kNonFiniteTorque;
  latched_ |= active_ & kStoppingFaults;

  // Enter the stop the faults call for.
  if (active_ & kNonFiniteInput) {
    state_ = SafetyState::kDisabled;
  } else if (state_ == SafetyState::kRunning && latched_) {
    state_ = SafetyState::kControlledStop;
    stop_elapsed_ = 0.0;
  }

  // The torque of the state, always finite and within the limits.
  if (state_ == SafetyState::kRunning) {
    limit_and_rate(tau_command);
  } else if (state_ == SafetyState::kControlledStop) {
    gravity_torques(model_, data_, q);
    target_ = data_.tau - limits_.stop_damping.cwiseProduct(qd);
    limit_and_rate(target_);
    stop_elapsed_ += dt_;
    const bool still = qd.cwiseAbs().maxCoeff() < limits_.still_velocity && stop_elapsed_ > 10 * dt_;
    if (stop_elapsed_ >= limits_.stop_time || still) state_ = SafetyState::kDisabled;
  }
  if (state_ == SafetyState::kDisabled || !tau_.allFinite()) tau_.setZero();
  return tau_;
}

bool SafetySupervisor::reset() {
  if (active_ & kStoppingFaults) return false;
  state_ = SafetyState::kRunning;
  latched_ = 0;
  over_force_time_ = 0.0;
  stop_elapsed_ = 0.0;
  return true;
}

}  // namespace telesar

namespace telesar {

void SafetySupervisor::set_reference(const VectorXq& tau) {
  for (int i = 0; i < model_.dof(); ++i) {
    const double limit = model_.link(i).tau_max;
    tau_[i] = std::isfinite(tau[i]) ? std::clamp(tau[i], -limit, limit) : 0.0;
  }
}

}  // namespace telesar
