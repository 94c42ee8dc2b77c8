// The safety supervisor's fault names (telesar.FAULTS) and their bits, for every binding that
// takes or gives faults by name.
#pragma once

#include <pybind11/pybind11.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "telesar/safety.hpp"

namespace telesar::py_convert {

namespace py = pybind11;

inline const std::vector<std::pair<const char*, std::uint32_t>> kFaultNames = {
    {"non_finite_input", telesar::kNonFiniteInput},
    {"non_finite_torque", telesar::kNonFiniteTorque},
    {"position_limit", telesar::kPositionLimit},
    {"velocity_limit", telesar::kVelocityLimit},
    {"force_transient", telesar::kForceTransient},
    {"force_quasi_static", telesar::kForceQuasiStatic},
    {"heartbeat_lost", telesar::kHeartbeatLost},
    {"emergency", telesar::kEmergency},
    {"drive_fault", telesar::kDriveFault},
    {"feedback_stale", telesar::kFeedbackStale},
    {"master_stale", telesar::kMasterStale},
    {"overrun", telesar::kOverrun},
    {"ft_stale", telesar::kSensorStale},
    {"node_state", telesar::kNodeState},
    {"stop_requested", telesar::kStopRequested},
    {"torque_clamped", telesar::kTorqueClamped},
    {"torque_rate_limited", telesar::kTorqueRateLimited},
};

inline std::vector<std::string> names(std::uint32_t bits) {
  std::vector<std::string> out;
  for (const auto& [name, bit] : kFaultNames)
    if (bits & bit) out.emplace_back(name);
  return out;
}

inline std::uint32_t bits_of(const std::vector<std::string>& faults) {
  std::uint32_t bits = 0;
  for (const std::string& f : faults) {
    bool found = false;
    for (const auto& [name, bit] : kFaultNames)
      if (f == name && (bit & telesar::kExternalFaults)) bits |= bit, found = true;
    if (!found) throw py::value_error("unknown external fault '" + f + "'");
  }
  return bits;
}

// The supervisor's state by name: "running", "controlled_stop", "disabled".
inline const char* state_name(SafetyState state) {
  switch (state) {
    case SafetyState::kRunning: return "running";
    case SafetyState::kControlledStop: return "controlled_stop";
    default: return "disabled";
  }
}

}  // namespace telesar::py_convert
