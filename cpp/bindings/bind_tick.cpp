// Bindings of the one control tick (ControlTick) and the gravity-compensation controller.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "arm.hpp"
#include "command.hpp"
#include "convert.hpp"
#include "faults.hpp"
#include "telesar/control_tick.hpp"

namespace py = pybind11;
namespace cv = telesar::py_convert;
using cv::Arm;
using telesar::ControlTick;
using telesar::GravityCompensation;
using telesar::GravityStep;
using telesar::ImpedanceController;
using telesar::ImpedanceTarget;
using telesar::SafetySupervisor;
using telesar::TickResult;
using telesar::Vector6d;
using telesar::VectorXq;

namespace tick_binding {

py::array_t<bool> bits(std::uint32_t mask, int n) {
  py::array_t<bool> out(n);
  for (int i = 0; i < n; ++i) out.mutable_data()[i] = (mask >> i) & 1u;
  return out;
}

// The torque to send, or None: brake.
py::object result(const TickResult& r) { return r.brake ? py::object(py::none()) : py::object(cv::to_numpy(r.tau)); }

void check_ages(int feedback_age) {
  if (feedback_age < 0)
    throw py::value_error("feedback_age must be >= 0 (ticks since the drive feedback arrived), got " +
                          std::to_string(feedback_age));
}

// The reading's arrays: shapes enforced, non-finite values left to the tick (its supervisor).
struct Reading {
  VectorXq q, qd;
  Vector6d wrench_S;
};
Reading reading(const ControlTick& t, const py::handle& q, const py::handle& qd, const py::handle& wrench_S) {
  const int n = t.supervisor().model().dof();
  return {cv::vector<VectorXq>(q, n, "q", true), cv::vector<VectorXq>(qd, n, "qd", true),
          cv::vector<Vector6d>(wrench_S, 6, "wrench_S", true)};
}

void bind_gravity(py::module_& m) {
  py::class_<GravityStep>(m, "GravityStep", "What one gravity-compensation tick computed (a copy).")
      .def_property_readonly("tau", [](const GravityStep& s) { return cv::to_numpy(s.tau); }, "(dof,) [N m]")
      .def_property_readonly(
          "F_ext_WT", [](const GravityStep& s) { return cv::to_numpy(s.F_ext_WT); },
          "(6,) [N; N m about the tool] in W: the measured external wrench (zero without a sensor)")
      .def_property_readonly(
          "saturated", [](const GravityStep& s) { return bits(s.saturated, static_cast<int>(s.tau.size())); },
          "(dof,) bool: clamped to the torque limit")
      .def_readonly("finite", &GravityStep::finite);

  py::class_<GravityCompensation>(m, "GravityCompensation",
                                  "Hand guiding: gravity torques less joint damping, clamped to the torque limits;\n"
                                  "the wrist sensor's external wrench (hand removed) for the supervisor.")
      .def(py::init([](const Arm& arm, double damping) { return GravityCompensation(arm.model, damping); }),
           py::arg("arm"), py::arg("damping"), "damping [N m s/rad]: finite and >= 0 (ValueError otherwise).")
      .def("set_wrist_sensor", &GravityCompensation::set_wrist_sensor, py::arg("sensor"))
      .def_property_readonly("has_wrist_sensor", &GravityCompensation::has_wrist_sensor)
      .def_property_readonly("damping", &GravityCompensation::damping, "[N m s/rad]")
      .def_property_readonly("last", [](const GravityCompensation& c) { return c.last(); })
      .def(
          "step_from_sensor",
          [](GravityCompensation& c, const py::handle& q, const py::handle& qd, const py::handle& wrench_S) {
            const int n = c.model().dof();
            const VectorXq qv = cv::vector<VectorXq>(q, n, "q"), qdv = cv::vector<VectorXq>(qd, n, "qd");
            return cv::to_numpy(c.step_from_sensor(qv, qdv, cv::vector<Vector6d>(wrench_S, 6, "wrench_S")).tau);
          },
          py::arg("q"), py::arg("qd"), py::arg("wrench_S"),
          "tau (dof,) [N m] from q, qd (dof,) and the raw wrist reading wrench_S (6,) [N; N m].");
}

void bind_result(py::module_& m) {
  py::class_<TickResult>(m, "TickResult", "What one ControlTick decided (a copy).")
      .def_property_readonly(
          "tau", [](const TickResult& r) { return cv::to_numpy(r.tau); },
          "(dof,) [N m] the supervisor's torque (finite, within the limits; not sent when brake)")
      .def_readonly("brake", &TickResult::brake, "The supervisor is disabled: the arm is braked.")
      .def_property_readonly(
          "F_ext_WT", [](const TickResult& r) { return cv::to_numpy(r.F_ext_WT); },
          "(6,) [N; N m] in W: the wrench the supervisor checked (NaN for a non-finite reading)")
      .def_readonly("reading_finite", &TickResult::reading_finite)
      .def_readonly("command_finite", &TickResult::command_finite);
}

}  // namespace tick_binding

