// Damped least-squares solve of J x = b for a 6 x n Jacobian (n >= 6).
// Argument sizes and data are checked in debug builds (telesar/assert.hpp).
#pragma once

#include <Eigen/Eigenvalues>

#include "telesar/types.hpp"

namespace telesar {

// x = J^T (J J^T + lambda^2 I)^-1 b: the inverse (n = 6) or the minimum-norm
// pseudo-inverse (n > 6) while the smallest singular value sigma_min of J is
// at least `threshold`; below it the damping grows smoothly,
// lambda^2 = (1 - (sigma_min / threshold)^2) * max_damping^2 (Nakamura &
// Hanafusa 1986), so x stays bounded through singularities.
//
// Cost: whether sigma_min >= threshold is decided exactly, without an
// eigendecomposition: the Cholesky factor L of J J^T gives sigma_min >=
// 1 / |L^-1|_F, which settles it unless sigma_min is within a factor sqrt(6)
// of the threshold; there a Cholesky factorisation of J J^T - threshold^2 I
// decides (it succeeds iff sigma_min > threshold). If so, lambda = 0 and x
// comes from L^-1 (hand-written 6 x 6 factorisations), and sigma_min is
// tracked by one step of inverse iteration per solve, warm-started from the
// previous one: an upper bound on the true value that converges to it while J
// changes smoothly. Otherwise (the damped
// region) sigma_min comes from a bracket of the smallest eigenvalue of J J^T
// narrowed by Cholesky factorisations to a relative 1e-12 (a full
// eigendecomposition where it does not narrow), lambda from it, and x from
// the Cholesky factor of J J^T + lambda^2 I.
class DampedInverse {
 public:
  DampedInverse(double threshold, double max_damping);

  // Solves for x (size n); J is 6 x n with n in [6, kMaxDof]. Returns x.
  const VectorXq& solve(const Matrix6Xq& J, const Vector6d& b);

  double threshold() const { return threshold_; }
  double max_damping() const { return max_damping_; }
  // Smallest singular value of the last J: exact when damped (< threshold),
  // else the inverse-iteration estimate (>= the true value, see above).
  double sigma_min() const { return sigma_min_; }
  double lambda() const { return lambda_; }  // damping of the last solve (exact)

 private:
  const VectorXq& solve_damped(const Matrix6Xq& J, const Vector6d& b);
  // x = J^T (L L^T)^-1 b with L_inv_ = L^-1 of the matrix being inverted; advances v_min_.
  const VectorXq& solve_with_factor(const Matrix6Xq& J, const Vector6d& b);
  void set_eigenvector_estimate(const Vector6d& v);
  double smallest_eigenvalue();  // of J J^T, to a relative 1e-12 (see the .cpp)
  static constexpr int kBracketSteps = 12;

  double threshold_;
  double max_damping_;
  double sigma_min_ = 0.0;
  double lambda_ = 0.0;
  Matrix6d JJt_;
  Matrix6d L_, L_inv_;    // Cholesky factor of J J^T and its inverse
  Vector6d L_inv_diag_;   // 1 / diag(L_)
  Eigen::SelfAdjointEigenSolver<Matrix6d> eig_;
  Vector6d v_min_;  // unit estimate of J J^T's eigenvector of the smallest eigenvalue
  VectorXq x_;
};

}  // namespace telesar
