#include "telesar/swivel_mapping.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <stdexcept>

#include "telesar/jacobian.hpp"
#include "telesar/kinematics.hpp"

namespace telesar {
namespace {

void require_joint(const SwivelGeometry& g, int joint) {
  if (joint < 0 || joint >= g.dof()) throw std::invalid_argument("YawMapping: joint index out of range");
}

}  // namespace

PaperMapping::PaperMapping(const SwivelGeometry& geometry, int joint, const VectorXq& q_ref, double psi_ref)
    : psi_ref_(psi_ref) {
  require_joint(geometry, joint);
  if (q_ref.size() != geometry.dof() || !q_ref.allFinite() || !std::isfinite(psi_ref))
    throw std::invalid_argument("PaperMapping: q_ref must be finite (dof,) and psi_ref finite");
  // Self-motion with the hand still: the null space of J at q_ref.
  SwivelData d(geometry);
  forward_kinematics(geometry.hand(), d.hand, q_ref);
  tool_jacobian(geometry.hand(), d.hand);
  const MatrixXq J = d.hand.J_WT;
  Eigen::JacobiSVD<MatrixXq> svd(J, Eigen::ComputeFullV);
  const VectorXq null = svd.matrixV().col(geometry.dof() - 1);
  const double along = swivel_gradient(geometry, d, q_ref).dot(null) / null[joint];
  sign_ = along > 0 ? 1.0 : (along < 0 ? -1.0 : 0.0);
  q_ref_ = q_ref[joint];
}

double PaperMapping::yaw(double psi, const Pose&, const VectorXq&) { return q_ref_ + sign_ * (psi - psi_ref_); }

SwivelMapping::SwivelMapping(const SwivelGeometry& geometry, int joint, const SwivelMappingSettings& settings)
    : geometry_(geometry), data_(geometry_), joint_(joint), settings_(settings) {
  require_joint(geometry, joint);
  if (!(settings.limit_margin >= 0) || settings.bisections < 0 || settings.bisections > 64 ||
      settings.ik.iterations < 1 || settings.ik.iterations > 1000 || !(settings.ik.tolerance > 0))
    throw std::invalid_argument(
        "SwivelMapping: limit_margin >= 0, bisections in [0, 64], ik iterations in [1, 1000], tolerance > 0");
  const int n = geometry.dof();
  lower_.resize(n), upper_.resize(n), q_.setZero(n), trial_.setZero(n), good_.setZero(n);
  for (int i = 0; i < n; ++i) {
    lower_[i] = geometry.hand().link(i).q_min + settings.limit_margin;
    upper_[i] = geometry.hand().link(i).q_max - settings.limit_margin;
  }
}

bool SwivelMapping::feasible(const VectorXq& q) const {
  return (q.array() >= lower_.array()).all() && (q.array() <= upper_.array()).all();
}

double SwivelMapping::yaw(double psi, const Pose& X_target, const VectorXq& q) {
  const SwivelGeometry& g = geometry_;
  if (q.size() != g.dof()) throw std::invalid_argument("SwivelMapping: q must have size dof");
  good_ = has_q_ ? q_ : q;  // the start of the search
  bool ok = solve_swivel_ik(g, data_, X_target, psi, good_, trial_, settings_.ik);
  clamped_ = !(ok && feasible(trial_));
  if (clamped_) {
    // Bisect psi between the slave's current swivel and the wish.
    double good_psi = swivel(g, data_, q), bad_psi = psi;
    good_ = q;
    for (int k = 0; k < settings_.bisections; ++k) {
      const double mid = 0.5 * (good_psi + bad_psi);
      ok = solve_swivel_ik(g, data_, X_target, mid, good_, trial_, settings_.ik);
      if (ok && feasible(trial_)) {
        good_psi = mid;
        good_ = trial_;
      } else {
        bad_psi = mid;
      }
    }
    trial_ = good_;
  }
  q_ = trial_;
  has_q_ = true;
  return q_[joint_];
}

}  // namespace telesar
