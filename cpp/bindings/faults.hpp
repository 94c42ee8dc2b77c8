// The safety supervisor's fault names (telesar.FAULTS) and their bits, for every binding that
// takes or gives faults by name.
#pragma once

#include <pybind11/pybind11.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "telesar/control_tick.hpp"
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

inline py::dict event_dict(const telesar::FaultEvent& e, double dt) {
  py::dict d;
  for (const auto& [name, bit] : kFaultNames)
    if (bit == e.fault) d["fault"] = name;
  d["tick"] = e.tick;
  d["time"] = static_cast<double>(e.tick) * dt;
  d["joint"] = e.joint < 0 ? py::object(py::none()) : py::object(py::int_(e.joint));
  d["value"] = e.value;
  d["limit"] = e.limit;
  return d;
}

// What a run's tick and supervisor did, JSON-ready: the state, the latched faults, their first
// events, the ticks whose command was rate-limited or clamped.
inline py::dict safety_summary(const ControlTick& tick) {
  const SafetySupervisor& s = tick.supervisor();
  py::list events;
  for (int k = 0; k < s.event_count(); ++k) events.append(event_dict(s.event(k), s.dt()));
  py::dict d;
  d["state"] = state_name(s.state());
  d["latched"] = names(s.latched());
  d["events"] = events;
  d["rate_limited_ticks"] = tick.rate_limited_ticks();
  d["clamped_ticks"] = tick.clamped_ticks();
  return d;
}

}  // namespace telesar::py_convert