void bind_control_tick(py::module_& m) {
  using namespace tick_binding;
  bind_gravity(m);
  bind_result(m);
  py::class_<ControlTick>(m, "ControlTick",
                          "One control tick, the same in every loop: the reading -> the controller -> the\n"
                          "SafetySupervisor -> the torque to send, or None: brake the arm (the supervisor is\n"
                          "disabled; zero torque is never sent into an enabled drive). A non-finite reading\n"
                          "never reaches the controller. The first tick's rate limit starts from the gravity\n"
                          "torque at the first finite reading unless the supervisor has a reference. The\n"
                          "controller and supervisor are referenced (kept alive), not copied.")
      .def(py::init<ImpedanceController&, SafetySupervisor&>(), py::arg("controller"), py::arg("supervisor"),
           py::keep_alive<1, 2>(), py::keep_alive<1, 3>())
      .def(py::init<GravityCompensation&, SafetySupervisor&>(), py::arg("controller"), py::arg("supervisor"),
           py::keep_alive<1, 2>(), py::keep_alive<1, 3>())
      .def(py::init<SafetySupervisor&>(), py::arg("supervisor"), py::keep_alive<1, 2>(),
           "No controller: supervise() only (a torque computed elsewhere).")
      .def(
          "step",
          [](ControlTick& t, const py::handle& q, const py::handle& qd, const py::handle& wrench_S,
             const py::handle& X_WT0, const py::handle& V_WT0, const py::handle& A_WT0, double q_joint0,
             double qd_joint0, const std::vector<std::string>& external, cv::Int feedback_age, cv::Int sensor_age) {
            if (!t.impedance() && !t.gravity()) throw py::value_error("this ControlTick has no controller: supervise()");
            if (t.impedance() && X_WT0.is_none()) throw py::value_error("impedance control needs the target X_WT0");
            check_ages(feedback_age);
            const Reading r = reading(t, q, qd, wrench_S);
            const ImpedanceTarget target =
                X_WT0.is_none() ? ImpedanceTarget{}
                                : cv::target(X_WT0, V_WT0, A_WT0, q_joint0, qd_joint0, py::none());
            return result(t.step(r.q, r.qd, r.wrench_S, target, cv::bits_of(external), feedback_age, sensor_age));
          },
          py::arg("q"), py::arg("qd"), py::arg("wrench_S"), py::arg("X_WT0") = py::none(),
          py::arg("V_WT0") = py::none(), py::arg("A_WT0") = py::none(), py::arg("q_joint0") = 0.0,
          py::arg("qd_joint0") = 0.0, py::kw_only(), py::arg("external") = std::vector<std::string>{},
          py::arg("feedback_age") = 0, py::arg("sensor_age") = 0,
          "One tick from the reading q, qd (dof,) [rad, rad/s], wrench_S (6,) [N; N m] (sensor axes)\n"
          "towards the target (as ImpedanceController.step_from_sensor; ignored by gravity\n"
          "compensation). external: fault names from the bus or loop; feedback_age, sensor_age as\n"
          "in SafetySupervisor.check. Returns the torque (dof,) [N m] to send, or None: brake.")
      .def(
          "supervise",
          [](ControlTick& t, const py::handle& q, const py::handle& qd, const py::handle& tau,
             const py::handle& F_ext_WT, const std::vector<std::string>& external, cv::Int feedback_age, cv::Int sensor_age) {
            check_ages(feedback_age);
            const int n = t.supervisor().model().dof();
            const VectorXq qv = cv::vector<VectorXq>(q, n, "q", true), qdv = cv::vector<VectorXq>(qd, n, "qd", true),
                           tv = cv::vector<VectorXq>(tau, n, "tau", true);
            const Vector6d F = cv::vector<Vector6d>(F_ext_WT, 6, "F_ext_WT", true);
            return result(t.supervise(qv, qdv, tv, F, cv::bits_of(external), feedback_age, sensor_age));
          },
          py::arg("q"), py::arg("qd"), py::arg("tau"), py::arg("F_ext_WT"), py::kw_only(),
          py::arg("external") = std::vector<std::string>{}, py::arg("feedback_age") = 0, py::arg("sensor_age") = 0,
          "The tick's second half for a torque tau (dof,) [N m] computed elsewhere, with the\n"
          "wrench F_ext_WT (6,) [N; N m] (W) it measured: the torque to send, or None: brake.")
      .def(
          "restart",
          [](ControlTick& t, const py::handle& q, const py::handle& qd, const py::handle& wrench_S,
             const std::vector<std::string>& external, cv::Int feedback_age, cv::Int sensor_age) {
            check_ages(feedback_age);
            const Reading r = reading(t, q, qd, wrench_S);
            return t.restart(r.q, r.qd, r.wrench_S, cv::bits_of(external), feedback_age, sensor_age);
          },
          py::arg("q"), py::arg("qd"), py::arg("wrench_S"), py::kw_only(),
          py::arg("external") = std::vector<std::string>{}, py::arg("feedback_age") = 0, py::arg("sensor_age") = 0,
          "After a stop, the arm enabled again: the reading checked, the supervisor reset if it\n"
          "shows no fault, the rate limit started from the gravity torque at q. False while a\n"
          "stopping fault is active (nothing reset); True at once if there was no stop.")
      .def(
          "set_reference",
          [](ControlTick& t, const py::handle& tau) {
            t.set_reference(cv::vector<VectorXq>(tau, t.supervisor().model().dof(), "tau"));
          },
          py::arg("tau"), "The torque (dof,) [N m] the rate limit starts from (the brakes holding it).")
      .def_property_readonly("last", [](const ControlTick& t) { return t.last(); })
      .def("summary", &cv::safety_summary,
           "What the supervisor did: {state, latched (fault names), events (the first latch of\n"
           "each, as SafetySupervisor.events), rate_limited_ticks, clamped_ticks}.")
      .def_property_readonly("ticks", &ControlTick::ticks, "step() and supervise() calls since construction.")
      .def_property_readonly("rate_limited_ticks", &ControlTick::rate_limited_ticks,
                             "Ticks whose command the supervisor rate-limited (torque_rate_max).")
      .def_property_readonly("clamped_ticks", &ControlTick::clamped_ticks,
                             "Ticks whose command the supervisor clamped to the torque limits.");
}
