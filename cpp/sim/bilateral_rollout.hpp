// The bilateral teleoperation closed loop in C++ (telesar.bilateral.session.run, engine
// "cpp"): two MuJoCo plants, the master with the operator's hand on its handle and the slave
// in its environment, stepped together, sharing only the link's packets.
//
// Each period k, at t = k dt, the order of session.run: each side's LinkReceiver takes what
// its Channel delivered by t; both plants read their sensors (MujocoRollout::read); the
// slave's TeleopTick on the master's last packet (its pose, its elbow reading when the sensor
// is due) gives the redundant joint's target and rate; each side's BilateralSide computes its
// torque from its reading and the other side's last packet, which its ControlTick supervises
// (the supervisor's torque, or the brakes once it is disabled); each side's packet (pose and twist
// from its reading, its measured wrench, the master's elbow reading, the method's energy and
// waves) into its channel; the operator's wrench on the master's handle (xfrc_applied), the
// master's period, the operator's arm at the new state; the row of the log; the slave's period.
#pragma once

#include "telesar/bilateral_side.hpp"
#include "mujoco_rollout.hpp"
#include "simulated_operator.hpp"
#include "telesar/link_channel.hpp"
#include "telesar/teleop.hpp"

namespace telesar::sim {

// The loop's parts (the caller's, used in place).
struct BilateralParts {
  MujocoRollout* master = nullptr;  // the master plant (the hand's mass at the handle)
  MujocoRollout* slave = nullptr;   // the slave plant in its environment
  BilateralSide* master_side = nullptr;
  BilateralSide* slave_side = nullptr;
  ControlTick* master_tick = nullptr;  // each side's supervision (no controller: supervise())
  ControlTick* slave_tick = nullptr;
  SimulatedOperator* op = nullptr;
  TeleopTick* teleop = nullptr;
  const SwivelGeometry* slave_geometry = nullptr;  // for the slave's own swivel
  Channel* to_slave = nullptr;
  Channel* to_master = nullptr;
  Pose X_start;                      // the packet both sides assume before the first arrives
  const double* cfrc_ext = nullptr;  // the slave mjData's (nbody, 6) [torque; force] at the coms
  int contact_body = -1;             // the tool's body (the environment's force on it); -1: none
};

// Row-major buffers of at least `ticks` rows each (the caller's), world frame.
struct BilateralOutputs {
  double* xm = nullptr;                // (ticks, 3) [m] the handle's true position
  double* xs = nullptr;                // (ticks, 3) [m] the slave tool's true position
  double* fh = nullptr;                // (ticks, 3) [N] the grasp's force on the handle
  double* fe = nullptr;                // (ticks, 3) [N] the environment's force on the tool
  double* xi = nullptr;                // (ticks, 3) [m] the intended handle position
  double* operator_swivel = nullptr;   // (ticks,) [rad]
  double* estimated_swivel = nullptr;  // (ticks,) [rad]
  double* slave_swivel = nullptr;      // (ticks,) [rad]
};

// Runs `ticks` periods; returns the ticks run. Throws std::runtime_error if the simulation
// diverges, the operator's arm cannot follow the handle or a table is used up;
// std::invalid_argument on missing parts.
long run_bilateral(const BilateralParts& parts, long ticks, const BilateralOutputs& out);

}  // namespace telesar::sim
