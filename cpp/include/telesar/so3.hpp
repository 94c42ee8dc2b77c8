// Rotation vectors: the orientation error of the impedance law lives on SO(3).
#pragma once

#include <cmath>

#include "telesar/types.hpp"

namespace telesar {

// Rotation vector (axis * angle [rad], angle in [0, pi]) of a rotation matrix:
// the log map of SO(3). Exact near 0 and pi.
// True if R is a finite rotation matrix to 1e-9.
inline bool is_rotation(const Matrix3d& R) {
  return R.allFinite() && (R.transpose() * R - Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-9 &&
         std::abs(R.determinant() - 1.0) < 1e-9;
}

inline Vector3d rotation_vector(const Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

}  // namespace telesar
