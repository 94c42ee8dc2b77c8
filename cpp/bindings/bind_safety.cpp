// Bindings of the safety supervisor.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "arm.hpp"
#include "convert.hpp"
#include "telesar/safety.hpp"

namespace py = pybind11;
namespace cv = telesar::py_convert;
using cv::Arm;
using telesar::SafetyLimits;
using telesar::SafetyState;
using telesar::SafetySupervisor;
using telesar::Vector6d;
using telesar::VectorXq;

namespace {

const std::vector<std::pair<const char*, std::uint32_t>> kFaultNames = {
    {"non_finite_input", telesar::kNonFiniteInput},   {"non_finite_torque", telesar::kNonFiniteTorque},
    {"position_limit", telesar::kPositionLimit},      {"velocity_limit", telesar::kVelocityLimit},
    {"force_transient", telesar::kForceTransient},    {"force_quasi_static", telesar::kForceQuasiStatic},
    {"heartbeat_lost", telesar::kHeartbeatLost},      {"emergency", telesar::kEmergency},
    {"drive_fault", telesar::kDriveFault},            {"feedback_stale", telesar::kFeedbackStale},
    {"master_stale", telesar::kMasterStale},          {"overrun", telesar::kOverrun},
    {"torque_clamped", telesar::kTorqueClamped},      {"torque_rate_limited", telesar::kTorqueRateLimited},
};

std::vector<std::string> names(std::uint32_t bits) {
  std::vector<std::string> out;
  for (const auto& [name, bit] : kFaultNames)
    if (bits & bit) out.emplace_back(name);
  return out;
}

std::uint32_t bits_of(const std::vector<std::string>& faults) {
  std::uint32_t bits = 0;
  for (const std::string& f : faults) {
    bool found = false;
    for (const auto& [name, bit] : kFaultNames)
      if (f == name && (bit & telesar::kExternalFaults)) bits |= bit, found = true;
    if (!found) throw py::value_error("unknown external fault '" + f + "'");
  }
  return bits;
}

}  // namespace

void bind_safety(py::module_& m) {
  py::dict faults;
  for (const auto& [name, bit] : kFaultNames) faults[name] = bit;
  m.attr("FAULTS") = faults;

  py::class_<SafetySupervisor>(m, "SafetySupervisor",
                               "Last stage of the tick: faults latch a controlled stop, then disable.")
      .def(py::init([](const Arm& arm, double dt, const py::object& qd_max, double torque_rate_max,
                       double force_transient, double force_quasi_static, double quasi_static_time,
                       int stale_cycles, const py::object& stop_damping, double stop_time, double still_velocity) {
             SafetyLimits limits = telesar::default_safety_limits(arm.model);
             const int n = arm.model.dof();
             if (!qd_max.is_none()) limits.qd_max = cv::vector<VectorXq>(qd_max, n, "qd_max");
             if (!stop_damping.is_none()) limits.stop_damping = cv::vector<VectorXq>(stop_damping, n, "stop_damping");
             limits.torque_rate_max = torque_rate_max;
             limits.force_transient = force_transient;
             limits.force_quasi_static = force_quasi_static;
             limits.quasi_static_time = quasi_static_time;
             limits.stale_cycles = stale_cycles;
             limits.stop_time = stop_time;
             limits.still_velocity = still_velocity;
             return SafetySupervisor(arm.model, limits, dt);
           }),
           py::arg("arm"), py::arg("dt"), py::arg("qd_max") = py::none(), py::arg("torque_rate_max") = 1000.0,
           py::arg("force_transient") = 280.0, py::arg("force_quasi_static") = 140.0,
           py::arg("quasi_static_time") = 0.5, py::arg("stale_cycles") = 3, py::arg("stop_damping") = py::none(),
           py::arg("stop_time") = 0.5, py::arg("still_velocity") = 0.02)
      .def(
          "check",
          [](SafetySupervisor& s, const py::handle& q, const py::handle& qd, const py::handle& tau,
             const py::handle& f_ext, const std::vector<std::string>& external, int feedback_age) {
            // Non-finite values are the supervisor's business here: only shapes are enforced.
            const int n = static_cast<int>(s.torque().size());
            const VectorXq qv = cv::vector<VectorXq>(q, n, "q", true), qdv = cv::vector<VectorXq>(qd, n, "qd", true),
                           tv = cv::vector<VectorXq>(tau, n, "tau", true);
            const Vector6d F = f_ext.is_none() ? Vector6d::Zero() : cv::vector<Vector6d>(f_ext, 6, "f_ext", true);
            return cv::to_numpy(s.check(qv, qdv, tv, F, bits_of(external), feedback_age));
          },
          py::arg("q"), py::arg("qd"), py::arg("tau"), py::arg("f_ext") = py::none(),
          py::arg("external") = std::vector<std::string>{}, py::arg("feedback_age") = 0,
          "One tick: the torque (dof,) [N m] that may be sent. external: names of faults the bus or\n"
          "loop reports ('heartbeat_lost', 'emergency', 'drive_fault', 'master_stale', 'overrun').")
      .def("reset", &SafetySupervisor::reset, "Re-enable after a stop; False while a fault is active.")
      .def(
          "set_reference",
          [](SafetySupervisor& s, const py::handle& tau) {
            s.set_reference(cv::vector<VectorXq>(tau, static_cast<int>(s.torque().size()), "tau"));
          },
          py::arg("tau"), "The torque (dof,) [N m] the rate limit starts from (brakes holding it).")
      .def_property_readonly("state",
                             [](const SafetySupervisor& s) {
                               switch (s.state()) {
                                 case SafetyState::kRunning: return "running";
                                 case SafetyState::kControlledStop: return "controlled_stop";
                                 default: return "disabled";
                               }
                             })
      .def_property_readonly("latched", [](const SafetySupervisor& s) { return names(s.latched()); })
      .def_property_readonly("active", [](const SafetySupervisor& s) { return names(s.active()); })
      .def_property_readonly("stop_elapsed", &SafetySupervisor::stop_elapsed);
}
