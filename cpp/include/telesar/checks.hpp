// Validation helpers for model constants and gains.
#pragma once

#include <Eigen/Eigenvalues>

#include "telesar/types.hpp"

namespace telesar {

// True if M is finite and symmetric to a relative 1e-12.
inline bool is_symmetric(const Matrix3d& M) {
  return M.allFinite() && (M - M.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * (1.0 + M.norm());
}

// Eigenvalues of a symmetric 3 x 3 matrix, ascending.
inline Vector3d eigenvalues(const Matrix3d& M) {
  return Eigen::SelfAdjointEigenSolver<Matrix3d>(M, Eigen::EigenvaluesOnly).eigenvalues();
}

// Smallest eigenvalue of a symmetric 3 x 3 matrix.
inline double min_eigenvalue(const Matrix3d& M) { return eigenvalues(M).minCoeff(); }

// True if M is symmetric positive semi-definite (up to roundoff).
inline bool is_psd(const Matrix3d& M) { return is_symmetric(M) && min_eigenvalue(M) >= -1e-12 * (1.0 + M.norm()); }

// True if M is symmetric positive definite.
inline bool is_pd(const Matrix3d& M) { return is_symmetric(M) && min_eigenvalue(M) > 0.0; }

}  // namespace telesar
