// The safety supervisor: the last stage of every control tick before torques reach the drives.
//
// Each tick it checks inputs, state and the commanded torque; any fault is
// latched and starts a stop (IEC 60204-1 categories):
//   kRunning        -> the command, clamped to +-tau_max and rate-limited;
//   kControlledStop -> category 1: gravity compensation plus joint damping,
//                      rate-limited, for the full stop_time (round(stop_time /
//                      dt) ticks, even when the arm is already still), then
//                      kDisabled from the next tick on;
//   kDisabled       -> category 0 / quick stop: zero torque.
// A non-finite state skips straight to kDisabled (gravity needs a valid q).
// Leaving a stop needs reset(), accepted only when no fault is active. The
// torque out is always finite and within the limits.
//
// kDisabled: the host must take the drives out of "operation enabled" (CiA 402:
// disable voltage / quick stop, so that the brakes engage) as soon as state()
// is kDisabled. The zero torque of that state is never to be sent into an
// enabled drive: it would let the arm fall under gravity.
//
// The first latch of each stopping fault since construction or reset() is
// recorded as a FaultEvent (fixed storage: check() never allocates).
#pragma once

#include <array>
#include <cstdint>

#include "telesar/model.hpp"

namespace telesar {

// Named faults (bits). Warnings (kTorqueClamped, kTorqueRateLimited) do not stop the arm.
enum Fault : std::uint32_t {
  kNonFiniteInput = 1u << 0,     // q, qd or the wrench not finite, or q, qd not of size dof
  kNonFiniteTorque = 1u << 1,    // the controller's torque not finite or not of size dof
  kPositionLimit = 1u << 2,      // a joint outside the limits' [q_min, q_max]
  kVelocityLimit = 1u << 3,      // |qd_i| > qd_max_i
  kForceTransient = 1u << 4,     // |force of F_ext_WT| > force_transient
  kForceQuasiStatic = 1u << 5,   // |force of F_ext_WT| > force_quasi_static for quasi_static_time
  kHeartbeatLost = 1u << 6,      // reported by the bus layer
  kEmergency = 1u << 7,          // a drive's EMCY message
  kDriveFault = 1u << 8,         // a drive's statusword fault bit
  kFeedbackStale = 1u << 9,      // drive feedback older than stale_ticks()
  kMasterStale = 1u << 10,       // the master stream stopped
  kOverrun = 1u << 11,           // the loop missed its deadline (later than overrun_time)
  kSensorStale = 1u << 12,       // wrist F/T frames older than ft_stale_ticks()
  kNodeState = 1u << 13,         // a drive's heartbeat: boot-up or NMT state not operational
  kStopRequested = 1u << 14,     // the operator asked for a stop (e.g. Ctrl-C)
  kTorqueClamped = 1u << 16,     // warning: command beyond tau_max, clamped
  kTorqueRateLimited = 1u << 17, // warning: command changed faster than torque_rate_max
};
inline constexpr std::uint32_t kStoppingFaults = 0xFFFFu;
inline constexpr int kStoppingFaultCount = 16;  // bits 0..15
// Faults the bus/loop layer reports through check(external).
inline constexpr std::uint32_t kExternalFaults =
    kHeartbeatLost | kEmergency | kDriveFault | kMasterStale | kOverrun | kNodeState | kStopRequested;

enum class SafetyState { kRunning, kControlledStop, kDisabled };

// The supervisor's limits; default_safety_limits() gives the per-joint defaults.
// The supervisor counts the times (but overrun_time) in ticks of its dt:
// max(1, round(time / dt)). overrun_time is only stored (validated) here: it
// is the one source of the loops' overrun threshold.
struct SafetyLimits {
  VectorXq q_min, q_max;             // [rad] per joint (default: the model's joint limits)
  VectorXq qd_max;                   // [rad/s] per joint (default 2)
  double torque_rate_max = 1000.0;   // [N m/s] (Franka's bound)
  double force_transient = 280.0;    // [N] ISO/TS 15066, hand, transient contact
  double force_quasi_static = 140.0; // [N] ISO/TS 15066, hand, quasi-static contact
  double quasi_static_time = 0.5;    // [s] above force_quasi_static before it is a fault
  double stale_time = 0.003;         // [s] drive feedback older than this is a fault
  double ft_stale_time = 0.003;      // [s] wrist F/T frames older than this is a fault
  VectorXq stop_damping;             // [N m s/rad] per joint, controlled stop (default 2)
  double stop_time = 0.5;            // [s] duration of the controlled stop
  double overrun_time = 0.01;        // [s] a tick starting later is the loop's "overrun"
};

// Per-joint defaults of default_safety_limits().
inline constexpr double kDefaultQdMax = 2.0;        // [rad/s]
inline constexpr double kDefaultStopDamping = 2.0;  // [N m s/rad]

// Default limits for a model: its joint limits, kDefaultQdMax and
// kDefaultStopDamping per joint, the struct's defaults otherwise.
SafetyLimits default_safety_limits(const ArmModel& model);

// Throws std::invalid_argument naming the field unless the limits suit the
// model: one entry per joint, finite (q_min may be -inf and q_max +inf where
// the model's are), q_min < q_max within the model's limits, times and forces
// > 0 and 0 < force_quasi_static <= force_transient.
void validate_safety_limits(const SafetyLimits& limits, const ArmModel& model);

// The first latch of a stopping fault.
struct FaultEvent {
  std::uint32_t fault = 0;  // the fault bit
  std::int64_t tick = 0;    // the check() call it latched in, counted from 0 since construction
  int joint = -1;           // the joint concerned, -1 for none
  double value = 0.0;       // what was measured (angle, speed, |f| [N], age [ticks], ...)
  double limit = 0.0;       // the bound it crossed (0 for non-finite values and external faults)
};

class SafetySupervisor {
 public:
  // The model is copied; dt [s] is the control period. Validates the limits.
  SafetySupervisor(const ArmModel& model, const SafetyLimits& limits, double dt);

