#include "telesar/momentum_observer.hpp"

#include <cmath>
#include <stdexcept>

#include "telesar/assert.hpp"
#include "telesar/crba.hpp"
#include "telesar/rnea.hpp"

namespace telesar {

MomentumObserver::MomentumObserver(const ArmModel& model, double gain)
    : gain_(gain),
      r_(VectorXq::Zero(model.dof())),
      integral_(VectorXq::Zero(model.dof())),
      p0_(VectorXq::Zero(model.dof())),
      M_prev_(MatrixXq::Zero(model.dof(), model.dof())) {
  if (!(std::isfinite(gain) && gain > 0.0)) throw std::invalid_argument("observer gain must be finite and > 0");
}

void MomentumObserver::reset() {
  started_ = false;
  r_.setZero();
  integral_.setZero();
}

const VectorXq& MomentumObserver::update(const ArmModel& model, ArmData& data, const VectorXq& qd,
                                         const VectorXq& tau_applied, const Vector6d& F_ext_WT, double dt) {
  TELESAR_ASSERT(r_.size() == model.dof(), "the observer was built for a model of " + std::to_string(r_.size()) +
                                               " joints, this model has " + std::to_string(model.dof()));
  TELESAR_ASSERT_DATA(model, data);
  TELESAR_ASSERT_SIZE(qd, model.dof(), "qd");
  TELESAR_ASSERT_SIZE(tau_applied, model.dof(), "tau_applied");
  // Joint-space wrench of the measured contact, before data.J_WT is used elsewhere.
  const VectorXq tau_ext = data.J_WT.transpose() * F_ext_WT;
  // n = C qd + G (Newton-Euler at qdd = 0, no wrench), then M.
  const VectorXq zero = VectorXq::Zero(model.dof());
  rnea_from_kinematics(model, data, qd, zero, Vector6d::Zero());
  const VectorXq n = data.tau;
  crba_from_kinematics(model, data);
  const VectorXq p = data.M * qd;
  if (!started_) {
    p0_ = p;
    integral_.setZero();
    r_.setZero();
    M_prev_ = data.M;
    started_ = true;
    return r_;
  }
  // C^T qd - G = Mdot qd - n.
  const VectorXq Mdot_qd = (data.M - M_prev_) * qd / dt;
  integral_ += (tau_applied + tau_ext + Mdot_qd - n + r_) * dt;
  r_ = gain_ * (p - p0_ - integral_);
  M_prev_ = data.M;
  return r_;
}

}  // namespace telesar
