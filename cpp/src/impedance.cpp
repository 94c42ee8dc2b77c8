#include "telesar/impedance.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>

#include "telesar/checks.hpp"
#include "telesar/jacobian.hpp"
#include "telesar/kinematics.hpp"
#include "telesar/rnea.hpp"
#include "telesar/so3.hpp"

namespace telesar {
namespace {

void require(bool ok, const std::string& name, const char* what) {
  if (!ok) throw std::invalid_argument(name + " must be " + what);
}

// Bounds on the gains: a mass matrix is inverted every tick.
constexpr double kMaxGainEntry = 1e9;      // |entry| of any gain matrix
constexpr double kMinMassEigenvalue = 1e-6;  // [kg], [kg m^2]
constexpr double kMaxMassCondition = 1e8;  // largest / smallest eigenvalue

std::string short_num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", x);
  return buf;
}

// Every entry of a gain within +-kMaxGainEntry.
void require_bounded(const Matrix3d& G, const char* name) {
  const double largest = G.cwiseAbs().maxCoeff();
  if (!(largest <= kMaxGainEntry))
    throw std::invalid_argument(std::string(name) + " entries must be at most " + short_num(kMaxGainEntry) +
                                " in magnitude (largest |entry| " + short_num(largest) + ")");
}

// A symmetric positive definite mass matrix whose inverse is well conditioned.
void require_invertible_mass(const Matrix3d& M, const char* name) {
  const Vector3d lambda = eigenvalues(M);  // ascending
  const double smallest = lambda[0], largest = lambda[2];
  const bool small = !(smallest >= kMinMassEigenvalue), ill = !(largest <= kMaxMassCondition * smallest);
  if (!small && !ill) return;  // the message is built only on failure: a tick may set gains
  const std::string rule = std::string(name) +
                           " must be symmetric positive definite with eigenvalues >= " + short_num(kMinMassEigenvalue) +
                           " and condition number <= " + short_num(kMaxMassCondition);
  throw std::invalid_argument(small ? rule + " (smallest eigenvalue " + short_num(smallest) + ")"
                                    : rule + " (condition number " + short_num(largest / smallest) + ")");
}

}  // namespace

ImpedanceController::ImpedanceController(const ArmModel& model, Redundancy redundancy, int joint,
                                         double singular_threshold, double max_damping)
    : model_(model),
      data_(model_),
      redundancy_(redundancy),
      joint_(joint),
      inverse_(singular_threshold, max_damping),
      observer_(model, 1.0),
      J_task_(6, model.dof()) {
  const int task_dof = redundancy == Redundancy::kJointPd ? model.dof() - 1 : model.dof();
  if (task_dof < 6)
    throw std::invalid_argument("impedance control needs at least 6 joints for the task, the arm has " +
                                std::to_string(model.dof()));
  if (redundancy == Redundancy::kJointPd && (joint < 0 || joint >= model.dof()))
    throw std::invalid_argument("PD joint index out of range");
  set_gains(ImpedanceGains{});
  J_task_.resize(6, task_dof);
  out_.tau = VectorXq::Zero(model.dof());
  out_.tau_request = VectorXq::Zero(model.dof());
  out_.qdd_star = VectorXq::Zero(model.dof());
  out_.xdd_star.setZero();
  out_.error_WT.setZero();
  out_.V_WT.setZero();
  out_.F_ext_WT.setZero();
  out_.tau_disturbance = VectorXq::Zero(model.dof());
  disturbance_limit_ = VectorXq(model.dof());
  for (int i = 0; i < model.dof(); ++i) disturbance_limit_[i] = std::max(3.0 * model.link(i).friction_loss, 0.5);
  for (VectorXq& tau : tau_history_) tau = VectorXq::Zero(model.dof());
}

void ImpedanceController::set_disturbance_observer(double gain, double dt, int torque_delay) {
  require(std::isfinite(dt) && dt > 0.0, "dt", "finite and > 0");
  require(torque_delay >= 0 && torque_delay < kHistory - 1, "torque_delay", "in [0, 6]");
  observer_ = MomentumObserver(model_, gain);
  observer_dt_ = dt;
  torque_delay_ = torque_delay;
  observer_on_ = true;
}

