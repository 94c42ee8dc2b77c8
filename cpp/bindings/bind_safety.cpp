// Bindings of the safety supervisor and its limits.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "arm.hpp"
#include "convert.hpp"
#include "faults.hpp"
#include "telesar/safety.hpp"

namespace py = pybind11;
namespace cv = telesar::py_convert;
using cv::Arm;
using cv::bits_of;
using cv::kFaultNames;
using cv::names;
using telesar::SafetyLimits;
using telesar::SafetySupervisor;
using telesar::Vector6d;
using telesar::VectorXq;

namespace {

// The limits with the number of joints they are for (the vectors' size).
struct Limits {
  SafetyLimits limits;
  int dof;
};

// The fields, once: the SafetyLimits attributes and the supervisor's keyword overrides.
const std::pair<const char*, VectorXq SafetyLimits::*> kVectorFields[] = {
    {"q_min", &SafetyLimits::q_min},
    {"q_max", &SafetyLimits::q_max},
    {"qd_max", &SafetyLimits::qd_max},
    {"stop_damping", &SafetyLimits::stop_damping},
};
const std::pair<const char*, double SafetyLimits::*> kScalarFields[] = {
    {"torque_rate_max", &SafetyLimits::torque_rate_max},
    {"force_transient", &SafetyLimits::force_transient},
    {"force_quasi_static", &SafetyLimits::force_quasi_static},
    {"quasi_static_time", &SafetyLimits::quasi_static_time},
    {"stale_time", &SafetyLimits::stale_time},
    {"ft_stale_time", &SafetyLimits::ft_stale_time},
    {"stop_time", &SafetyLimits::stop_time},
    {"overrun_time", &SafetyLimits::overrun_time},
};

// Sets a per-joint field from obj (shape checked; values by the supervisor).
void set_vector(Limits& l, const char* name, const py::handle& obj) {
  for (const auto& [field, member] : kVectorFields)
    if (std::string(field) == name) l.limits.*member = cv::vector<VectorXq>(obj, l.dof, field, true);
}

void set_scalar(Limits& l, const char* name, double value) {
  for (const auto& [field, member] : kScalarFields)
    if (std::string(field) == name) l.limits.*member = value;
}

// The class docstring, with the defaults of the C++ core (written nowhere else).
std::string limits_doc() {
  const SafetyLimits d;
  auto g = [](double x) { return py::repr(py::float_(x)).cast<std::string>(); };
  return "The safety supervisor's limits; SafetyLimits(arm): the defaults for that arm.\n"
         "Per joint (dof,) arrays: q_min, q_max [rad] (default: the model's joint limits; may only\n"
         "narrow them), qd_max [rad/s] (" +
         g(telesar::kDefaultQdMax) + "), stop_damping [N m s/rad] (" + g(telesar::kDefaultStopDamping) +
         ").\n"
         "torque_rate_max [N m/s] (" +
         g(d.torque_rate_max) + "), force_transient [N] (" + g(d.force_transient) + "),\nforce_quasi_static [N] (" +
         g(d.force_quasi_static) + ") for quasi_static_time [s] (" + g(d.quasi_static_time) + "),\nstale_time [s] (" +
         g(d.stale_time) + ": drive feedback), ft_stale_time [s] (" + g(d.ft_stale_time) +
         ": wrist F/T frames),\nstop_time [s] (" + g(d.stop_time) + ": the controlled stop), overrun_time [s] (" +
         g(d.overrun_time) + ": the loops' overrun\nthreshold). Validated when a SafetySupervisor is built from them.";
}

}  // namespace

