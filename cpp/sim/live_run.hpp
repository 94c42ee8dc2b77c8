// The live closed loop: the ControlTick (impedance control, the supervisor) on the MuJoCo plant until told to stop,
// steered from another thread while it runs (telesar sim, the viewer, scripted tests).
//
// Python -> loop: a Mailbox of LiveCommand (the real-time host's triple buffer), applied at
// the next tick boundary: target, gains (validated before posting), redundancy strategy,
// the disturbance observer, a perturbation wrench on a body (the viewer's mouse), the pace
// and a time gate (ticks while t < until, then waits for the next command: lockstep).
// Loop -> Python: LiveState, copied under a mutex at every tick, and a Ring of LiveRecord
// (one per tick; a full ring drops and counts). No allocation in the ticks.
#pragma once

#include <atomic>
#include <cstdint>
#include <limits>
#include <mutex>

#include "mujoco_rollout.hpp"
#include "telesar/host/mailbox.hpp"
#include "telesar/host/record_ring.hpp"
#include "telesar/impedance.hpp"
#include "telesar/target_impedance.hpp"

namespace telesar::sim {

class LiveLoop;

struct LiveCommand {
  ImpedanceTarget target;                 // the impedance target (pose, twist, acceleration, PD joint)
  ImpedanceGains gains;                   // applied when gains_version changes (validated before)
  std::uint64_t gains_version = 0;
  Redundancy redundancy = Redundancy::kJointPd;
  double observer_gain = 0.0;             // [1/s] momentum observer bandwidth; 0: off
  int observer_delay = 0;                 // [ticks] the readings' delay the observer accounts for
  int perturb_body = -1;                  // body the perturbation acts on (-1: none)
  Vector6d perturb_wrench = Vector6d::Zero();  // [N; N m] world, at the body's COM (xfrc_applied)
  double pace = 1.0;                      // simulated s per wall s (0: as fast as possible)
  double until = std::numeric_limits<double>::infinity();  // [s] the gate
  bool resync_theory = false;             // the theory restarts from the measured state
  std::uint64_t serial = 0;               // the command's number (LiveState says which is in force)
  bool stop = false;
};

// What the loop publishes at every tick (after it).
struct LiveState {
  double t = 0.0;          // [s]
  long ticks = 0;          // ticks run by this live run
  bool waiting = false;    // at the gate (t >= until)
  std::uint64_t serial = 0;         // the last command applied
  std::uint64_t gains_refused = 0;  // gains the controller refused (none if validated before)
  VectorXq q, qd, tau;     // [rad, rad/s, N m] true joints, torque sent
  Pose X_WT, X_WT0;        // the tool's true pose, the target
  Vector6d F_ext_WT = Vector6d::Zero();  // [N; N m] the controller's measured external wrench, world
  Vector6d error_WT = Vector6d::Zero();  // [m; rad] the controller's pose error
  Vector3d p_theory = Vector3d::Zero();  // [m] p_WT0 + the target impedance's error (TargetImpedance); p_WT0 at first
  ImpedanceGains gains;                  // in force
  Redundancy redundancy = Redundancy::kJointPd;
  bool observer = false;
  std::uint32_t saturated = 0;           // joints at their torque limit (bits)
  std::int32_t state = 0;                // the supervisor's SafetyState
  std::uint32_t active = 0, latched = 0;  // its faults (bits)
};

// One tick's record.
struct LiveRecord {
  double t = 0.0;                                 // [s] after the tick
  std::uint64_t serial = 0;                       // the command in force
  std::array<double, 3> p_WT{}, p_WT0{}, p_theory{};  // [m] true tool, target, theory
  std::array<double, 3> v_WT{};                   // [m/s] true tool velocity
  std::array<double, 6> F_ext_WT{};               // [N; N m] measured, world
  std::array<double, 3> Md{}, Bd{}, Kd{};         // diagonals of the gains in force
  std::array<double, kMaxDof> q{}, qd{}, tau{};   // [rad], [rad/s], [N m] true joints, torque sent
  std::int32_t redundancy = 0;                    // Redundancy's value
  bool observer = false;
  std::uint32_t saturated = 0;
  std::int32_t state = 0;                 // the supervisor's SafetyState
  std::uint32_t active = 0, latched = 0;  // its faults (bits)
};

class LiveChannel {
 public:
  // The first command (posted now); dof for the state's vectors; ring_capacity records.
  LiveChannel(const LiveCommand& first, int dof, int ring_capacity);

  // Writer (one thread): edit staged(), then post().
  LiveCommand& staged() { return staged_; }
  void post();
  LiveState state() const;  // a copy of the last published state
  host::Ring<LiveRecord>& records() { return ring_; }

 private:
  friend class LiveLoop;  // run_live's state (live_run.cpp)
  LiveCommand staged_;
  host::Mailbox<LiveCommand> mailbox_;
  mutable std::mutex state_mutex_;
  LiveState state_;
  host::Ring<LiveRecord> ring_;
};

// Runs until a command says stop; returns the ticks run. The rollout's plant must have
// nbody bodies (for perturb_body, checked by the caller). Throws as MujocoRollout::tick.
long run_live(MujocoRollout& loop, ControlTick& control, LiveChannel& channel, int nbody);

}  // namespace telesar::sim
