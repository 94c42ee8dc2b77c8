#include "telesar/model.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "telesar/checks.hpp"
#include "telesar/so3.hpp"

namespace telesar {
namespace {

// Throws std::invalid_argument with "<where>: <what>".
[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw std::invalid_argument(where + ": " + what);
}

// Validates one link and normalises its axis; names the link in errors.
void check_link(Link& link, int i) {
  const std::string where = "link " + std::to_string(i) + " ('" + link.joint_name + "')";
  if (!is_rotation(link.X_PB.R)) fail(where, "X_PB.R is not a rotation matrix");
  if (!link.X_PB.p.allFinite()) fail(where, "X_PB.p is not finite");
  const double axis_norm = link.axis_B.norm();
  if (!std::isfinite(axis_norm) || axis_norm < 1e-12) fail(where, "joint axis must be a finite non-zero vector");
  link.axis_B /= axis_norm;
  if (!link.anchor_B.allFinite()) fail(where, "joint anchor is not finite");
  if (!std::isfinite(link.q_ref)) fail(where, "q_ref is not finite");
  if (!std::isfinite(link.mass) || link.mass < 0.0) fail(where, "mass must be finite and >= 0");
  if (!link.com_B.allFinite()) fail(where, "centre of mass is not finite");
  if (!link.I_com_B.allFinite()) fail(where, "inertia is not finite");
  if (!is_symmetric(link.I_com_B)) fail(where, "inertia is not symmetric");
  link.I_com_B = 0.5 * (link.I_com_B + link.I_com_B.transpose()).eval();
  if (!is_psd(link.I_com_B)) fail(where, "inertia is not positive semi-definite");
  if (!std::isfinite(link.armature) || link.armature < 0.0) fail(where, "armature must be finite and >= 0");
  if (!std::isfinite(link.damping) || link.damping < 0.0) fail(where, "damping must be finite and >= 0");
  if (!std::isfinite(link.friction_loss) || link.friction_loss < 0.0)
    fail(where, "friction_loss must be finite and >= 0");
  if (std::isnan(link.q_min) || std::isnan(link.q_max) || !(link.q_min <= link.q_max))
    fail(where, "joint limits must satisfy q_min <= q_max");
  if (std::isnan(link.tau_max) || !(link.tau_max > 0.0)) fail(where, "tau_max must be > 0");
}

}  // namespace

ArmModel::ArmModel(std::vector<Link> links, int tool_link, const Pose& X_BT, const Vector3d& gravity_W)
    : links_(std::move(links)), tool_link_(tool_link), X_BT_(X_BT), gravity_W_(gravity_W) {
  if (links_.empty() || links_.size() > static_cast<size_t>(kMaxDof))
    fail("ArmModel",
         "number of joints must be in [1, " + std::to_string(kMaxDof) + "], got " + std::to_string(links_.size()));
  for (size_t i = 0; i < links_.size(); ++i) {
    check_link(links_[i], static_cast<int>(i));
    rotates_.push_back(links_[i].X_PB.R != Matrix3d::Identity());
    at_origin_.push_back(links_[i].anchor_B == Vector3d::Zero());
    int unit = -1;
    for (int k = 0; k < 3; ++k)
      if (links_[i].axis_B == Vector3d::Unit(k) || links_[i].axis_B == -Vector3d::Unit(k)) unit = k;
    unit_axis_.push_back(unit);
  }
  if (tool_link_ < 0 || tool_link_ >= dof())
    fail("ArmModel", "tool_link must be in [0, " + std::to_string(dof() - 1) + "]");
  if (!is_rotation(X_BT_.R) || !X_BT_.p.allFinite()) fail("ArmModel", "X_BT is not a finite rigid transform");
  if (!gravity_W_.allFinite()) fail("ArmModel", "gravity is not finite");
}

ArmData::ArmData(const ArmModel& model)
    : tau(VectorXq::Zero(model.dof())),
      J_WT(Matrix6Xq::Zero(6, model.dof())),
      M(MatrixXq::Zero(model.dof(), model.dof())) {
  for (int i = 0; i < kMaxDof; ++i) {
    axis_W[i].setZero();
    anchor_W[i].setZero();
    com_W[i].setZero();
    omega_W[i].setZero();
    alpha_W[i].setZero();
    a_anchor_W[i].setZero();
    a_com_W[i].setZero();
    f_W[i].setZero();
    n_W[i].setZero();
    Ic_W[i].setZero();
  }
}

}  // namespace telesar
