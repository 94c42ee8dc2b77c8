// Hand guiding: gravity compensation with joint damping, the controller of `telesar hw run
// --mode gravity` (and of the C++ host's gravity mode).
//
//   tau = clamp(G(q) - damping qd, +-tau_max)
//
// and, from the wrist sensor (if any), the external wrench on the tool with the hand's weight
// and inertia removed (qdd assumed 0), for the safety supervisor's force limits.
#pragma once

#include <cstdint>

#include "telesar/model.hpp"
#include "telesar/wrist_sensor.hpp"

namespace telesar {

// What one tick computed.
struct GravityStep {
  VectorXq tau;                       // [N m] within +-tau_max (0 when !finite)
  Vector6d F_ext_WT = Vector6d::Zero();  // [N; N m about the tool] world (0 without a sensor)
  std::uint32_t saturated = 0;        // bit i set: joint i clamped to its torque limit
  bool finite = true;                 // false: an input or the result not finite, or of the wrong size
};

class GravityCompensation {
 public:
  // The model is copied; damping [N m s/rad] finite and >= 0 (std::invalid_argument otherwise).
  GravityCompensation(const ArmModel& model, double damping);

  // Gives the controller a wrist force/torque sensor (validated).
  void set_wrist_sensor(const WristSensor& sensor);
  bool has_wrist_sensor() const { return has_sensor_; }
  const WristSensor& wrist_sensor() const { return sensor_; }

  // One tick from q, qd [rad, rad/s] (size dof) and the raw wrist reading wrench_S (6,) [N; N m]
  // in S axes. Never throws or allocates: a bad input gives tau = 0 and finite = false.
  const GravityStep& step_from_sensor(const VectorXq& q, const VectorXq& qd, const Vector6d& wrench_S);

  const ArmModel& model() const { return model_; }
  double damping() const { return damping_; }
  const GravityStep& last() const { return out_; }

 private:
  ArmModel model_;
  ArmData data_;
  double damping_;
  WristSensor sensor_;
  bool has_sensor_ = false;
  VectorXq zeros_;
  GravityStep out_;
};

}  // namespace telesar
