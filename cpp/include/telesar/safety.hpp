// The safety supervisor: the last stage of every control tick before torques reach the drives.
//
// Each tick it checks inputs, state and the commanded torque; any fault is
// latched and starts a stop (IEC 60204-1 categories):
//   kRunning        -> the command, clamped to +-tau_max and rate-limited;
//   kControlledStop -> category 1: gravity compensation plus joint damping,
//                      rate-limited, for stop_time or until the arm is still,
//                      then kDisabled;
//   kDisabled       -> category 0 / quick stop: zero torque (drives off, brakes).
// A non-finite state skips straight to kDisabled (gravity needs a valid q).
// Leaving a stop needs reset(), accepted only when no fault is active. The
// torque out is always finite and within the limits.
#pragma once

#include <cstdint>

#include "telesar/model.hpp"

namespace telesar {

// Named faults (bits). Warnings (kTorqueClamped, kTorqueRateLimited) do not stop the arm.
enum Fault : std::uint32_t {
  kNonFiniteInput = 1u << 0,     // q, qd or the wrench not finite
  kNonFiniteTorque = 1u << 1,    // the controller's torque not finite
  kPositionLimit = 1u << 2,      // a joint outside [q_min, q_max]
  kVelocityLimit = 1u << 3,      // |qd_i| > qd_max_i
  kForceTransient = 1u << 4,     // |f_ext| > force_transient
  kForceQuasiStatic = 1u << 5,   // |f_ext| > force_quasi_static for quasi_static_time
  kHeartbeatLost = 1u << 6,      // reported by the bus layer
  kEmergency = 1u << 7,          // a drive's EMCY message
  kDriveFault = 1u << 8,         // a drive's statusword fault bit
  kFeedbackStale = 1u << 9,      // no fresh feedback for more than stale_cycles
  kMasterStale = 1u << 10,       // the master stream stopped
  kOverrun = 1u << 11,           // the loop missed its deadline
  kTorqueClamped = 1u << 16,     // warning: command beyond tau_max, clamped
  kTorqueRateLimited = 1u << 17, // warning: command changed faster than torque_rate_max
};
inline constexpr std::uint32_t kStoppingFaults = 0xFFFFu;
// Faults the bus/loop layer reports through check(external).
inline constexpr std::uint32_t kExternalFaults =
    kHeartbeatLost | kEmergency | kDriveFault | kMasterStale | kOverrun;

enum class SafetyState { kRunning, kControlledStop, kDisabled };

struct SafetyLimits {
  VectorXq qd_max;                   // [rad/s] per joint
  double torque_rate_max = 1000.0;   // [N m/s] (Franka's bound)
  double force_transient = 280.0;    // [N] ISO/TS 15066, hand, transient contact
  double force_quasi_static = 140.0; // [N] ISO/TS 15066, hand, quasi-static contact
  double quasi_static_time = 0.5;    // [s] above force_quasi_static before it is a fault
  int stale_cycles = 3;              // feedback older than this many ticks is a fault
  VectorXq stop_damping;             // [N m s/rad] joint damping of the controlled stop
  double stop_time = 0.5;            // [s] longest controlled stop before disabling
  double still_velocity = 0.02;      // [rad/s] the stop ends early once every |qd_i| is below
};

// Default limits for a model: 2 rad/s per joint, stop damping 2 N m s/rad.
SafetyLimits default_safety_limits(const ArmModel& model);

class SafetySupervisor {
 public:
  // The model is copied; dt [s] is the control period. Validates the limits.
  SafetySupervisor(const ArmModel& model, const SafetyLimits& limits, double dt);

  // One tick: the measured q, qd [rad, rad/s], the controller's tau_command
  // [N m], the measured wrench F_ext_WT [N; N m] (force norm checked), faults
  // reported by the bus layer (kExternalFaults bits) and the age of the
  // feedback in ticks. Returns the torque to send (finite, within limits).
  const VectorXq& check(const VectorXq& q, const VectorXq& qd, const VectorXq& tau_command,
                        const Vector6d& F_ext_WT, std::uint32_t external, int feedback_age);

  // Back to kRunning from a stop; refused (false) while a fault is active.
  bool reset();

  // Sets the torque the rate limit starts from (e.g. the gravity torque held by
  // the brakes before they open); clamped to the limits, non-finite entries 0.
  void set_reference(const VectorXq& tau);

  SafetyState state() const { return state_; }
  std::uint32_t latched() const { return latched_; }  // faults since the last reset
  std::uint32_t active() const { return active_; }    // faults and warnings of the last tick
  const VectorXq& torque() const { return tau_; }
  const SafetyLimits& limits() const { return limits_; }
  double stop_elapsed() const { return stop_elapsed_; }  // [s] in the current stop

 private:
  std::uint32_t detect(const VectorXq& q, const VectorXq& qd, const Vector6d& F_ext_WT,
                       std::uint32_t external, int feedback_age);
  void limit_and_rate(const VectorXq& target);

  ArmModel model_;
  ArmData data_;
  SafetyLimits limits_;
  double dt_;
  SafetyState state_ = SafetyState::kRunning;
  std::uint32_t latched_ = 0, active_ = 0;
  double over_force_time_ = 0.0, stop_elapsed_ = 0.0;
  VectorXq tau_, target_;
};

}  // namespace telesar
