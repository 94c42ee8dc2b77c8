// From the operator's estimated swivel angle to the slave's shoulder-yaw target.
//
// PaperMapping   the paper's: one-to-one, q_yaw* = q_yaw_ref + sign (psi - psi_ref),
//                the sign chosen so that the slave's elbow swings the operator's way
//                (the self-motion at q_ref: the null space of the hand's Jacobian);
// SwivelMapping  the slave's own swivel made equal to the operator's: the yaw of
//                solve_swivel_ik for (hand target, psi), warm-started from the last
//                solution; if that solution leaves the joint limits (less a margin)
//                psi is bisected between the slave's current swivel and the wish.
//                Bounded work: at most (1 + bisections) x ik.iterations Newton steps.
#pragma once

#include "telesar/swivel_ik.hpp"

namespace telesar {

// The interface the teleoperation tick calls at the sensor's rate.
class YawMapping {
 public:
  virtual ~YawMapping() = default;
  // Shoulder-yaw target [rad] for the operator's swivel psi [rad], the hand target
  // X_target and the slave's measured joints q (dof,) [rad].
  virtual double yaw(double psi, const Pose& X_target, const VectorXq& q) = 0;
};

class PaperMapping : public YawMapping {
 public:
  // joint: the shoulder-yaw index; q_ref (dof,) [rad] the reference posture.
  PaperMapping(const SwivelGeometry& geometry, int joint, const VectorXq& q_ref, double psi_ref = 0.0);
  double yaw(double psi, const Pose& X_target, const VectorXq& q) override;
  double sign() const { return sign_; }
  double q_ref() const { return q_ref_; }    // [rad]
  double psi_ref() const { return psi_ref_; }  // [rad]

 private:
  double sign_ = 1.0, q_ref_ = 0.0, psi_ref_ = 0.0;
};

struct SwivelMappingSettings {
  double limit_margin = 0.05;  // [rad] kept from every joint limit by the chosen solution
  int bisections = 8;          // halvings of psi when the wish is infeasible
  SwivelIkOptions ik;          // per solve
};

class SwivelMapping : public YawMapping {
 public:
  SwivelMapping(const SwivelGeometry& geometry, int joint, const SwivelMappingSettings& settings = {});
  // q: the search's start on the first call (assumed feasible), and the bisection's anchor.
  double yaw(double psi, const Pose& X_target, const VectorXq& q) override;

  bool clamped() const { return clamped_; }      // the last call had to pull psi back
  bool has_solution() const { return has_q_; }   // false until the first call
  const VectorXq& solution() const { return q_; }  // (dof,) [rad] the last call's joints
  const VectorXq& lower() const { return lower_; }  // [rad] limits less the margin
  const VectorXq& upper() const { return upper_; }
  const SwivelGeometry& geometry() const { return geometry_; }
  int joint() const { return joint_; }
  const SwivelMappingSettings& settings() const { return settings_; }

 private:
  bool feasible(const VectorXq& q) const;

  SwivelGeometry geometry_;
  SwivelData data_;
  int joint_;
  SwivelMappingSettings settings_;
  VectorXq lower_, upper_, q_, trial_, good_;
  bool has_q_ = false, clamped_ = false;
};

}  // namespace telesar
