// Joint-space mass matrix by the composite-rigid-body algorithm.
// Argument sizes and data are checked in debug builds (telesar/assert.hpp).
#pragma once

#include "telesar/model.hpp"

namespace telesar {

// M(q) + diag(armature) [kg m^2], dof x dof, symmetric positive definite for
// a physical arm; equal to MuJoCo's mj_fullM. Runs forward_kinematics(q).
// Writes data.M and data.Ic_W.
void crba(const ArmModel& model, ArmData& data, const VectorXq& q);

// The same when forward_kinematics(q) has already run on data.
void crba_from_kinematics(const ArmModel& model, ArmData& data);

}  // namespace telesar
