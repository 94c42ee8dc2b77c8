// Critically damped second-order tracking filter: a smooth copy of a signal
// with its rate and acceleration, for the teleoperation target's feed-forward.
//
//   a = w^2 (target - value) - 2 w rate,  rate += a dt,  value += rate dt
// (semi-implicit Euler, w = 2 pi hz); up to six channels.
#pragma once

#include <cmath>
#include <stdexcept>

#include "telesar/types.hpp"

namespace telesar {

class TrackingFilter {
 public:
  using Vector = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, 6, 1>;

  // value: the start (1 to 6 channels); hz [Hz] > 0 the bandwidth; dt [s] > 0 the period.
  TrackingFilter(const Vector& value, double hz, double dt)
      : value_(value),
        rate_(Vector::Zero(value.size())),
        acceleration_(Vector::Zero(value.size())),
        w_(2 * M_PI * hz),
        dt_(dt) {
    if (value.size() < 1 || !value.allFinite() || !(hz > 0) || !std::isfinite(hz) || !(dt > 0) || !std::isfinite(dt))
      throw std::invalid_argument("TrackingFilter: needs a finite value of 1 to 6 channels, hz > 0 and dt > 0");
  }

  // One period towards target (same size as the value).
  void update(const Vector& target) {
    acceleration_ = w_ * w_ * (target - value_) - 2 * w_ * rate_;
    rate_ = rate_ + acceleration_ * dt_;
    value_ = value_ + rate_ * dt_;
  }

  const Vector& value() const { return value_; }
  const Vector& rate() const { return rate_; }                  // [unit/s]
  const Vector& acceleration() const { return acceleration_; }  // [unit/s^2]
  double w() const { return w_; }                               // [rad/s]
  double dt() const { return dt_; }                             // [s]
  int size() const { return static_cast<int>(value_.size()); }

 private:
  Vector value_, rate_, acceleration_;
  double w_, dt_;
};

}  // namespace telesar
