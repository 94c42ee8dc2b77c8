// Damped least-squares solve of J x = b for a 6 x n Jacobian (n >= 6).
#pragma once

#include <Eigen/Eigenvalues>

#include "telesar/types.hpp"

namespace telesar {

// x = J^T (J J^T + lambda^2 I)^-1 b: the inverse (n = 6) or the minimum-norm
// pseudo-inverse (n > 6) while the smallest singular value sigma_min of J is
// at least `threshold`; below it the damping grows smoothly,
// lambda^2 = (1 - (sigma_min / threshold)^2) * max_damping^2 (Nakamura &
// Hanafusa 1986), so x stays bounded through singularities.
class DampedInverse {
 public:
  DampedInverse(double threshold, double max_damping);

  // Solves for x (size n); J is 6 x n with n in [6, kMaxDof]. Returns x.
  const VectorXq& solve(const Matrix6Xq& J, const Vector6d& b);

  double threshold() const { return threshold_; }
  double max_damping() const { return max_damping_; }
  double sigma_min() const { return sigma_min_; }  // of the last J
  double lambda() const { return lambda_; }        // damping of the last solve

 private:
  double threshold_;
  double max_damping_;
  double sigma_min_ = 0.0;
  double lambda_ = 0.0;
  Eigen::SelfAdjointEigenSolver<Matrix6d> eig_;
  VectorXq x_;
};

}  // namespace telesar