void ImpedanceController::set_disturbance_limits(const VectorXq& limit) {
  require(limit.size() == model_.dof() && limit.allFinite() && (limit.array() >= 0.0).all(), "limit",
          "finite, >= 0, one per joint");
  disturbance_limit_ = limit;
}

void ImpedanceController::set_gains(const ImpedanceGains& g) {
  require(is_pd(g.Md), "Md", "finite, symmetric and positive definite");
  require(is_pd(g.Bd), "Bd", "finite, symmetric and positive definite");
  require(is_psd(g.Kd), "Kd", "finite, symmetric and positive semi-definite");
  require(is_pd(g.Md_rot), "Md_rot", "finite, symmetric and positive definite");
  require(is_pd(g.Bd_rot), "Bd_rot", "finite, symmetric and positive definite");
  require(is_psd(g.Kd_rot), "Kd_rot", "finite, symmetric and positive semi-definite");
  const std::pair<const Matrix3d*, const char*> all[] = {
      {&g.Md, "Md"}, {&g.Bd, "Bd"}, {&g.Kd, "Kd"}, {&g.Md_rot, "Md_rot"}, {&g.Bd_rot, "Bd_rot"}, {&g.Kd_rot, "Kd_rot"}};
  for (const auto& [G, name] : all) require_bounded(*G, name);
  require_invertible_mass(g.Md, "Md");
  require_invertible_mass(g.Md_rot, "Md_rot");
  gains_ = g;
  Md_inv_ = g.Md.inverse();
  Md_rot_inv_ = g.Md_rot.inverse();
}

void ImpedanceController::set_redundancy(Redundancy redundancy) {
  if (redundancy == Redundancy::kJointPd && model_.dof() < 7)
    throw std::invalid_argument("JOINT_PD needs at least 7 joints, the arm has " + std::to_string(model_.dof()));
  if (redundancy == Redundancy::kJointPd && (joint_ < 0 || joint_ >= model_.dof()))
    throw std::invalid_argument("JOINT_PD needs the PD joint: this controller was built without one");
  redundancy_ = redundancy;
  J_task_.resize(6, redundancy == Redundancy::kJointPd ? model_.dof() - 1 : model_.dof());
}

void ImpedanceController::set_joint_pd(double kp, double kd) {
  require(std::isfinite(kp) && kp > 0.0, "kp", "finite and > 0");
  require(std::isfinite(kd) && kd > 0.0, "kd", "finite and > 0");
  kp_ = kp;
  kd_ = kd;
}

void ImpedanceController::set_wrist_sensor(const WristSensor& sensor) {
  check_wrist_sensor(sensor);
  sensor_ = sensor;
  has_sensor_ = true;
}

const ImpedanceStep& ImpedanceController::fail_safe() {
  out_.finite = false;
  out_.tau.setZero();
  out_.qdd_star.setZero();
  out_.tau_disturbance.setZero();
  out_.saturated = 0;
  observer_.reset();
  history_head_ = (history_head_ + 1) % kHistory;
  tau_history_[history_head_].setZero();
  return out_;
}

bool ImpedanceController::begin(const VectorXq& q, const VectorXq& qd, const ImpedanceTarget& target) {
  out_.finite = true;
  // Always on (telesar/assert.hpp): a wrong size or a non-finite input takes the fail-safe.
  const int n = model_.dof();
  if (q.size() != n || qd.size() != n) return false;
  const bool ok = q.allFinite() && qd.allFinite() && target.X_WT0.R.allFinite() && target.X_WT0.p.allFinite() &&
                  target.V_WT0.allFinite() && target.A_WT0.allFinite() && target.F_WT0.allFinite() &&
                  std::isfinite(target.q_joint0) && std::isfinite(target.qd_joint0);
  if (ok) forward_kinematics(model_, data_, q);
  return ok;
}

const ImpedanceStep& ImpedanceController::step(const VectorXq& q, const VectorXq& qd, const Vector6d& F_ext_WT,
                                               const ImpedanceTarget& target) {
  if (!begin(q, qd, target) || !F_ext_WT.allFinite()) return fail_safe();
  out_.F_ext_WT = F_ext_WT;
  return finish(q, qd, target);
}

