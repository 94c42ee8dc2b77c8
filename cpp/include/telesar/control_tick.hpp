// One control tick, the same in every loop: the MuJoCo rollouts, the Python tick runner
// (telesar.sim.ClosedLoop, on the simulated plant or CanArm) and the C++ CAN host.
//
//   reading (q, qd, wrench_S) + target + the bus's faults
//     -> the controller (impedance control or gravity compensation)
//     -> the SafetySupervisor
//     -> the torque to send, or the brake.
//
// A non-finite reading never reaches the controller: the supervisor gets it with a NaN
// wrench (kNonFiniteInput: disabled at once). A non-finite controller output reaches the
// supervisor as NaN (kNonFiniteTorque: its controlled stop). Once the supervisor is disabled
// the result is the brake: the drives out of operation, their brakes gripping; the zero
// torque of that state is never to be sent into an enabled drive.
//
// The supervisor's rate limit starts, at the first tick, from the gravity torque at the
// first finite reading (what the brakes carried before they opened), unless set_reference()
// gave another start. Loops whose torque comes from elsewhere (the bilateral sides) call
// supervise() with it: the same supervisor and brake decision, without the controller.
// The controller and the supervisor are the caller's (referenced, not copied), so that
// gains and limits set on them hold; neither step() nor supervise() allocates or throws.
#pragma once

#include <cstdint>

#include "telesar/gravity_compensation.hpp"
#include "telesar/impedance.hpp"
#include "telesar/safety.hpp"

namespace telesar {

// What one tick decided.
struct TickResult {
  VectorXq tau;                          // [N m] to send unless brake: finite, within +-tau_max
  bool brake = false;                    // the supervisor is disabled: brake the arm, send nothing
  Vector6d F_ext_WT = Vector6d::Zero();  // [N; N m] world: the wrench the supervisor checked
  bool reading_finite = true;            // the controller ran (q, qd and wrench_S finite)
  bool command_finite = true;            // the controller's torque was finite
  std::uint32_t saturated = 0;           // bit i: the controller clamped joint i to its torque limit
};

class ControlTick {
 public:
  // Impedance control (it must have a wrist sensor) or gravity compensation; the models of
  // controller and supervisor must have the same dof (std::invalid_argument otherwise).
  ControlTick(ImpedanceController& controller, SafetySupervisor& supervisor);
  ControlTick(GravityCompensation& controller, SafetySupervisor& supervisor);
  // No controller: supervise() only.
  explicit ControlTick(SafetySupervisor& supervisor);

  // One tick towards target (ignored by gravity compensation). external: kExternalFaults
  // bits from the bus or loop; feedback_age, sensor_age: as SafetySupervisor::check.
  const TickResult& step(const VectorXq& q, const VectorXq& qd, const Vector6d& wrench_S,
                         const ImpedanceTarget& target, std::uint32_t external, int feedback_age, int sensor_age);
  // The tick's second half for a torque tau_command [N m] computed elsewhere, with the
  // wrench F_ext_WT [N; N m] (world) it measured.
  const TickResult& supervise(const VectorXq& q, const VectorXq& qd, const VectorXq& tau_command,
                              const Vector6d& F_ext_WT, std::uint32_t external, int feedback_age, int sensor_age);

  // After a stop, the arm enabled again: one reading checked, the supervisor reset if it
  // shows no fault, the rate limit started from the gravity torque at q. False (nothing
  // reset) while a stopping fault is active.
  bool restart(const VectorXq& q, const VectorXq& qd, const Vector6d& wrench_S, std::uint32_t external,
               int feedback_age, int sensor_age);

  // The torque [N m] the rate limit starts from (see above). std::invalid_argument unless size dof.
  void set_reference(const VectorXq& tau);

  const TickResult& last() const { return out_; }
  const SafetySupervisor& supervisor() const { return *supervisor_; }
  ImpedanceController* impedance() const { return impedance_; }
  GravityCompensation* gravity() const { return gravity_; }
  std::int64_t ticks() const { return ticks_; }
  // Ticks whose command the supervisor rate-limited, or clamped to the torque limits.
  std::int64_t rate_limited_ticks() const { return rate_limited_ticks_; }
  std::int64_t clamped_ticks() const { return clamped_ticks_; }

 private:
  bool usable(const VectorXq& q, const VectorXq& qd, const Vector6d& wrench_S) const;
  void controller_step(const VectorXq& q, const VectorXq& qd, const Vector6d& wrench_S, const ImpedanceTarget& target);
  void decide(const VectorXq& q, const VectorXq& qd, const VectorXq& tau_command, const Vector6d& F_ext_WT,
              std::uint32_t external, int feedback_age, int sensor_age);
  void start_from_gravity(const VectorXq& q);

  ImpedanceController* impedance_ = nullptr;
  GravityCompensation* gravity_ = nullptr;
  SafetySupervisor* supervisor_;
  ArmData data_;                // the supervisor's model's workspace (the gravity reference)
  bool referenced_ = false;     // the rate limit's start is set
  std::int64_t ticks_ = 0, rate_limited_ticks_ = 0, clamped_ticks_ = 0;
  VectorXq command_, nan_;
  TickResult out_;
};

}  // namespace telesar
