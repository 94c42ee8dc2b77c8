// The sensors of the simulated arm: what the controller sees of the MuJoCo state.
//
// Joint encoders (optionally quantised to counts_per_rev), joint velocities
// (exact, or backward differences of the encoder readings through a
// first-order low-pass), the wrist F/T reading plus a noise sample given by
// the caller (so that numpy's generator, seeded by the profile, drives it),
// all of it optionally delay_ticks control periods late. One implementation
// for telesar.sim.MujocoArm (a tick at a time from Python) and the C++ loop.
#pragma once

#include <array>

#include "telesar/types.hpp"

namespace telesar::sim {

struct SensorSettings {
  int dof = 7;
  int encoder_counts_per_rev = 0;       // 0: exact positions
  bool velocity_from_encoders = false;  // false: exact velocities
  double velocity_alpha = 1.0;          // low-pass gain per tick in (0, 1] (1: none)
  int delay_ticks = 0;                  // in [0, kMaxDelay]
  double dt = 1e-3;                     // [s] control period
};

// One reading, as the controller receives it.
struct SensorReading {
  double t = 0.0;     // [s] when it was taken
  VectorXq q, qd;     // [rad], [rad/s]
  Vector6d wrench_S;  // [N; N m] wrist F/T, sensor frame
  VectorXq tau;       // [N m] joint torques applied when it was taken
};

class SensorModel {
 public:
  static constexpr int kMaxDelay = 15;

  explicit SensorModel(const SensorSettings& settings);  // throws std::invalid_argument

  // Starts over from the true state q, qd (encoder history, filter, no readings yet).
  void reset(const VectorXq& q, const VectorXq& qd);

  // Takes a reading of the true state now (noise added to the wrench) and returns the one
  // delay_ticks old (the oldest taken, at the start).
  const SensorReading& sense(double t, const VectorXq& q, const VectorXq& qd, const Vector6d& wrench_S,
                             const Vector6d& noise, const VectorXq& tau);

  const SensorSettings& settings() const { return settings_; }

 private:
  VectorXq encoder(const VectorXq& q) const;

  SensorSettings settings_;
  VectorXq counts_prev_, qd_filtered_;
  std::array<SensorReading, kMaxDelay + 1> buffer_;
  int taken_ = 0;  // readings taken since reset
};

}  // namespace telesar::sim
