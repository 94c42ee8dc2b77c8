// Generalized-momentum observer of the joint torques the model does not explain.
//
// With p = M(q) qd, the arm obeys dp/dt = tau + J^T F_ext + C^T qd - G + tau_d,
// where tau_d collects friction and model errors. The residual
//   r = K (p - p(0) - integral(tau + J^T F_ext + C^T qd - G + r) dt)
// follows tau_d through a first-order lag of bandwidth K [1/s] (De Luca &
// Mattone 2003) without joint accelerations; the measured tool wrench is
// accounted for, so r does not contain the hand's contact. C^T qd = Mdot qd -
// C qd, with Mdot qd by differences of M between ticks.
// Argument sizes and data are checked in debug builds (telesar/assert.hpp).
#pragma once

#include "telesar/model.hpp"

namespace telesar {

class MomentumObserver {
 public:
  // gain [1/s] > 0.
  MomentumObserver(const ArmModel& model, double gain);

  // Restarts from the state (q, qd) on the next update.
  void reset();

  // One tick at state (q, qd) [rad, rad/s] with tau_applied [N m] acting over
  // the last dt [s] and the measured tool wrench F_ext_WT. Requires
  // forward_kinematics(q) and tool_jacobian on data; overwrites data.M,
  // data.tau and the motion fields. Returns r (size dof) [N m].
  const VectorXq& update(const ArmModel& model, ArmData& data, const VectorXq& qd, const VectorXq& tau_applied,
                         const Vector6d& F_ext_WT, double dt);

  const VectorXq& residual() const { return r_; }
  double gain() const { return gain_; }

 private:
  double gain_;
  bool started_ = false;
  VectorXq r_, integral_, p0_;
  MatrixXq M_prev_;
};

}  // namespace telesar
