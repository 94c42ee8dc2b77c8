#include "telesar/control_tick.hpp"

#include <limits>
#include <stdexcept>
#include <string>

#include "telesar/rnea.hpp"

namespace telesar {

namespace {

void check_dof(const ArmModel& controller, const SafetySupervisor& supervisor) {
  if (controller.dof() != supervisor.model().dof())
    throw std::invalid_argument("ControlTick: the controller's model has " + std::to_string(controller.dof()) +
                                " joints, the supervisor's " + std::to_string(supervisor.model().dof()));
}

}  // namespace

ControlTick::ControlTick(SafetySupervisor& supervisor)
    : supervisor_(&supervisor),
      data_(supervisor.model()),
      command_(VectorXq::Zero(supervisor.model().dof())),
      nan_(VectorXq::Constant(supervisor.model().dof(), std::numeric_limits<double>::quiet_NaN())) {
  out_.tau = VectorXq::Zero(supervisor.model().dof());
}

ControlTick::ControlTick(ImpedanceController& controller, SafetySupervisor& supervisor) : ControlTick(supervisor) {
  check_dof(controller.model(), supervisor);
  if (!controller.has_wrist_sensor())
    throw std::invalid_argument("ControlTick: the impedance controller has no wrist sensor: call set_wrist_sensor");
  impedance_ = &controller;
}

ControlTick::ControlTick(GravityCompensation& controller, SafetySupervisor& supervisor) : ControlTick(supervisor) {
  check_dof(controller.model(), supervisor);
  gravity_ = &controller;
}

void ControlTick::set_reference(const VectorXq& tau) { supervisor_->set_reference(tau); }

void ControlTick::start_from_gravity(const VectorXq& q) {
  // Before the first tick the brakes carried the arm: the rate limit starts from its gravity torque.
  if (supervisor_->ticks() > 0 || supervisor_->has_reference() || !q.allFinite()) return;
  gravity_torques(supervisor_->model(), data_, q);
  supervisor_->set_reference(data_.tau);
}

// q, qd and wrench_S of the supervisor's size and finite: the reading may reach the controller.
bool ControlTick::usable(const VectorXq& q, const VectorXq& qd, const Vector6d& wrench_S) const {
  const int n = supervisor_->model().dof();
  return q.size() == n && qd.size() == n && q.allFinite() && qd.allFinite() && wrench_S.allFinite();
}

// The controller's torque into command_ (NaN where it failed), the wrench it measured and the
// joints it saturated into out_; a reading not usable leaves the command and the wrench NaN.
void ControlTick::controller_step(const VectorXq& q, const VectorXq& qd, const Vector6d& wrench_S,
                                  const ImpedanceTarget& target) {
  command_ = nan_;
  out_.F_ext_WT.setConstant(std::numeric_limits<double>::quiet_NaN());
  out_.saturated = 0;
  if (!usable(q, qd, wrench_S)) return;
  out_.F_ext_WT.setZero();  // a tick without a controller measures none
  if (impedance_) {
    const ImpedanceStep& s = impedance_->step_from_sensor(q, qd, wrench_S, target);
    if (s.finite) command_ = s.tau;
    out_.F_ext_WT = s.F_ext_WT, out_.saturated = s.saturated;
  } else if (gravity_) {
    const GravityStep& s = gravity_->step_from_sensor(q, qd, wrench_S);
    if (s.finite) command_ = s.tau;
    out_.F_ext_WT = s.F_ext_WT, out_.saturated = s.saturated;
  }
}

const TickResult& ControlTick::step(const VectorXq& q, const VectorXq& qd, const Vector6d& wrench_S,
                                    const ImpedanceTarget& target, std::uint32_t external, int feedback_age,
                                    int sensor_age) {
  controller_step(q, qd, wrench_S, target);
  decide(q, qd, command_, out_.F_ext_WT, external, feedback_age, sensor_age);
  out_.reading_finite = usable(q, qd, wrench_S);
  return out_;
}

const TickResult& ControlTick::supervise(const VectorXq& q, const VectorXq& qd, const VectorXq& tau_command,
                                         const Vector6d& F_ext_WT, std::uint32_t external, int feedback_age,
                                         int sensor_age) {
  out_.saturated = 0;
  out_.reading_finite = true;
  decide(q, qd, tau_command, F_ext_WT, external, feedback_age, sensor_age);
  return out_;
}

// The supervisor's decision on a command and the wrench it was computed with: the torque to
// send or the brake, and the counts.
void ControlTick::decide(const VectorXq& q, const VectorXq& qd, const VectorXq& tau_command, const Vector6d& F_ext_WT,
                         std::uint32_t external, int feedback_age, int sensor_age) {
  start_from_gravity(q);
  out_.command_finite = tau_command.allFinite();
  out_.F_ext_WT = F_ext_WT;
  out_.tau = supervisor_->check(q, qd, tau_command, F_ext_WT, external & kExternalFaults, feedback_age, sensor_age);
  out_.brake = supervisor_->state() == SafetyState::kDisabled;
  rate_limited_ticks_ += (supervisor_->active() & kTorqueRateLimited) != 0;
  clamped_ticks_ += (supervisor_->active() & kTorqueClamped) != 0;
  ++ticks_;
}

bool ControlTick::restart(const VectorXq& q, const VectorXq& qd, const Vector6d& wrench_S, std::uint32_t external,
                          int feedback_age, int sensor_age) {
  if (supervisor_->state() == SafetyState::kRunning) return true;  // no stop to leave
  // The reading checked (the supervisor is stopped: the command is not), then the reset.
  controller_step(q, qd, wrench_S, ImpedanceTarget{});
  supervisor_->check(q, qd, nan_, out_.F_ext_WT, external & kExternalFaults, feedback_age, sensor_age);
  if (!supervisor_->reset()) return false;
  gravity_torques(supervisor_->model(), data_, q);
  supervisor_->set_reference(data_.tau);
  return true;
}

}  // namespace telesar
