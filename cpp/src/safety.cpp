#include "telesar/safety.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "telesar/rnea.hpp"

namespace telesar {
namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}

bool positive(double x) { return std::isfinite(x) && x > 0.0; }

// A time [s] as a number of ticks of dt: max(1, round(time / dt)).
int ticks_of(double time, double dt, const char* name) {
  const double n = std::round(time / dt);
  require(n <= 1e9, std::string(name) + " must be at most 1e9 control periods");
  return std::max(1, static_cast<int>(n));
}

// A number for a message ("1e-320", "0.5", "inf").
std::string message_num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

// Bit index of a single-bit fault.
int bit_index(std::uint32_t bit) {
  int k = 0;
  while (bit >>= 1) ++k;
  return k;
}

}  // namespace

SafetyLimits default_safety_limits(const ArmModel& model) {
  const int n = model.dof();
  SafetyLimits limits;
  limits.q_min = VectorXq(n);
  limits.q_max = VectorXq(n);
  for (int i = 0; i < n; ++i) {
    limits.q_min[i] = model.link(i).q_min;
    limits.q_max[i] = model.link(i).q_max;
  }
  limits.qd_max = VectorXq::Constant(n, kDefaultQdMax);
  limits.stop_damping = VectorXq::Constant(n, kDefaultStopDamping);
  return limits;
}

void validate_safety_limits(const SafetyLimits& limits, const ArmModel& model) {
  const int n = model.dof();
  const std::string per_joint = "one entry per joint (" + std::to_string(n) + ")";
  require(limits.q_min.size() == n, "q_min must hold " + per_joint + ", got " + std::to_string(limits.q_min.size()));
  require(limits.q_max.size() == n, "q_max must hold " + per_joint + ", got " + std::to_string(limits.q_max.size()));
  // Joint limits [rad]: within the model's (a configuration may only narrow them).
  constexpr double inf = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    const Link& link = model.link(i);
    const double lo = limits.q_min[i], hi = limits.q_max[i];
    const std::string joint = " of joint " + std::to_string(i) + " (" + link.joint_name + ")";
    require(!std::isnan(lo) && lo < inf, "q_min" + joint + " must be a number < inf, got " + message_num(lo));
    require(!std::isnan(hi) && hi > -inf, "q_max" + joint + " must be a number > -inf, got " + message_num(hi));
    require(lo < hi, "q_min" + joint + " must be < q_max, got " + message_num(lo) + " >= " + message_num(hi));
    require(lo >= link.q_min,
            "q_min" + joint + " must be >= the model's limit " + message_num(link.q_min) + ", got " + message_num(lo));
    require(hi <= link.q_max,
            "q_max" + joint + " must be <= the model's limit " + message_num(link.q_max) + ", got " + message_num(hi));
    require(std::isfinite(link.tau_max), "every joint needs a finite torque limit for the supervisor");
  }
  require(limits.qd_max.size() == n && limits.qd_max.allFinite() && (limits.qd_max.array() > 0.0).all(),
          "qd_max must hold " + per_joint + ", each finite and > 0");
  require(
      limits.stop_damping.size() == n && limits.stop_damping.allFinite() && (limits.stop_damping.array() >= 0.0).all(),
      "stop_damping must hold " + per_joint + ", each finite and >= 0");
  require(positive(limits.torque_rate_max),
          "torque_rate_max must be finite and > 0, got " + message_num(limits.torque_rate_max));
  require(positive(limits.force_transient),
          "force_transient must be finite and > 0, got " + message_num(limits.force_transient));
  require(positive(limits.force_quasi_static) && limits.force_quasi_static <= limits.force_transient,
          "force_quasi_static must be finite with 0 < force_quasi_static <= force_transient, got " +
              message_num(limits.force_quasi_static) + " and " + message_num(limits.force_transient));
  // Times [s].
  const std::pair<const char*, double> times[] = {{"quasi_static_time", limits.quasi_static_time},
                                                  {"stale_time", limits.stale_time},
                                                  {"ft_stale_time", limits.ft_stale_time},
                                                  {"stop_time", limits.stop_time},
                                                  {"overrun_time", limits.overrun_time}};
  for (const auto& [name, t] : times)
    require(positive(t), std::string(name) + " must be finite and > 0, got " + message_num(t));
}