const ImpedanceStep& ImpedanceController::step_from_sensor(const VectorXq& q, const VectorXq& qd,
                                                           const Vector6d& wrench_S, const ImpedanceTarget& target) {
  if (!has_sensor_ || !begin(q, qd, target) || !wrench_S.allFinite()) return fail_safe();
  out_.F_ext_WT = estimate_external_wrench(model_, sensor_, data_, qd, out_.qdd_star, wrench_S);
  return finish(q, qd, target);
}

const ImpedanceStep& ImpedanceController::finish(const VectorXq& q, const VectorXq& qd, const ImpedanceTarget& target) {
  const int n = model_.dof();
  const Vector6d& F_ext_WT = out_.F_ext_WT;

  // Measured tool pose and twist, and the pose error on SO(3).
  tool_jacobian(model_, data_);
  const Matrix6Xq& J = data_.J_WT;
  out_.V_WT = J * qd;
  out_.error_WT.head<3>() = data_.X_WT.p - target.X_WT0.p;
  out_.error_WT.tail<3>() = rotation_vector(data_.X_WT.R * target.X_WT0.R.transpose());

  // Friction and model errors seen by the momentum observer (bounded).
  out_.tau_disturbance.setZero();
  if (observer_on_) {
    const VectorXq& tau_applied = tau_history_[(history_head_ - torque_delay_ + kHistory) % kHistory];
    const VectorXq& r = observer_.update(model_, data_, qd, tau_applied, F_ext_WT, observer_dt_);
    out_.tau_disturbance = r.cwiseMax(-disturbance_limit_).cwiseMin(disturbance_limit_);
  }

  // Eq. (2) solved for the acceleration: xdd* = xdd0 + Md^-1 (F_ext + F_0 - Bd (xd - xd0) - Kd e).
  const Vector6d dV = out_.V_WT - target.V_WT0;
  const Vector6d F = F_ext_WT + target.F_WT0;
  out_.xdd_star.head<3>() =
      target.A_WT0.head<3>() + Md_inv_ * (F.head<3>() - gains_.Bd * dV.head<3>() - gains_.Kd * out_.error_WT.head<3>());
  out_.xdd_star.tail<3>() = target.A_WT0.tail<3>() + Md_rot_inv_ * (F.tail<3>() - gains_.Bd_rot * dV.tail<3>() -
                                                                    gains_.Kd_rot * out_.error_WT.tail<3>());

  // qdd* = J^-1 (xdd* - Jdot qd), with the PD joint's own acceleration moved to the right side.
  tool_jacobian_dot_qdot(model_, data_, qd);
  Vector6d b = out_.xdd_star - data_.Jdot_qd_WT;
  if (redundancy_ == Redundancy::kJointPd) {
    const double qdd_j = kp_ * (target.q_joint0 - q[joint_]) + kd_ * (target.qd_joint0 - qd[joint_]);
    b -= J.col(joint_) * qdd_j;
    for (int i = 0, c = 0; i < n; ++i)
      if (i != joint_) J_task_.col(c++) = J.col(i);
    const VectorXq& x = inverse_.solve(J_task_, b);
    for (int i = 0, c = 0; i < n; ++i) out_.qdd_star[i] = (i == joint_) ? qdd_j : x[c++];
  } else {
    out_.qdd_star = inverse_.solve(J, b);
  }
  out_.sigma_min = inverse_.sigma_min();
  out_.damping = inverse_.lambda();

  // Newton-Euler with the measured wrench (eq. 1), minus the disturbance, then the torque limits.
  rnea_from_kinematics(model_, data_, qd, out_.qdd_star, F_ext_WT);
  out_.tau_request = data_.tau - out_.tau_disturbance;
  if (!out_.tau_request.allFinite()) return fail_safe();
  out_.saturated = 0;
  for (int i = 0; i < n; ++i) {
    const double limit = model_.link(i).tau_max;
    const double t = out_.tau_request[i];
    out_.tau[i] = t > limit ? limit : (t < -limit ? -limit : t);
    if (out_.tau[i] != t) out_.saturated |= (1u << i);
  }
  history_head_ = (history_head_ + 1) % kHistory;
  tau_history_[history_head_] = out_.tau;
  return out_;
}

}  // namespace telesar
