// Forward kinematics of every link and of the tool, and the propagation of
// link velocities and classical accelerations along the chain.
// Argument sizes and data are checked in debug builds (telesar/assert.hpp).
#pragma once

#include "telesar/model.hpp"

namespace telesar {

// Poses of every link and of the tool for joint angles q (size dof, [rad]).
// Writes data.X_WB, axis_W, anchor_W, com_W and X_WT.
void forward_kinematics(const ArmModel& model, ArmData& data, const VectorXq& q);

// Link angular velocities/accelerations and classical (point) accelerations
// of the anchors and coms for qd [rad/s] and qdd [rad/s^2] (size dof), with
// the world origin accelerating at a_base_W [m/s^2] (pass -gravity for
// Newton-Euler, zero for pure kinematics). Requires forward_kinematics(q).
// Writes data.omega_W, alpha_W, a_anchor_W, a_com_W.
void forward_motion(const ArmModel& model, ArmData& data, const VectorXq& qd, const VectorXq& qdd,
                    const Vector3d& a_base_W);

}  // namespace telesar