  // One tick: the measured q, qd [rad, rad/s], the controller's tau_command
  // [N m], the measured wrench F_ext_WT [N; N m] (force norm checked), faults
  // reported by the bus layer (kExternalFaults bits), the age of the drive
  // feedback and of the newest F/T frames in ticks (0: fresh this tick;
  // sensor_age < 0: no F/T sensor, never stale). Returns the torque to send
  // (finite, within limits; zero in kDisabled). Does not allocate, never
  // throws: q, qd or tau_command of the wrong size is kNonFiniteInput (to
  // kDisabled: gravity needs a valid q) or kNonFiniteTorque, with the size
  // received as the event's value and the dof as its limit.
  const VectorXq& check(const VectorXq& q, const VectorXq& qd, const VectorXq& tau_command, const Vector6d& F_ext_WT,
                        std::uint32_t external, int feedback_age, int sensor_age);

  // Back to kRunning from a stop, clearing the latched faults and the events;
  // refused (false) while a stopping fault is active.
  bool reset();

  // Sets the torque the rate limit starts from (e.g. the gravity torque held by
  // the brakes before they open); clamped to the limits, non-finite entries 0.
  // Throws std::invalid_argument unless tau has size dof.
  void set_reference(const VectorXq& tau);
  bool has_reference() const { return referenced_; }  // set_reference() was called

  SafetyState state() const { return state_; }
  std::uint32_t latched() const { return latched_; }  // faults since the last reset
  std::uint32_t active() const { return active_; }    // faults and warnings of the last tick
  const VectorXq& torque() const { return tau_; }
  const SafetyLimits& limits() const { return limits_; }
  const ArmModel& model() const { return model_; }
  double dt() const { return dt_; }                                // [s]
  double stop_elapsed() const { return stop_ticks_done_ * dt_; }   // [s] in the current stop
  std::int64_t ticks() const { return ticks_; }                    // check() calls since construction
  int stale_ticks() const { return stale_ticks_; }       // max(1, round(stale_time / dt))
  int ft_stale_ticks() const { return ft_stale_ticks_; } // max(1, round(ft_stale_time / dt))
  int stop_ticks() const { return stop_ticks_; }         // max(1, round(stop_time / dt))
  // The events since construction or reset(), in latch order (bit order within a tick).
  int event_count() const { return event_count_; }
  const FaultEvent& event(int k) const { return events_[static_cast<size_t>(k)]; }

 private:
  std::uint32_t detect(const VectorXq& q, const VectorXq& qd, const Vector6d& F_ext_WT, std::uint32_t external,
                       int feedback_age, int sensor_age);
  void note(std::uint32_t bit, int joint, double value, double limit);
  void record(std::uint32_t newly_latched);
  void limit_and_rate(const VectorXq& target);

  ArmModel model_;
  ArmData data_;
  SafetyLimits limits_;
  double dt_;
  int stale_ticks_, ft_stale_ticks_, stop_ticks_, quasi_static_ticks_;
  SafetyState state_ = SafetyState::kRunning;
  std::uint32_t latched_ = 0, active_ = 0;
  int over_force_ticks_ = 0, stop_ticks_done_ = 0;
  std::int64_t ticks_ = 0;
  // This tick's detail of each detected fault (indexed by bit), and the events.
  std::array<FaultEvent, kStoppingFaultCount> detail_{}, events_{};
  int event_count_ = 0;
  bool referenced_ = false;
  VectorXq tau_, target_;
};

}  // namespace telesar
