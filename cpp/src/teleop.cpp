#include "telesar/teleop.hpp"

#include <cmath>
#include <stdexcept>

namespace telesar {
namespace {

TrackingFilter::Vector one(double x) { return TrackingFilter::Vector::Constant(1, x); }

}  // namespace

TeleopTick::TeleopTick(const TeleopSettings& settings, SwivelEstimator& estimator, YawMapping* mapping)
    : settings_(settings),
      estimator_(estimator),
      mapping_(mapping),
      target_(settings.X_start.p, settings.feedforward_hz, settings.dt),
      yaw_(one(settings.yaw_start), settings.yaw_filter_hz, settings.dt) {
  const TeleopSettings& s = settings;
  if (!(s.engage_time > 0 && std::isfinite(s.engage_time) && s.sensor_period > 0 && std::isfinite(s.sensor_period) &&
        s.master_scale > 0 && std::isfinite(s.master_scale) && is_rotation(s.X_start.R) && s.X_start.p.allFinite() &&
        s.X_operator_master.R.allFinite() && s.X_operator_master.p.allFinite()))
    throw std::invalid_argument(
        "TeleopTick: needs engage_time, sensor_period, master_scale > 0 and finite poses (X_start a rotation)");
  out_.estimate = estimator.last();
  out_.yaw_wish = s.yaw_start;
  out_.target.X_WT0 = s.X_start;
  out_.target.q_joint0 = s.yaw_start;
  X_from_ = s.X_start;
  yaw_from_ = s.yaw_start;
}

void TeleopTick::disengage() {
  if (!engaged_) return;
  engaged_ = false;
  X_from_ = out_.target.X_WT0;
  yaw_from_ = out_.yaw_wish;
}

const TeleopCommand& TeleopTick::tick(double t, const Pose& X_M, const Vector3d& f_S, const VectorXq& q_measured) {
  const TeleopSettings& s = settings_;
  // Engagement blend towards the master, from the first tick (after a disengage: again).
  if (!engaged_) {
    engaged_ = true;
    t_engaged_ = t;
  }
  const double blend = minimum_jerk((t - t_engaged_) / s.engage_time);
  out_.blend = blend;
  out_.target.X_WT0 = slerp_blend(X_from_, X_M, blend);
  // Feed-forward: the target's velocity and acceleration, filtered.
  target_.update(out_.target.X_WT0.p);
  out_.target.V_WT0.head<3>() = target_.rate();
  out_.target.V_WT0.tail<3>().setZero();
  out_.target.A_WT0.head<3>() = target_.acceleration();
  out_.target.A_WT0.tail<3>().setZero();
  // Elbow sensor -> swivel estimate -> yaw wish, at the sensor's rate.
  out_.sensed = sensor_due(t);
  if (out_.sensed) {
    Pose X_hand = s.X_operator_master * X_M;
    X_hand.p /= s.master_scale;
    out_.estimate = estimator_.update(X_hand, f_S, s.sensor_period);
    if (mapping_) {
      const double wish = mapping_->yaw(out_.estimate.psi, out_.target.X_WT0, q_measured);
      out_.yaw_wish = (1 - blend) * yaw_from_ + blend * wish;
    }
    next_sensor_ = t + s.sensor_period;
  }
  yaw_.update(one(out_.yaw_wish));
  out_.target.q_joint0 = yaw_.value()[0];
  out_.target.qd_joint0 = yaw_.rate()[0];
  return out_;
}

}  // namespace telesar
