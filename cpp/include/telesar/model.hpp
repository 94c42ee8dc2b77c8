// ArmModel (constants) and ArmData (preallocated workspace) of a serial arm.
//
// The arm is a chain of links 0..dof-1, each moved by one hinge joint. Link
// i's body frame B_i is posed in its parent frame P (B_{i-1}, or the world W
// for link 0) by X_PB at q_i = q_ref_i; the joint then rotates B_i about
// axis_B through anchor_B (both expressed in B_i). A tool frame T is fixed to
// link tool_link. Conventions (world frame W throughout):
//   - 6-vectors are [linear; angular];
//   - a wrench is [force [N]; torque [N m] about the tool origin], exerted BY
//     the environment ON the tool; the external one is F_ext_WT (in W, about
//     T's origin: what Drake would write F_To_W);
//   - quaternions, where used at the boundary, are (w, x, y, z).
// Python's telesar.ArmModel (the binding's _core.ArmModel) is one ArmModel
// together with its own ArmData: its methods run these algorithms on it.
#pragma once

#include <array>
#include <limits>
#include <string>
#include <vector>

#include "telesar/types.hpp"

namespace telesar {

// One link and the hinge joint that moves it.
struct Link {
  std::string joint_name;
  Pose X_PB;                                 // body frame in parent frame at q = q_ref
  Vector3d axis_B = Vector3d::UnitZ();       // joint axis in B (normalised by ArmModel)
  Vector3d anchor_B = Vector3d::Zero();      // [m] joint position in B
  double q_ref = 0.0;                        // [rad] joint angle at which B is at X_PB
  double mass = 0.0;                         // [kg]
  Vector3d com_B = Vector3d::Zero();         // [m] centre of mass in B
  Matrix3d I_com_B = Matrix3d::Zero();       // [kg m^2] inertia about the com, axes of B
  double armature = 0.0;                     // [kg m^2] reflected rotor inertia
  double damping = 0.0;                      // [N m s/rad] viscous friction (not in ID)
  double friction_loss = 0.0;                // [N m] Coulomb friction (not in ID)
  double q_min = -std::numeric_limits<double>::infinity();  // [rad]
  double q_max = std::numeric_limits<double>::infinity();   // [rad]
  double tau_max = std::numeric_limits<double>::infinity(); // [N m] |tau| bound, > 0
};

// Constants of a serial arm; validated on construction (std::invalid_argument).
class ArmModel {
 public:
  ArmModel(std::vector<Link> links, int tool_link, const Pose& X_BT, const Vector3d& gravity_W);

  int dof() const { return static_cast<int>(links_.size()); }
  const std::vector<Link>& links() const { return links_; }
  const Link& link(int i) const { return links_[static_cast<size_t>(i)]; }
  int tool_link() const { return tool_link_; }
  const Pose& X_BT() const { return X_BT_; }            // tool in its link's body frame
  const Vector3d& gravity_W() const { return gravity_W_; }  // [m/s^2]
  // False where link i's X_PB.R is exactly the identity (forward kinematics skips it).
  bool X_PB_rotates(int i) const { return rotates_[static_cast<size_t>(i)]; }
  // k where link i's axis_B is exactly +e_k or -e_k, else -1; whether its anchor_B is exactly 0.
  int unit_axis(int i) const { return unit_axis_[static_cast<size_t>(i)]; }
  bool anchor_at_origin(int i) const { return at_origin_[static_cast<size_t>(i)]; }

 private:
  std::vector<Link> links_;
  std::vector<bool> rotates_, at_origin_;
  std::vector<int> unit_axis_;
  int tool_link_;
  Pose X_BT_;
  Vector3d gravity_W_;
};

// Workspace written by the algorithms; sized once for kMaxDof, never resized.
// Every quantity is expressed in the world frame W.
struct ArmData {
  // Written by forward_kinematics(q).
  std::array<Pose, kMaxDof> X_WB;          // pose of each link's body frame
  std::array<Vector3d, kMaxDof> axis_W;    // unit joint axes
  std::array<Vector3d, kMaxDof> anchor_W;  // [m] joint positions
  std::array<Vector3d, kMaxDof> com_W;     // [m] link centres of mass
  Pose X_WT;                               // tool pose

  // Written by forward_motion(qd, qdd) (after forward_kinematics).
  std::array<Vector3d, kMaxDof> omega_W;     // [rad/s] link angular velocities
  std::array<Vector3d, kMaxDof> alpha_W;     // [rad/s^2] link angular accelerations
  std::array<Vector3d, kMaxDof> a_anchor_W;  // [m/s^2] classical acc. of the anchors
  std::array<Vector3d, kMaxDof> a_com_W;     // [m/s^2] classical acc. of the coms

  // Written by rnea: wrench each link receives from its parent joint.
  std::array<Vector3d, kMaxDof> f_W;  // [N]
  std::array<Vector3d, kMaxDof> n_W;  // [N m] about the link's anchor
  VectorXq tau;                       // [N m] joint torques, size dof

  Matrix6Xq J_WT;  // tool Jacobian, 6 x dof
  Vector6d Jdot_qd_WT = Vector6d::Zero();  // [m/s^2; rad/s^2]
  std::array<Matrix6d, kMaxDof> Ic_W;  // composite spatial inertias about the first anchor, axes of W
  MatrixXq M;                          // [kg m^2] joint-space mass matrix, dof x dof

  explicit ArmData(const ArmModel& model);
};

}  // namespace telesar
