#include "telesar/swivel_ik.hpp"

#include <Eigen/LU>
#include <cmath>

#include "telesar/jacobian.hpp"
#include "telesar/kinematics.hpp"
#include "telesar/so3.hpp"

namespace telesar {

bool solve_swivel_ik(const SwivelGeometry& g, SwivelData& d, const Pose& X_target, double psi, const VectorXq& q0,
                     VectorXq& q, const SwivelIkOptions& options) {
  using Matrix7Xq = Eigen::Matrix<double, 7, Eigen::Dynamic, Eigen::ColMajor, 7, kMaxDof>;
  using Vector7d = Eigen::Matrix<double, 7, 1>;
  const int n = g.dof();
  q = q0;
  Matrix7Xq A(7, n);
  MatrixXq normal(n, n);
  Vector7d error;
  for (int it = 0; it < options.iterations; ++it) {
    // The error at q: hand pose, then swivel (its gradient fills A's last row).
    forward_kinematics(g.hand(), d.hand, q);
    const Pose& T = d.hand.X_WT;
    error.head<3>() = X_target.p - T.p;
    error.segment<3>(3) = rotation_vector(X_target.R * T.R.transpose());
    swivel_gradient(g, d, q);
    const double mismatch = psi - swivel_angle(g.shoulder(), d.E, d.W);
    error[6] = std::atan2(std::sin(mismatch), std::cos(mismatch));
    if (error.cwiseAbs().maxCoeff() < options.tolerance) return true;
    // Damped Newton step.
    tool_jacobian(g.hand(), d.hand);
    A.topRows<6>() = d.hand.J_WT;
    A.row(6) = d.gradient.transpose();
    normal.noalias() = A.transpose() * A;
    normal.diagonal().array() += 1e-10;
    const VectorXq rhs = A.transpose() * error;
    q += Eigen::PartialPivLU<MatrixXq>(normal).solve(rhs);
  }
  return false;
}

}  // namespace telesar
