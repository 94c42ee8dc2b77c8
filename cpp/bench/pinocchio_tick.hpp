// The benchmark's reference: the same control tick composed from Pinocchio's
// C++ API, as a user of Pinocchio would write it (only with TELESAR_WITH_PINOCCHIO).
//
// The telesar ArmModel becomes a Pinocchio model: joint i's frame sits at its
// anchor with the body's orientation at q_ref, so its placement in the parent
// joint frame is T(-anchor_{i-1}) X_PB T(anchor_i) and q_pin = q - q_ref.
#pragma once

#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#if __has_include(<pinocchio/multibody/model.hpp>)  // Pinocchio 3
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <pinocchio/spatial/explog.hpp>
#else  // Pinocchio 4
#include <pinocchio/multibody.hpp>
#include <pinocchio/spatial.hpp>
#endif

#include <Eigen/LU>

#include "telesar/impedance.hpp"

namespace telesar_bench {

inline pinocchio::SE3 se3(const telesar::Pose& X) { return pinocchio::SE3(X.R, X.p); }
inline pinocchio::SE3 shift(const telesar::Vector3d& p) { return pinocchio::SE3(telesar::Matrix3d::Identity(), p); }

// The arm as a Pinocchio model with a frame "tool".
inline pinocchio::Model to_pinocchio(const telesar::ArmModel& arm) {
  pinocchio::Model model;
  model.gravity.linear(arm.gravity_W());
  pinocchio::JointIndex parent = 0;
  telesar::Vector3d parent_anchor = telesar::Vector3d::Zero();
  for (int i = 0; i < arm.dof(); ++i) {
    const telesar::Link& l = arm.link(i);
    const pinocchio::SE3 placement = shift(-parent_anchor) * se3(l.X_PB) * shift(l.anchor_B);
    // The specialised joint where the axis is a positive unit axis, else the general one.
    pinocchio::JointModel joint = pinocchio::JointModelRevoluteUnaligned(l.axis_B);
    if (l.axis_B.isApprox(telesar::Vector3d::UnitX())) joint = pinocchio::JointModelRX();
    if (l.axis_B.isApprox(telesar::Vector3d::UnitY())) joint = pinocchio::JointModelRY();
    if (l.axis_B.isApprox(telesar::Vector3d::UnitZ())) joint = pinocchio::JointModelRZ();
    parent = model.addJoint(parent, joint, placement, l.joint_name);
    model.appendBodyToJoint(parent, pinocchio::Inertia(l.mass, l.com_B - l.anchor_B, l.I_com_B));
    model.armature[static_cast<Eigen::Index>(i)] = l.armature;
    if (i == arm.tool_link())
      model.addFrame(pinocchio::Frame("tool", parent, shift(-l.anchor_B) * se3(arm.X_BT()), pinocchio::OP_FRAME));
    parent_anchor = l.anchor_B;
  }
  return model;
}

// The tick of ImpedanceController (kJointPd) from Pinocchio calls and Eigen.
class PinocchioTick {
 public:
  PinocchioTick(const telesar::ArmModel& arm, int pd_joint)
      : arm_(arm),
        model_(to_pinocchio(arm)),
        data_(model_),
        pd_joint_(pd_joint),
        tool_(model_.getFrameId("tool")),
        tool_joint_(model_.frames[tool_].parentJoint),
        fext_(model_.joints.size(), pinocchio::Force::Zero()),
        q_(arm.dof()),
        qdd_(arm.dof()),
        zero_(Eigen::VectorXd::Zero(arm.dof())),
        J_(6, arm.dof()),
        J6_(6, 6) {
    for (int i = 0; i < arm.dof(); ++i) q_ref_.push_back(arm.link(i).q_ref);
    J_.setZero();
  }

