// A simulated human hand that pushes the tool, holds it and lets go (the paper's Fig. 4).
#pragma once

#include "telesar/types.hpp"

namespace telesar::sim {

// Pushes along `axis` until the tool is `distance` from `p_rest` (its rest
// position), holds for `hold`, then lets go. The hand is a stiff spring-damper whose end moves at `speed`
// while the tool is short of `distance`; it only pushes, only along the axis.
class PushingHand {
 public:
  static constexpr double kStiffness = 2000.0;  // [N/m] of the human hand
  static constexpr double kDamping = 40.0;      // [N s/m]
  enum class Phase { kPushing, kHolding, kReleased };

  // axis (3,) in W (normalised here), p_rest (3,) [m] in W; throws std::invalid_argument on bad values.
  PushingHand(const Vector3d& axis, const Vector3d& p_rest, double distance = 0.03, double speed = 0.05,
              double hold = 1.0);

  // Force [N] on the tool at time t [s], tool position p [m] and velocity v [m/s] (W).
  Vector3d force(double t, const Vector3d& p, const Vector3d& v);

  const Vector3d& axis() const { return axis_; }
  const Vector3d& p_rest() const { return p_rest_; }
  double distance() const { return distance_; }
  double speed() const { return speed_; }
  double hold() const { return hold_; }
  Phase phase() const { return phase_; }
  bool released() const { return phase_ == Phase::kReleased; }
  double release_time() const { return release_time_; }  // [s]; NaN before the release

 private:
  Vector3d axis_, p_rest_;
  double distance_, speed_, hold_;
  Phase phase_ = Phase::kPushing;
  bool started_ = false;
  double end_ = 0.0, t_prev_ = 0.0, t_reached_ = 0.0;
  double release_time_;
};

}  // namespace telesar::sim
