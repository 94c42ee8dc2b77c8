// The teleoperation closed loop in C++: the slave side of telesar.teleop.session
// with no Python in the ticks.
//
// The master side does not depend on the slave, so it comes precomputed: the
// master's pose X_M for every tick and the elbow accelerometer's readings in
// the order the sensor is read. Each tick: TeleopTick (blend, feed-forward,
// swivel estimate, yaw mapping, yaw filter), MujocoRollout::tick (reading
// through the plant's SensorModel, the ControlTick, MuJoCo steps or the brakes), then a row
// of what telesar.teleop.session.TeleopLog records.
#pragma once

#include "mujoco_rollout.hpp"
#include "telesar/teleop.hpp"

namespace telesar::sim {

struct TeleopInputs {
  const double* X_M = nullptr;  // (ticks, 4, 4) row-major: the master's pose per tick, slave world
  long ticks = 0;
  const double* f_S = nullptr;  // (samples, 3) [m/s^2] accelerometer readings, in the order read
  long samples = 0;
};

// Row-major buffers of at least `ticks` rows each (the caller's).
struct TeleopOutputs {
  double* t = nullptr;                 // (ticks,) [s]
  double* target = nullptr;            // (ticks, 3) [m] p_WT0 given to the controller
  double* slave = nullptr;             // (ticks, 3) [m] the true tool position after the tick
  double* slave_R = nullptr;           // (ticks, 9) the true tool orientation (row-major 3 x 3)
  double* estimated_swivel = nullptr;  // (ticks,) [rad]
  double* slave_swivel = nullptr;      // (ticks,) [rad] of the true joints
  double* yaw_target = nullptr;        // (ticks,) [rad]
  double* tau = nullptr;               // (ticks, dof) [N m] the torque sent (0 braked)
  double* q = nullptr;                 // (ticks, dof) [rad] the true joints after the tick
};

struct TeleopRunResult {
  long ticks = 0;            // ticks run (rows written)
  long samples_used = 0;     // accelerometer readings used
  long saturated_ticks = 0;  // ticks with a torque at its limit (this run)
};

// Ticks while the time is < end [s]. q_measured0 (dof,) [rad]: the joints the
// mapping starts from. slave: the slave's swivel geometry (for slave_swivel).
// site_xmat: the mjData's (nsite, 9) site orientations (for slave_R).
// Throws std::runtime_error if a table is used up or the simulation diverges.
TeleopRunResult run_teleop(MujocoRollout& loop, ControlTick& control, TeleopTick& teleop,
                           const SwivelGeometry& slave, const double* site_xmat, double end,
                           const VectorXq& q_measured0, const TeleopInputs& in, const TeleopOutputs& out);

}  // namespace telesar::sim