  // tau [N m] before the torque limits, for the controller's gains and PD.
  const Eigen::VectorXd& tau(const telesar::VectorXq& q, const telesar::VectorXq& qd, const telesar::Vector6d& F_ext_WT,
                             const telesar::ImpedanceTarget& target, const telesar::ImpedanceController& gains) {
    using telesar::Vector3d;
    const int n = arm_.dof();
    for (int i = 0; i < n; ++i) q_[i] = q[i] - q_ref_[static_cast<size_t>(i)];
    // Kinematics with qdd = 0: the frame's classical acceleration is Jdot qd.
    pinocchio::forwardKinematics(model_, data_, q_, qd, zero_);
    pinocchio::computeJointJacobians(model_, data_);
    pinocchio::updateFramePlacement(model_, data_, tool_);
    pinocchio::getFrameJacobian(model_, data_, tool_, pinocchio::LOCAL_WORLD_ALIGNED, J_);
    const pinocchio::Motion a =
        pinocchio::getFrameClassicalAcceleration(model_, data_, tool_, pinocchio::LOCAL_WORLD_ALIGNED);
    const pinocchio::SE3& X = data_.oMf[tool_];
    // The impedance law (eq. 2) for xdd*.
    const telesar::ImpedanceGains& g = gains.gains();
    const telesar::Vector6d V = J_ * qd - target.V_WT0;
    const Vector3d e_p = X.translation() - target.X_WT0.p;
    const Vector3d e_r = pinocchio::log3(X.rotation() * target.X_WT0.R.transpose());
    telesar::Vector6d b;
    b.head<3>() =
        target.A_WT0.head<3>() + g.Md.inverse() * (F_ext_WT.head<3>() - g.Bd * V.head<3>() - g.Kd * e_p) - a.linear();
    b.tail<3>() = target.A_WT0.tail<3>() +
                  g.Md_rot.inverse() * (F_ext_WT.tail<3>() - g.Bd_rot * V.tail<3>() - g.Kd_rot * e_r) - a.angular();
    // The PD joint leaves J; solve the 6 x 6 system for the others.
    const int j = pd_joint_;
    const double qdd_j = gains.kp() * (target.q_joint0 - q[j]) + gains.kd() * (target.qd_joint0 - qd[j]);
    b -= J_.col(j) * qdd_j;
    for (int i = 0, c = 0; i < n; ++i)
      if (i != j) J6_.col(c++) = J_.col(i);
    lu_.compute(J6_);
    const telesar::Vector6d x = lu_.solve(b);
    for (int i = 0, c = 0; i < n; ++i) qdd_[i] = (i == j) ? qdd_j : x[c++];
    // Newton-Euler with the wrench, moved to the tool joint's frame.
    const Vector3d f = F_ext_WT.head<3>();
    const pinocchio::Force F_W(f, F_ext_WT.tail<3>() + X.translation().cross(f));
    fext_[tool_joint_] = data_.oMi[tool_joint_].actInv(F_W);
    return pinocchio::rnea(model_, data_, q_, qd, qdd_, fext_);
  }

  // Pinocchio's RNEA alone (no external wrench) [N m].
  const Eigen::VectorXd& rnea(const telesar::VectorXq& q, const telesar::VectorXq& qd, const telesar::VectorXq& qdd) {
    for (int i = 0; i < arm_.dof(); ++i) q_[i] = q[i] - q_ref_[static_cast<size_t>(i)];
    return pinocchio::rnea(model_, data_, q_, qd, qdd);
  }

 private:
  telesar::ArmModel arm_;
  pinocchio::Model model_;
  pinocchio::Data data_;
  int pd_joint_;
  pinocchio::FrameIndex tool_;
  pinocchio::JointIndex tool_joint_;
  PINOCCHIO_ALIGNED_STD_VECTOR(pinocchio::Force) fext_;
  std::vector<double> q_ref_;
  Eigen::VectorXd q_, qdd_, zero_;
  pinocchio::Data::Matrix6x J_;
  Eigen::Matrix<double, 6, 6> J6_;
  Eigen::PartialPivLU<Eigen::Matrix<double, 6, 6>> lu_;
};

}  // namespace telesar_bench
