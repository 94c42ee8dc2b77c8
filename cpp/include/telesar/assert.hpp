// Argument checks of the core's free functions (debug builds and -DTELESAR_CHECKS).
//
// Policy, after Pinocchio and Drake:
//   - The free functions (forward_kinematics, tool_jacobian*, rnea*, gravity_torques,
//     crba, DampedInverse::solve, MomentumObserver::update, estimate_external_wrench)
//     check their arguments' sizes against the model's dof and that `data` was
//     built for the model (ArmData(model)) with TELESAR_ASSERT_*: armed when NDEBUG
//     is not defined (a Debug build) or TELESAR_CHECKS is defined (-DTELESAR_CHECKS=ON
//     in CMake), compiled out otherwise (the wheel's Release core: nothing to pay in
//     the 1 kHz tick). Like Pinocchio's PINOCCHIO_CHECK_ARGUMENT_SIZE, a failed check
//     throws std::invalid_argument (so a test, a binding or a C++ caller can catch it
//     and read the message; Drake's DRAKE_ASSERT aborts instead), e.g.
//       "forward_kinematics: q must have size 7 (the model's dof), got 3".
//     The message is built only on failure.
//   - ImpedanceController::step/step_from_sensor and SafetySupervisor::check check
//     sizes always (as DRAKE_DEMAND; two integer compares) and never throw: a wrong
//     size takes their fail-safe path (zero torque with finite = false; the
//     supervisor's kNonFiniteInput / kNonFiniteTorque fault and its safe torque).
#pragma once

#include <stdexcept>
#include <string>

namespace telesar {

#if !defined(NDEBUG) || defined(TELESAR_CHECKS)
inline constexpr bool kChecksArmed = true;
#else
inline constexpr bool kChecksArmed = false;
#endif

namespace detail {

// "telesar::MomentumObserver::update" from a __PRETTY_FUNCTION__, without "telesar::".
inline std::string function_name(const char* pretty) {
  std::string s(pretty);
  s = s.substr(0, s.find('('));
  s = s.substr(s.find_last_of(' ') + 1);
  const std::string ns = "telesar::";
  return s.compare(0, ns.size(), ns) == 0 ? s.substr(ns.size()) : s;
}

// The failed check's exception (built here only, on failure).
[[noreturn]] inline void check_failed(const char* pretty, const std::string& message) {
  throw std::invalid_argument(function_name(pretty) + ": " + message);
}

}  // namespace detail
}  // namespace telesar

#if !defined(NDEBUG) || defined(TELESAR_CHECKS)
// Throws std::invalid_argument "<function>: <message>" unless condition holds.
#define TELESAR_ASSERT(condition, message)                                           \
  do {                                                                               \
    if (!(condition)) ::telesar::detail::check_failed(__PRETTY_FUNCTION__, message); \
  } while (false)
#else
// Disarmed: the condition is still compiled (never evaluated), as DRAKE_ASSERT.
#define TELESAR_ASSERT(condition, message) \
  do {                                     \
    (void)sizeof(!(condition));            \
  } while (false)
#endif

// vec.size() == n: "<function>: <name> must have size <n> (the model's dof), got <size>".
#define TELESAR_ASSERT_SIZE(vec, n, name)                                                          \
  TELESAR_ASSERT((vec).size() == (n), std::string(name) + " must have size " + std::to_string(n) + \
                                          " (the model's dof), got " + std::to_string((vec).size()))

// data was built for model (ArmData(model) sizes tau, J_WT and M for its dof).
#define TELESAR_ASSERT_DATA(model, data)                                                                             \
  TELESAR_ASSERT((data).tau.size() == (model).dof() && (data).J_WT.cols() == (model).dof() &&                        \
                     (data).M.rows() == (model).dof() && (data).M.cols() == (model).dof(),                           \
                 "data was built for a model of " + std::to_string((data).tau.size()) + " joints, this model has " + \
                     std::to_string((model).dof()) + " (use ArmData(model))")
