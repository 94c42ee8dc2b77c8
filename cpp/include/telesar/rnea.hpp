// Recursive Newton-Euler inverse dynamics (Craig ch. 6, in the world frame).
// Argument sizes and data are checked in debug builds (telesar/assert.hpp).
#pragma once

#include "telesar/model.hpp"

namespace telesar {

// tau = M(q) qdd + V(q, qd) + G(q) + armature * qdd - J_WT^T F_ext  [N m]:
// the paper's eq. (1) with rotor inertia. q, qd, qdd: size dof [rad, rad/s,
// rad/s^2]; F_ext_WT: [force [N]; torque about the tool origin [N m]] in W,
// exerted by the environment on the tool. Runs forward_kinematics(q).
// Writes data.tau (and the kinematic/motion/force fields).
void rnea(const ArmModel& model, ArmData& data, const VectorXq& q, const VectorXq& qd, const VectorXq& qdd,
          const Vector6d& F_ext_WT);

// The same when forward_kinematics(q) has already run on data.
void rnea_from_kinematics(const ArmModel& model, ArmData& data, const VectorXq& qd, const VectorXq& qdd,
                          const Vector6d& F_ext_WT);

// G(q) [N m]: the torques that hold the arm still against gravity.
// Writes data.tau.
void gravity_torques(const ArmModel& model, ArmData& data, const VectorXq& q);

}  // namespace telesar
