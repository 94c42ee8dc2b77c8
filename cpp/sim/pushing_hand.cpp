#include "pushing_hand.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace telesar::sim {

PushingHand::PushingHand(const Vector3d& axis, const Vector3d& p_rest, double distance, double speed, double hold)
    : p_rest_(p_rest),
      distance_(distance),
      speed_(speed),
      hold_(hold),
      release_time_(std::numeric_limits<double>::quiet_NaN()) {
  const double norm = axis.norm();
  if (!axis.allFinite() || !(norm > 0.0)) throw std::invalid_argument("axis must be a finite non-zero (3,) vector");
  if (!p_rest.allFinite()) throw std::invalid_argument("p_rest must be finite");
  if (!(distance > 0.0 && speed > 0.0 && hold >= 0.0) || !std::isfinite(distance + speed + hold))
    throw std::invalid_argument("distance and speed must be > 0, hold >= 0");
  axis_ = axis / norm;
}

Vector3d PushingHand::force(double t, const Vector3d& p, const Vector3d& v) {
  const double s = axis_.dot(p - p_rest_);
  const double s_dot = axis_.dot(v);
  if (!started_) {
    started_ = true;
    end_ = s;
    t_prev_ = t;
  }
  const double dt = t - t_prev_;
  t_prev_ = t;
  // Advance the hand's end while pushing; hold; let go.
  if (phase_ == Phase::kPushing) {
    end_ += speed_ * dt;
    if (s >= distance_) {
      phase_ = Phase::kHolding;
      t_reached_ = t;
    }
  } else if (phase_ == Phase::kHolding && t - t_reached_ >= hold_) {
    phase_ = Phase::kReleased;
    release_time_ = t;
  }
  if (phase_ == Phase::kReleased) return Vector3d::Zero();
  const double push = kStiffness * (end_ - s) - kDamping * s_dot;
  return (push > 0.0 ? push : 0.0) * axis_;
}

}  // namespace telesar::sim