SafetySupervisor::SafetySupervisor(const ArmModel& model, const SafetyLimits& limits, double dt)
    : model_(model), data_(model_), limits_(limits), dt_(dt), tau_(VectorXq::Zero(model.dof())), target_(tau_) {
  require(positive(dt), "dt must be finite and > 0");
  validate_safety_limits(limits, model);
  stale_ticks_ = ticks_of(limits.stale_time, dt, "stale_time");
  ft_stale_ticks_ = ticks_of(limits.ft_stale_time, dt, "ft_stale_time");
  stop_ticks_ = ticks_of(limits.stop_time, dt, "stop_time");
  quasi_static_ticks_ = ticks_of(limits.quasi_static_time, dt, "quasi_static_time");
}

// Keeps the detail of a detected fault for its event.
void SafetySupervisor::note(std::uint32_t bit, int joint, double value, double limit) {
  FaultEvent& e = detail_[static_cast<size_t>(bit_index(bit))];
  e.fault = bit;
  e.tick = ticks_;
  e.joint = joint;
  e.value = value;
  e.limit = limit;
}

std::uint32_t SafetySupervisor::detect(const VectorXq& q, const VectorXq& qd, const Vector6d& F_ext_WT,
                                       std::uint32_t external, int feedback_age, int sensor_age) {
  const int n = model_.dof();
  // External faults carry no detail.
  std::uint32_t f = external & kExternalFaults;
  for (int k = 0; k < kStoppingFaultCount; ++k)
    if (f & (1u << k)) note(1u << k, -1, 0.0, 0.0);
  // Ages [ticks]: a negative sensor_age means no F/T sensor.
  if (feedback_age > stale_ticks_) {
    f |= kFeedbackStale;
    note(kFeedbackStale, -1, feedback_age, stale_ticks_);
  }
  if (sensor_age >= 0 && sensor_age > ft_stale_ticks_) {
    f |= kSensorStale;
    note(kSensorStale, -1, sensor_age, ft_stale_ticks_);
  }
  // A q or qd of the wrong size (always checked): value its size, limit the dof.
  if (q.size() != n || qd.size() != n) {
    const bool q_wrong = q.size() != n;
    note(kNonFiniteInput, -1, static_cast<double>(q_wrong ? q.size() : qd.size()), n);
    return f | kNonFiniteInput;
  }
  // Non-finite inputs: the first joint of q, then of qd, or -1 for the wrench.
  if (!q.allFinite() || !qd.allFinite() || !F_ext_WT.allFinite()) {
    int joint = -1;
    double value = 0.0;
    for (int i = 0; i < n && joint < 0; ++i)
      if (!std::isfinite(q[i])) joint = i, value = q[i];
    for (int i = 0; i < n && joint < 0; ++i)
      if (!std::isfinite(qd[i])) joint = i, value = qd[i];
    for (int k = 0; k < 6 && joint < 0; ++k)
      if (!std::isfinite(F_ext_WT[k])) {
        value = F_ext_WT[k];
        break;
      }
    note(kNonFiniteInput, joint, value, 0.0);
    return f | kNonFiniteInput;
  }
  // Joint limits: the first joint outside and the bound it crossed.
  for (int i = 0; i < n; ++i) {
    if (!(f & kPositionLimit) && (q[i] < limits_.q_min[i] || q[i] > limits_.q_max[i])) {
      f |= kPositionLimit;
      note(kPositionLimit, i, q[i], q[i] < limits_.q_min[i] ? limits_.q_min[i] : limits_.q_max[i]);
    }
    if (!(f & kVelocityLimit) && std::abs(qd[i]) > limits_.qd_max[i]) {
      f |= kVelocityLimit;
      note(kVelocityLimit, i, qd[i], limits_.qd_max[i]);
    }
  }
  // Contact force [N] (ISO/TS 15066): transient at once, quasi-static after quasi_static_time.
  const double force = F_ext_WT.head<3>().norm();
  if (force > limits_.force_transient) {
    f |= kForceTransient;
    note(kForceTransient, -1, force, limits_.force_transient);
  }
  over_force_ticks_ = force > limits_.force_quasi_static ? std::min(over_force_ticks_ + 1, quasi_static_ticks_) : 0;
  if (over_force_ticks_ >= quasi_static_ticks_) {
    f |= kForceQuasiStatic;
    note(kForceQuasiStatic, -1, force, limits_.force_quasi_static);
  }
  return f;
}

