#include "telesar/damped_inverse.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace telesar {

DampedInverse::DampedInverse(double threshold, double max_damping)
    : threshold_(threshold), max_damping_(max_damping), eig_(6), x_(VectorXq::Zero(6)) {
  if (!(std::isfinite(threshold) && threshold > 0.0))
    throw std::invalid_argument("singularity threshold must be finite and > 0");
  if (!(std::isfinite(max_damping) && max_damping > 0.0))
    throw std::invalid_argument("max damping must be finite and > 0");
}

const VectorXq& DampedInverse::solve(const Matrix6Xq& J, const Vector6d& b) {
  // Singular values of J from the eigenvalues of J J^T (6 x 6, fixed size).
  const Matrix6d JJt = J * J.transpose();
  eig_.compute(JJt);
  const Vector6d& s2 = eig_.eigenvalues();
  sigma_min_ = std::sqrt(std::max(s2.minCoeff(), 0.0));
  const double ratio = sigma_min_ / threshold_;
  const double lambda2 = ratio < 1.0 ? (1.0 - ratio * ratio) * max_damping_ * max_damping_ : 0.0;
  lambda_ = std::sqrt(lambda2);
  // y = (J J^T + lambda^2 I)^-1 b in the eigenbasis, then x = J^T y.
  const Matrix6d& V = eig_.eigenvectors();
  Vector6d y = V.transpose() * b;
  for (int k = 0; k < 6; ++k) y[k] /= std::max(s2[k] + lambda2, 1e-300);
  x_ = J.transpose() * (V * y);
  return x_;
}

}  // namespace telesar