void bind_safety(py::module_& m) {
  py::dict faults;
  for (const auto& [name, bit] : kFaultNames) faults[name] = bit;
  m.attr("FAULTS") = faults;

  static const std::string doc = limits_doc();
  py::class_<Limits> limits(m, "SafetyLimits", doc.c_str());
  limits.def(
      py::init([](const Arm& arm) { return Limits{telesar::default_safety_limits(arm.model), arm.model.dof()}; }),
      py::arg("arm"));
  for (const auto& [field, member] : kVectorFields)
    limits.def_property(
        field, [member = member](const Limits& l) { return cv::to_numpy(l.limits.*member); },
        [field = field](Limits& l, const py::handle& v) { set_vector(l, field, v); });
  for (const auto& [field, member] : kScalarFields)
    limits.def_property(
        field, [member = member](const Limits& l) { return l.limits.*member; },
        [field = field, member = member](Limits& l, const py::handle& v) { l.limits.*member = cv::scalar(v, field); });
  limits.def_readonly("dof", &Limits::dof, "Number of joints the limits are for.").def("__repr__", [](const Limits& l) {
    std::string s = "SafetyLimits(dof=" + std::to_string(l.dof);
    for (const auto& [field, member] : kScalarFields)
      s += std::string(", ") + field + "=" + py::repr(py::float_(l.limits.*member)).cast<std::string>();
    return s + ")";
  });

  py::class_<SafetySupervisor>(m, "SafetySupervisor",
                               "Last stage of the tick: faults latch a controlled stop, then disable.\n"
                               "state 'disabled' means zero torque: the host must then take the drives out of\n"
                               "'operation enabled' (brakes); zero torque is never sent into an enabled drive.")
      .def(py::init([](const Arm& arm, double dt, const std::optional<Limits>& base, const py::object& qd_max,
                       const py::object& q_min, const py::object& q_max, std::optional<double> torque_rate_max,
                       std::optional<double> force_transient, std::optional<double> force_quasi_static,
                       std::optional<double> quasi_static_time, std::optional<double> stale_time,
                       std::optional<double> ft_stale_time, const py::object& stop_damping,
                       std::optional<double> stop_time, std::optional<double> overrun_time) {
             // Start from the given limits or the arm's defaults, override what is given.
             const int n = arm.model.dof();
             Limits l = base ? *base : Limits{telesar::default_safety_limits(arm.model), n};
             if (l.dof != n)
               throw py::value_error("limits are for " + std::to_string(l.dof) + " joints, the arm has " +
                                     std::to_string(n));
             const std::pair<const char*, const py::object*> vectors[] = {
                 {"qd_max", &qd_max}, {"q_min", &q_min}, {"q_max", &q_max}, {"stop_damping", &stop_damping}};
             for (const auto& [name, obj] : vectors)
               if (!obj->is_none()) set_vector(l, name, *obj);
             const std::pair<const char*, std::optional<double>> scalars[] = {
                 {"torque_rate_max", torque_rate_max},
                 {"force_transient", force_transient},
                 {"force_quasi_static", force_quasi_static},
                 {"quasi_static_time", quasi_static_time},
                 {"stale_time", stale_time},
                 {"ft_stale_time", ft_stale_time},
                 {"stop_time", stop_time},
                 {"overrun_time", overrun_time},
             };
             for (const auto& [name, value] : scalars)
               if (value) set_scalar(l, name, *value);
             return SafetySupervisor(arm.model, l.limits, dt);
           }),
           py::arg("arm"), py::arg("dt"), py::arg("limits") = py::none(), py::kw_only(), py::arg("qd_max") = py::none(),
           py::arg("q_min") = py::none(), py::arg("q_max") = py::none(), py::arg("torque_rate_max") = py::none(),
           py::arg("force_transient") = py::none(), py::arg("force_quasi_static") = py::none(),
           py::arg("quasi_static_time") = py::none(), py::arg("stale_time") = py::none(),
           py::arg("ft_stale_time") = py::none(), py::arg("stop_damping") = py::none(),
           py::arg("stop_time") = py::none(), py::arg("overrun_time") = py::none(),
           "dt [s]: the control period. limits: a SafetyLimits (default: SafetyLimits(arm)); the\n"
           "keywords override its fields (units as in SafetyLimits). Invalid limits raise ValueError.")
      .def(
          "check",
          [](SafetySupervisor& s, const py::handle& q, const py::handle& qd, const py::handle& tau,
             const py::handle& F_ext_WT, const std::vector<std::string>& external, cv::Int feedback_age, cv::Int sensor_age) {
            // Non-finite values are the supervisor's business here: only shapes and ages are enforced.
            if (feedback_age < 0)
              throw py::value_error("feedback_age must be >= 0 (ticks since the drive feedback arrived), got " +
                                    std::to_string(feedback_age));
            const int n = static_cast<int>(s.torque().size());
            const VectorXq qv = cv::vector<VectorXq>(q, n, "q", true), qdv = cv::vector<VectorXq>(qd, n, "qd", true),
                           tv = cv::vector<VectorXq>(tau, n, "tau", true);
            const Vector6d F =
                F_ext_WT.is_none() ? Vector6d::Zero() : cv::vector<Vector6d>(F_ext_WT, 6, "F_ext_WT", true);
            return cv::to_numpy(s.check(qv, qdv, tv, F, bits_of(external), feedback_age, sensor_age));
          },
          py::arg("q"), py::arg("qd"), py::arg("tau"), py::arg("F_ext_WT") = py::none(),
          py::arg("external") = std::vector<std::string>{}, py::arg("feedback_age") = 0, py::arg("sensor_age") = 0,
          "One tick: the torque (dof,) [N m] that may be sent, from q, qd, tau (dof,) and the\n"
          "measured wrench F_ext_WT (6,) [N; N m] in W (None: zero). external: names of faults the\n"
          "bus or loop reports ('heartbeat_lost', 'emergency', 'drive_fault', 'master_stale',\n"
          "'overrun', 'node_state', 'stop_requested'). feedback_age, sensor_age: ticks since the\n"
          "drive feedback and the newest wrist F/T frames arrived (0: this tick; sensor_age < 0:\n"
          "no F/T sensor, never stale).")
      .def("reset", &SafetySupervisor::reset,
           "Re-enable after a stop, clearing the latched faults and the events; False while a\n"
           "stopping fault is active.")
      .def(
          "set_reference",
          [](SafetySupervisor& s, const py::handle& tau) {
            s.set_reference(cv::vector<VectorXq>(tau, static_cast<int>(s.torque().size()), "tau"));
          },
          py::arg("tau"), "The torque (dof,) [N m] the rate limit starts from (brakes holding it).")
      .def_property_readonly("state", [](const SafetySupervisor& s) { return cv::state_name(s.state()); })
      .def_property_readonly("latched", [](const SafetySupervisor& s) { return names(s.latched()); })
      .def_property_readonly("active", [](const SafetySupervisor& s) { return names(s.active()); })
      .def_property_readonly(
          "limits", [](const SafetySupervisor& s) { return Limits{s.limits(), static_cast<int>(s.torque().size())}; },
          "A copy of the limits in use (SafetyLimits).")
      .def_property_readonly(
          "events",
          [](const SafetySupervisor& s) {
            std::vector<py::dict> out;
            for (int k = 0; k < s.event_count(); ++k) out.push_back(cv::event_dict(s.event(k), s.dt()));
            return out;
          },
          "The first latch of each stopping fault since construction or reset(), in latch order: dicts\n"
          "{'fault': name, 'tick': check() call from 0, 'time': tick * dt [s], 'joint': index or None,\n"
          "'value': measured, 'limit': bound crossed}.")
      .def_property_readonly("ticks", &SafetySupervisor::ticks, "check() calls since construction.")
      .def_property_readonly("dt", &SafetySupervisor::dt, "[s] the control period.")
      .def_property_readonly("stale_ticks", &SafetySupervisor::stale_ticks,
                             "Drive feedback older than this many ticks is 'feedback_stale'.")
      .def_property_readonly("ft_stale_ticks", &SafetySupervisor::ft_stale_ticks,
                             "F/T frames older than this many ticks are 'ft_stale'.")
      .def_property_readonly("stop_ticks", &SafetySupervisor::stop_ticks,
                             "Ticks of a controlled stop before 'disabled'.")
      .def_property_readonly("stop_elapsed", &SafetySupervisor::stop_elapsed, "[s] in the current stop.");
}