// Records the first latch of each fault, in bit order (fixed storage).
void SafetySupervisor::record(std::uint32_t newly_latched) {
  for (int k = 0; k < kStoppingFaultCount && event_count_ < kStoppingFaultCount; ++k)
    if (newly_latched & (1u << k)) events_[static_cast<size_t>(event_count_++)] = detail_[static_cast<size_t>(k)];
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
                                        const Vector6d& F_ext_WT, std::uint32_t external, int feedback_age,
                                        int sensor_age) {
  active_ = detect(q, qd, F_ext_WT, external, feedback_age, sensor_age);
  // A command of the wrong size (value its size, limit the dof) or not finite (the first such joint).
  if (state_ == SafetyState::kRunning && tau_command.size() != model_.dof()) {
    active_ |= kNonFiniteTorque;
    note(kNonFiniteTorque, -1, static_cast<double>(tau_command.size()), model_.dof());
  } else if (state_ == SafetyState::kRunning && !tau_command.allFinite()) {
    active_ |= kNonFiniteTorque;
    int joint = 0;
    while (std::isfinite(tau_command[joint])) ++joint;
    note(kNonFiniteTorque, joint, tau_command[joint], 0.0);
  }
  const std::uint32_t newly = active_ & kStoppingFaults & ~latched_;
  if (newly) record(newly);
  latched_ |= newly;
  ++ticks_;

  // Enter the stop the faults call for; a finished controlled stop disables.
  if (active_ & kNonFiniteInput) {
    state_ = SafetyState::kDisabled;
  } else if (state_ == SafetyState::kRunning && latched_) {
    state_ = SafetyState::kControlledStop;
    stop_ticks_done_ = 0;
  } else if (state_ == SafetyState::kControlledStop && stop_ticks_done_ >= stop_ticks_) {
    state_ = SafetyState::kDisabled;
  }

  // The torque of the state, always finite and within the limits.
  if (state_ == SafetyState::kRunning) {
    limit_and_rate(tau_command);
  } else if (state_ == SafetyState::kControlledStop) {
    gravity_torques(model_, data_, q);
    target_ = data_.tau - limits_.stop_damping.cwiseProduct(qd);
    limit_and_rate(target_);
    ++stop_ticks_done_;
  }
  if (state_ == SafetyState::kDisabled || !tau_.allFinite()) tau_.setZero();
  return tau_;
}

bool SafetySupervisor::reset() {
  if (active_ & kStoppingFaults) return false;
  state_ = SafetyState::kRunning;
  latched_ = 0;
  event_count_ = 0;
  over_force_ticks_ = 0;
  stop_ticks_done_ = 0;
  return true;
}

void SafetySupervisor::set_reference(const VectorXq& tau) {
  if (tau.size() != model_.dof())
    throw std::invalid_argument("set_reference: tau must have size " + std::to_string(model_.dof()) +
                                " (the model's dof), got " + std::to_string(tau.size()));
  for (int i = 0; i < model_.dof(); ++i) {
    const double limit = model_.link(i).tau_max;
    tau_[i] = std::isfinite(tau[i]) ? std::clamp(tau[i], -limit, limit) : 0.0;
  }
  referenced_ = true;
}

}  // namespace telesar
