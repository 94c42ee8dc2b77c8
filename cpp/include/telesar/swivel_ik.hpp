// Inverse kinematics that puts the hand at a pose and the elbow at a swivel angle.
//
// Damped Newton on the 7-vector [position error [m]; rotation vector of
// R_target R^T [rad]; swivel error wrapped to (-pi, pi] [rad]], from q0:
//   q += (A^T A + 1e-10 I)^-1 A^T e,  A = [J_hand; d psi / dq],
// at most `iterations` steps (bounded work: one step is three forward
// kinematics, two Jacobians and a dof x dof LU).
#pragma once

#include "telesar/swivel.hpp"

namespace telesar {

struct SwivelIkOptions {
  double tolerance = 1e-10;  // on max |e|
  int iterations = 30;       // Newton steps at most
};

// q: the solution (or the last iterate); returns true if max |e| < tolerance.
bool solve_swivel_ik(const SwivelGeometry& g, SwivelData& d, const Pose& X_target, double psi, const VectorXq& q0,
                     VectorXq& q, const SwivelIkOptions& options = {});

}  // namespace telesar
