// Geometric Jacobian of the tool and its time derivative times qd.
// Argument sizes and data are checked in debug builds (telesar/assert.hpp).
#pragma once

#include "telesar/model.hpp"

namespace telesar {

// J_WT (6 x dof): maps qd [rad/s] to [tool-point velocity [m/s]; angular
// velocity [rad/s]] in W. Columns of joints beyond the tool link are zero.
// Requires forward_kinematics(q). Writes data.J_WT.
void tool_jacobian(const ArmModel& model, ArmData& data);

// (dJ_WT/dt) qd (6,): the tool's [point acceleration [m/s^2]; angular
// acceleration [rad/s^2]] at qdd = 0, so that the classical acceleration is
// J_WT qdd + Jdot_qd. Requires forward_kinematics(q) and tool_jacobian (one
// O(dof) pass, no link accelerations). Writes data.Jdot_qd_WT only.
void tool_jacobian_dot_qdot(const ArmModel& model, ArmData& data, const VectorXq& qd);

}  // namespace telesar
