// The slave side of one teleoperation tick, between the master's sample and the
// impedance controller (what telesar.teleop.session runs each control period):
//   s = minimum_jerk((t - t_engaged) / engage_time), X_WT0 = slerp_blend(X_from, X_M, s),
//   engaged at the first tick, from X_start (and again at the first tick after disengage(),
//   from where the target was: a master that comes late or comes back is blended in, never
//   coupled at full strength at once);
//   a TrackingFilter of X_WT0's position gives the feed-forward V_WT0, A_WT0;
//   at the sensor's period: the master's pose back in the operator's frame,
//   the SwivelEstimator's update from the accelerometer, the YawMapping to the
//   shoulder-yaw wish, blended from the start yaw by s;
//   a TrackingFilter of the yaw wish gives the PD joint's target and rate.
// No allocation in a tick; the mapping's work is bounded (see YawMapping).
#pragma once

#include "telesar/impedance.hpp"
#include "telesar/swivel_estimator.hpp"
#include "telesar/swivel_mapping.hpp"
#include "telesar/teleop_blend.hpp"
#include "telesar/teleop_filter.hpp"

namespace telesar {

struct TeleopSettings {
  double dt = 1e-3;              // [s] control period
  double engage_time = 1.0;      // [s] blend from the slave's pose to the master's
  double feedforward_hz = 15.0;  // [Hz] the target's velocity/acceleration filter
  double yaw_filter_hz = 10.0;   // [Hz] the shoulder-yaw target filter
  double sensor_period = 0.01;   // [s] of the elbow sensor
  Pose X_start;                  // the slave's tool pose at t = 0
  double yaw_start = 0.0;        // [rad] the slave's shoulder yaw at t = 0
  Pose X_operator_master;        // inverse of the master's calibration (slave world -> master)
  double master_scale = 1.0;     // the master's position scale (undone before the estimator)
};

// What one tick gives the controller, and what it estimated.
struct TeleopCommand {
  ImpedanceTarget target;   // X_WT0, V_WT0, A_WT0 (rotation parts zero), q_joint0 = yaw, qd_joint0 = yaw rate
  double blend = 0.0;       // s in [0, 1]
  SwivelEstimate estimate;  // the latest (held between sensor samples)
  double yaw_wish = 0.0;    // [rad] before the yaw filter
  bool sensed = false;      // this tick read the sensor
};

class TeleopTick {
 public:
  // estimator and mapping are used in place (not copied; they must outlive the tick);
  // mapping nullptr: no yaw (the pseudo-inverse), the yaw target stays at yaw_start.
  TeleopTick(const TeleopSettings& settings, SwivelEstimator& estimator, YawMapping* mapping);

  // True if the tick at time t [s] reads the elbow sensor.
  bool sensor_due(double t) const { return t >= next_sensor_ - 1e-9; }

  // One tick at time t [s]: the master's pose X_M (slave world), the accelerometer's
  // reading f_S [m/s^2] (used only if sensor_due(t)), the slave's measured joints q [rad].
  const TeleopCommand& tick(double t, const Pose& X_M, const Vector3d& f_S, const VectorXq& q_measured);

  // The master was lost (stale): the next tick engages again, blending from the target as it
  // is now (its pose and yaw wish) to the master's over engage_time.
  void disengage();
  bool engaged() const { return engaged_; }

  const TeleopCommand& last() const { return out_; }
  const TeleopSettings& settings() const { return settings_; }
  const TrackingFilter& target_filter() const { return target_; }
  const TrackingFilter& yaw_filter() const { return yaw_; }

 private:
  TeleopSettings settings_;
  SwivelEstimator& estimator_;
  YawMapping* mapping_;
  TrackingFilter target_, yaw_;
  double next_sensor_ = 0.0;
  TeleopCommand out_;
  // The engagement: since when [s], and the blend's start (pose, yaw).
  bool engaged_ = false;
  double t_engaged_ = 0.0;
  Pose X_from_;
  double yaw_from_ = 0.0;
};

}  // namespace telesar
