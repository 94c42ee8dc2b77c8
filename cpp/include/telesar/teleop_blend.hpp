// The engagement blend of teleoperation: the target moves from the slave's own
// pose to the master's along a minimum-jerk profile, so the torque does not jump.
#pragma once

#include <algorithm>
#include <cmath>

#include "telesar/so3.hpp"

namespace telesar {

// 10 s^3 - 15 s^4 + 6 s^5 for s clipped to [0, 1].
inline double minimum_jerk(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10 - 15 * s + 6 * s * s);
}

// The pose s of the way from X_a to X_b: position linear, rotation along the
// geodesic (Rodrigues on s times the rotation vector of R_b R_a^T).
inline Pose slerp_blend(const Pose& X_a, const Pose& X_b, double s) {
  Pose X;
  X.p = (1 - s) * X_a.p + s * X_b.p;
  const Vector3d w = s * rotation_vector(X_b.R * X_a.R.transpose());
  const double angle = w.norm();
  Matrix3d R = Matrix3d::Identity();
  if (angle > 0) {
    const Vector3d k = w / angle;
    Matrix3d K;
    K << 0, -k[2], k[1], k[2], 0, -k[0], -k[1], k[0], 0;
    R += std::sin(angle) * K + (1 - std::cos(angle)) * K * K;
  }
  X.R = R * X_a.R;
  return X;
}

}  // namespace telesar
