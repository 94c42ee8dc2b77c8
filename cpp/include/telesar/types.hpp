// Fixed-capacity Eigen types shared by the telesar core.
//
// Joint-space quantities have a run-time size (the arm's dof) but a
// compile-time capacity kMaxDof, so they live inline and never touch the
// heap: every algorithm of the core is allocation-free by construction.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace telesar {

// Largest number of joints an ArmModel may have.
inline constexpr int kMaxDof = 16;

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// Joint-space vector, size dof (q [rad], qd [rad/s], tau [N m], ...).
using VectorXq = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxDof, 1>;
// Joint-space square matrix, dof x dof (mass matrix [kg m^2]).
using MatrixXq = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxDof, kMaxDof>;
// Geometric Jacobian, 6 x dof, rows [linear; angular].
using Matrix6Xq = Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::ColMajor, 6, kMaxDof>;

// Rigid transform X_AB: pose of frame B in frame A (x_A = R * x_B + p).
struct Pose {
  Matrix3d R = Matrix3d::Identity();
  Vector3d p = Vector3d::Zero();

  Pose operator*(const Pose& other) const { return {R * other.R, p + R * other.p}; }
};

}  // namespace telesar
