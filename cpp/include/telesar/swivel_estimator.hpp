// The operator's swivel angle from an accelerometer on the upper arm and the hand pose.
//
// The hand pose gives the wrist centre W; with the shoulder S and the segment
// lengths the elbow lies on a circle E(psi). For each psi the upper arm's
// orientation is fixed (z towards S - E, y against the normal of the plane
// S, E, W), so -g has a predicted direction in the sensor frame; the raw
// estimate is the psi whose prediction matches the measured specific force's
// direction (three Gauss-Newton steps, central-difference slope).
// Where gravity cannot see psi the update is weighted down to a hold: a small
// sensitivity |d g_S / d psi| (shoulder-wrist axis near vertical), an elbow
// straight (undefined prediction), |f_S| far from g (the arm accelerating).
// The output is a first-order low-pass of the raw estimate; never NaN.
#pragma once

#include "telesar/swivel.hpp"

namespace telesar {

struct SwivelEstimatorSettings {
  double min_sensitivity = 0.15;   // [1/rad] below: hold
  double full_sensitivity = 0.35;  // [1/rad] above: full update
  double accel_tolerance = 1.5;    // [m/s^2] | |f_S| - g | at which the weight reaches 0
  double filter_hz = 8.0;          // [Hz] output low-pass
  double psi0 = 0.0;               // [rad] initial estimate
};

struct SwivelEstimate {
  double psi = 0.0;     // [rad] filtered estimate
  double weight = 0.0;  // [0, 1] how much this update moved the raw estimate (0: held)
  bool observable = false;
};

class SwivelEstimator {
 public:
  static constexpr double kGravity = 9.81;  // [m/s^2]

  // The operator's geometry is copied; settings validated (std::invalid_argument).
  SwivelEstimator(const SwivelGeometry& geometry, const SwivelEstimatorSettings& settings = {});

  // Unit direction of -g in the upper-arm frame at swivel psi [rad]; false where undefined.
  bool predicted(const Pose& X_hand, double psi, Vector3d& out) const;

  // One update from the hand pose (operator frame), the reading f_S [m/s^2] (sensor
  // frame) and the time since the last update dt [s]. Non-finite inputs hold.
  const SwivelEstimate& update(const Pose& X_hand, const Vector3d& f_S, double dt);

  const SwivelEstimate& last() const { return out_; }
  const SwivelEstimatorSettings& settings() const { return settings_; }
  const SwivelGeometry& geometry() const { return geometry_; }
  double raw() const { return raw_; }  // [rad] the unfiltered estimate

 private:
  SwivelGeometry geometry_;
  SwivelEstimatorSettings settings_;
  double psi_, raw_;
  SwivelEstimate out_;
};

}  // namespace telesar
