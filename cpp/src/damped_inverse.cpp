#include "telesar/damped_inverse.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "telesar/assert.hpp"

namespace telesar {
namespace {

// Cholesky factor L (lower) of a symmetric 6 x 6 A and the inverse of its
// diagonal; false unless A is positive definite. Unrolled: a chain of 6 sqrt.
bool cholesky(const Matrix6d& A, Matrix6d& L, Vector6d& inv_diag) {
#pragma GCC unroll 6
  for (int j = 0; j < 6; ++j) {
    double d = A(j, j);
#pragma GCC unroll 6
    for (int k = 0; k < j; ++k) d -= L(j, k) * L(j, k);
    if (!(d > 0.0)) return false;  // also false for NaN
    L(j, j) = std::sqrt(d);
    inv_diag[j] = 1.0 / L(j, j);
#pragma GCC unroll 6
    for (int i = j + 1; i < 6; ++i) {
      double v = A(i, j);
#pragma GCC unroll 6
      for (int k = 0; k < j; ++k) v -= L(i, k) * L(j, k);
      L(i, j) = v * inv_diag[j];
    }
  }
  return true;
}

// L^-1 of a lower-triangular L given 1 / diag(L) (lower-triangular too).
Matrix6d lower_inverse(const Matrix6d& L, const Vector6d& inv_diag) {
  Matrix6d X = Matrix6d::Zero();
#pragma GCC unroll 6
  for (int j = 0; j < 6; ++j) {
    X(j, j) = inv_diag[j];
#pragma GCC unroll 6
    for (int i = j + 1; i < 6; ++i) {
      double v = 0.0;
#pragma GCC unroll 6
      for (int k = j; k < i; ++k) v -= L(i, k) * X(k, j);
      X(i, j) = v * inv_diag[i];
    }
  }
  return X;
}

// (L L^T)^-1 x from L^-1.
Vector6d apply_inverse(const Matrix6d& L_inv, const Vector6d& x) { return L_inv.transpose() * (L_inv * x); }

// One step of inverse iteration on L L^T: v <- (L L^T)^-1 v, normalised. False (v kept) if not finite.
bool inverse_iteration(const Matrix6d& L_inv, Vector6d& v) {
  const Vector6d w = apply_inverse(L_inv, v);
  const double norm = w.norm();
  if (!(std::isfinite(norm) && norm > 0.0)) return false;
  v = w / norm;
  return true;
}

}  // namespace

DampedInverse::DampedInverse(double threshold, double max_damping)
    : threshold_(threshold), max_damping_(max_damping), eig_(6), x_(VectorXq::Zero(6)) {
  if (!(std::isfinite(threshold) && threshold > 0.0))
    throw std::invalid_argument("singularity threshold must be finite and > 0");
  if (!(std::isfinite(max_damping) && max_damping > 0.0))
    throw std::invalid_argument("max damping must be finite and > 0");
  v_min_ = Vector6d::Constant(1.0 / std::sqrt(6.0));
}

const VectorXq& DampedInverse::solve(const Matrix6Xq& J, const Vector6d& b) {
  TELESAR_ASSERT(J.cols() >= 6,
                 "J must have 6 to " + std::to_string(kMaxDof) + " columns, got " + std::to_string(J.cols()));
  // J J^T from its first six columns as a fixed-size product, plus the others' outer products
  // (Eigen would take its GEMM path for a run-time depth).
  const Matrix6d J6 = J.leftCols<6>();
  JJt_.noalias() = J6 * J6.transpose();
  for (Eigen::Index i = 6; i < J.cols(); ++i) {
    const Vector6d c = J.col(i);
    JJt_.noalias() += c * c.transpose();
  }
  // Certify sigma_min >= threshold. With J J^T = L L^T, sigma_min^-2 = |L^-1|_2^2 <= |L^-1|_F^2,
  // so |L^-1|_F < 1 / threshold suffices; else (near the threshold) J J^T - threshold^2 I
  // must be positive definite, which is also necessary.
  const double t2 = threshold_ * threshold_;
  if (!cholesky(JJt_, L_, L_inv_diag_)) return solve_damped(J, b);
  L_inv_ = lower_inverse(L_, L_inv_diag_);
  if (L_inv_.squaredNorm() * t2 >= 1.0) {
    Matrix6d L_shifted;
    Vector6d inv_diag_shifted;
    if (!cholesky(JJt_ - t2 * Matrix6d::Identity(), L_shifted, inv_diag_shifted)) return solve_damped(J, b);
  }
  lambda_ = 0.0;
  solve_with_factor(J, b);
  // The Rayleigh quotient of the new estimate bounds lambda_min from above.
  sigma_min_ = std::sqrt(std::max(v_min_.dot(JJt_ * v_min_), t2));
  return x_;
}

const VectorXq& DampedInverse::solve_with_factor(const Matrix6Xq& J, const Vector6d& b) {
  x_.noalias() = J.transpose().lazyProduct(apply_inverse(L_inv_, b));
  // One step of inverse iteration carries the eigenvector estimate to this J.
  Vector6d v = v_min_;
  if (inverse_iteration(L_inv_, v)) set_eigenvector_estimate(v);
  return x_;
}

void DampedInverse::set_eigenvector_estimate(const Vector6d& v) {
  // Entries that converge to 0 would become subnormal (and 100x slower) tick after tick: flush them.
  for (int k = 0; k < 6; ++k) v_min_[k] = std::abs(v[k]) < 1e-150 ? 0.0 : v[k];
}

double DampedInverse::smallest_eigenvalue() {
  // A bracket [lo, hi] of lambda_min(J J^T), narrowed to a relative width of 1e-12:
  // - lo rises by Newton's method on det(J J^T - mu I), which from below the smallest root
  //   approaches it monotonically (every root is real): mu + 1 / trace((J J^T - mu I)^-1);
  //   each lo is confirmed by a Cholesky factorisation of J J^T - lo I (it exists iff lo < lambda_min);
  // - hi falls with the Rayleigh quotients of inverse iteration on J J^T - lo I;
  // - a Cholesky factorisation just below hi usually closes the bracket in two or three steps,
  //   also where two eigenvalues are close (Newton alone slows down there).
  const double t2 = threshold_ * threshold_;
  const Matrix6d I = Matrix6d::Identity();
  Matrix6d L, L_inv;
  Vector6d inv_diag;
  double lo = -t2;
  double hi = v_min_.dot(JJt_ * v_min_);
  Vector6d v = v_min_;
  for (int iteration = 0; iteration < kBracketSteps; ++iteration) {
    if (!cholesky(JJt_ - lo * I, L, inv_diag)) break;  // J not finite
    L_inv = lower_inverse(L, inv_diag);
    if (!inverse_iteration(L_inv, v)) break;
    hi = std::min(hi, v.dot(JJt_ * v));
    const double tolerance = 1e-12 * (std::abs(hi) + t2);
    const double newton = lo + 1.0 / L_inv.squaredNorm();
    Matrix6d L_try;
    Vector6d inv_diag_try;
    if (hi - newton <= tolerance ||
        (hi - tolerance > newton && cholesky(JJt_ - (hi - tolerance) * I, L_try, inv_diag_try))) {
      set_eigenvector_estimate(v);
      return hi;
    }
    lo = newton;
  }
  // Not narrowed (or J not finite): the eigenvalues of J J^T.
  eig_.compute(JJt_, Eigen::EigenvaluesOnly);
  return eig_.eigenvalues().minCoeff();
}

const VectorXq& DampedInverse::solve_damped(const Matrix6Xq& J, const Vector6d& b) {
  sigma_min_ = std::sqrt(std::max(smallest_eigenvalue(), 0.0));
  const double ratio = sigma_min_ / threshold_;
  const double lambda2 = ratio < 1.0 ? (1.0 - ratio * ratio) * max_damping_ * max_damping_ : 0.0;
  lambda_ = std::sqrt(lambda2);
  // x = J^T (J J^T + lambda^2 I)^-1 b; the eigenvector estimate follows by inverse iteration.
  if (cholesky(JJt_ + lambda2 * Matrix6d::Identity(), L_, L_inv_diag_)) {
    L_inv_ = lower_inverse(L_, L_inv_diag_);
    return solve_with_factor(J, b);
  }
  // Not positive definite to rounding (or not finite): solve in the eigenbasis.
  eig_.compute(JJt_);
  const Matrix6d& V = eig_.eigenvectors();
  Vector6d y = V.transpose() * b;
  for (int k = 0; k < 6; ++k) y[k] /= std::max(eig_.eigenvalues()[k] + lambda2, 1e-300);
  x_.noalias() = J.transpose().lazyProduct(V * y);
  return x_;
}

}  // namespace telesar
