// Bindings of the impedance controller and the wrist force/torque sensor.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>

#include "arm.hpp"
#include "command.hpp"
#include "convert.hpp"
#include "telesar/impedance.hpp"
#include "telesar/kinematics.hpp"
#include "telesar/so3.hpp"
#include "telesar/wrist_sensor.hpp"

namespace py = pybind11;
namespace cv = telesar::py_convert;
using cv::Arm;
using telesar::ImpedanceController;
using telesar::ImpedanceGains;
using telesar::ImpedanceStep;
using telesar::ImpedanceTarget;
using telesar::Matrix3d;
using telesar::Redundancy;
using telesar::Vector6d;
using telesar::VectorXq;
using telesar::WristSensor;

namespace {

// A 3 x 3 gain from a scalar (times I), a (3,) diagonal or a (3, 3) matrix.
Matrix3d gain(const py::handle& obj, const char* name) {
  const cv::Array a = cv::as_array(obj, name);
  cv::check_finite(a, name);
  if (a.ndim() == 0) return a.data()[0] * Matrix3d::Identity();
  if (a.ndim() == 1 && a.shape(0) == 3) return cv::vector<telesar::Vector3d>(obj, 3, name).asDiagonal();
  if (a.ndim() == 2) return cv::matrix<Matrix3d>(obj, 3, 3, name);
  throw py::value_error(std::string(name) + " must be a scalar, shape (3,) or shape (3, 3), got " + cv::shape_str(a));
}

py::array_t<bool> saturated(const ImpedanceStep& s, int n) {
  py::array_t<bool> out(n);
  for (int i = 0; i < n; ++i) out.mutable_data()[i] = (s.saturated >> i) & 1u;
  return out;
}

void bind_sensor(py::module_& m) {
  py::class_<WristSensor>(m, "WristSensor", "A wrist force/torque sensor and the rigid hand beyond it.")
      .def(py::init<>())
      .def_property(
          "X_BS", [](const WristSensor& s) { return cv::homogeneous(s.X_BS); },
          [](WristSensor& s, const py::handle& T) { s.X_BS = cv::pose(T, "X_BS"); },
          "(4, 4) sensor frame in the tool link's body frame")
      .def_property(
          "hand_mass", [](const WristSensor& s) { return s.hand_mass; },
          [](WristSensor& s, const py::handle& v) { s.hand_mass = cv::scalar(v, "hand_mass"); },
          "[kg] mass beyond the sensor")
      .def_property(
          "hand_com_S", [](const WristSensor& s) { return cv::to_numpy(s.hand_com_S); },
          [](WristSensor& s, const py::handle& v) { s.hand_com_S = cv::vector<telesar::Vector3d>(v, 3, "hand_com_S"); },
          "(3,) [m] its com in the sensor frame")
      .def_property(
          "hand_I_com_S", [](const WristSensor& s) { return cv::to_numpy_2d(s.hand_I_com_S); },
          [](WristSensor& s, const py::handle& v) { s.hand_I_com_S = cv::matrix<Matrix3d>(v, 3, 3, "hand_I_com_S"); },
          "(3, 3) [kg m^2] its inertia about the com")
      .def(
          "external_wrench",
          [](const WristSensor& s, Arm& a, const py::handle& q, const py::handle& qd, const py::handle& qdd,
             const py::handle& wrench) {
            telesar::check_wrist_sensor(s);
            const VectorXq qv = a.q(q), qdv = a.q(qd, "qd"), qddv = a.q(qdd, "qdd");
            const Vector6d w = cv::vector<Vector6d>(wrench, 6, "wrench_S");
            telesar::forward_kinematics(a.model, a.data, qv);
            return cv::to_numpy(telesar::estimate_external_wrench(a.model, s, a.data, qdv, qddv, w));
          },
          py::arg("arm"), py::arg("q"), py::arg("qd"), py::arg("qdd"), py::arg("wrench_S"),
          "F_ext_WT (6,) [N; N m about the tool] in W on the tool, from wrench_S (6,) [f; t] in S\n"
          "with the hand's weight and inertia (at joint accelerations qdd) removed.");
}

void bind_impedance(py::module_& m) {
  // Redundancy(value) from an int: only the enumerators' values (pybind11's own
  // constructor would make any int an enum the controller cannot handle).
  py::enum_<Redundancy>(m, "Redundancy")
      .value("JOINT_PD", Redundancy::kJointPd)
      .value("PSEUDO_INVERSE", Redundancy::kPseudoInverse)
      .def(py::init([](cv::Int given) {
             const int value = given;
             if (value != static_cast<int>(Redundancy::kJointPd) &&
                 value != static_cast<int>(Redundancy::kPseudoInverse))
               throw py::value_error("Redundancy value must be 0 (JOINT_PD) or 1 (PSEUDO_INVERSE), got " +
                                     std::to_string(value));
             return static_cast<Redundancy>(value);
           }),
           py::arg("value"), py::prepend());

  py::class_<ImpedanceStep>(m, "ImpedanceStep", "What one control tick computed (a copy).")
      .def_property_readonly("tau", [](const ImpedanceStep& s) { return cv::to_numpy(s.tau); })
      .def_property_readonly("tau_request", [](const ImpedanceStep& s) { return cv::to_numpy(s.tau_request); })
      .def_property_readonly("qdd_star", [](const ImpedanceStep& s) { return cv::to_numpy(s.qdd_star); })
      .def_property_readonly("xdd_star", [](const ImpedanceStep& s) { return cv::to_numpy(s.xdd_star); })
      .def_property_readonly(
          "error_WT", [](const ImpedanceStep& s) { return cv::to_numpy(s.error_WT); },
          "e = [p_WT - p_WT0; rotation vector of R_WT R_WT0^T] (6,) [m; rad]")
      .def_property_readonly(
          "V_WT", [](const ImpedanceStep& s) { return cv::to_numpy(s.V_WT); },
          "measured tool twist J qd (6,) [m/s; rad/s] in W")
      .def_property_readonly(
          "F_ext_WT", [](const ImpedanceStep& s) { return cv::to_numpy(s.F_ext_WT); },
          "external wrench used (6,) [N; N m about the tool] in W, on the tool")
      .def_property_readonly("tau_disturbance", [](const ImpedanceStep& s) { return cv::to_numpy(s.tau_disturbance); })
      .def_property_readonly("saturated",
                             [](const ImpedanceStep& s) { return saturated(s, static_cast<int>(s.tau.size())); })
      .def_readonly("sigma_min", &ImpedanceStep::sigma_min)
      .def_readonly("damping", &ImpedanceStep::damping)
      .def_readonly("finite", &ImpedanceStep::finite);

  py::class_<ImpedanceController>(m, "ImpedanceController")
      .def(py::init([](const Arm& arm, Redundancy redundancy, cv::Int joint, double threshold, double max_damping) {
             if (redundancy != Redundancy::kJointPd && redundancy != Redundancy::kPseudoInverse)
               throw py::value_error("redundancy must be Redundancy.JOINT_PD or Redundancy.PSEUDO_INVERSE");
             return ImpedanceController(arm.model, redundancy, joint, threshold, max_damping);
           }),
           py::arg("arm"), py::arg("redundancy"), py::arg("joint"), py::arg("singular_threshold") = 0.02,
           py::arg("max_damping") = 0.05)
      .def(
          "set_impedance",
          [](ImpedanceController& c, const py::handle& Md, const py::handle& Bd, const py::handle& Kd,
             const py::handle& Md_rot, const py::handle& Bd_rot, const py::handle& Kd_rot) {
            ImpedanceGains g = c.gains();
            if (!Md.is_none()) g.Md = gain(Md, "Md");
            if (!Bd.is_none()) g.Bd = gain(Bd, "Bd");
            if (!Kd.is_none()) g.Kd = gain(Kd, "Kd");
            if (!Md_rot.is_none()) g.Md_rot = gain(Md_rot, "Md_rot");
            if (!Bd_rot.is_none()) g.Bd_rot = gain(Bd_rot, "Bd_rot");
            if (!Kd_rot.is_none()) g.Kd_rot = gain(Kd_rot, "Kd_rot");
            c.set_gains(g);
          },
          py::arg("Md") = py::none(), py::arg("Bd") = py::none(), py::arg("Kd") = py::none(),
          py::arg("Md_rot") = py::none(), py::arg("Bd_rot") = py::none(), py::arg("Kd_rot") = py::none())
      .def_property_readonly("Md", [](const ImpedanceController& c) { return c.gains().Md; })
      .def_property_readonly("Bd", [](const ImpedanceController& c) { return c.gains().Bd; })
      .def_property_readonly("Kd", [](const ImpedanceController& c) { return c.gains().Kd; })
      .def_property_readonly("Md_rot", [](const ImpedanceController& c) { return c.gains().Md_rot; })
      .def_property_readonly("Bd_rot", [](const ImpedanceController& c) { return c.gains().Bd_rot; })
      .def_property_readonly("Kd_rot", [](const ImpedanceController& c) { return c.gains().Kd_rot; })
      .def("set_joint_pd", &ImpedanceController::set_joint_pd, py::arg("kp"), py::arg("kd"))
      .def_property_readonly("joint_pd", [](const ImpedanceController& c) { return py::make_tuple(c.kp(), c.kd()); })
      .def_property_readonly("redundancy", &ImpedanceController::redundancy)
      .def("set_redundancy", &ImpedanceController::set_redundancy, py::arg("redundancy"),
           "Switches the redundancy resolution (the PD joint stays the constructor's); ValueError,\n"
           "unchanged, for JOINT_PD on a controller built without a PD joint.")
      .def_property_readonly("joint", &ImpedanceController::joint)
      .def_property_readonly("singular_threshold", [](const ImpedanceController& c) { return c.inverse().threshold(); })
      .def_property_readonly("max_damping", [](const ImpedanceController& c) { return c.inverse().max_damping(); })
      .def(
          "set_disturbance_observer",
          [](ImpedanceController& c, double gain, double dt, cv::Int torque_delay) {
            c.set_disturbance_observer(gain, dt, torque_delay);
          },
          py::arg("gain"), py::arg("dt"),
           py::arg("torque_delay") = 0,
           "Compensate friction and model errors with a momentum observer of bandwidth gain [1/s];\n"
           "dt [s]: control period; torque_delay: ticks by which readings lag the torque sent.")
      .def(
          "set_disturbance_limits",
          [](ImpedanceController& c, const py::handle& limit) {
            c.set_disturbance_limits(cv::vector<VectorXq>(limit, c.model().dof(), "limit"));
          },
          py::arg("limit"), "Per-joint bound [N m] of the observer's compensation.")
      .def("disable_disturbance_observer", &ImpedanceController::disable_disturbance_observer)
      .def_property_readonly("has_disturbance_observer", &ImpedanceController::has_disturbance_observer)
      .def_property_readonly("disturbance_limits",
                             [](const ImpedanceController& c) { return cv::to_numpy(c.disturbance_limits()); })
      .def("set_wrist_sensor", &ImpedanceController::set_wrist_sensor, py::arg("sensor"))
      .def_property_readonly("has_wrist_sensor", &ImpedanceController::has_wrist_sensor)
      .def_property_readonly("last", [](const ImpedanceController& c) { return c.last(); })
      .def(
          "step",
          [](ImpedanceController& c, const py::handle& q, const py::handle& qd, const py::handle& F_ext_WT,
             const py::handle& X_WT0, const py::handle& V_WT0, const py::handle& A_WT0, double q_joint0,
             double qd_joint0, const py::handle& F_WT0) {
            const int n = c.model().dof();
            const VectorXq qv = cv::vector<VectorXq>(q, n, "q"), qdv = cv::vector<VectorXq>(qd, n, "qd");
            const Vector6d F = F_ext_WT.is_none() ? Vector6d::Zero() : cv::vector<Vector6d>(F_ext_WT, 6, "F_ext_WT");
            return cv::to_numpy(c.step(qv, qdv, F, cv::target(X_WT0, V_WT0, A_WT0, q_joint0, qd_joint0, F_WT0)).tau);
          },
          py::arg("q"), py::arg("qd"), py::arg("F_ext_WT"), py::arg("X_WT0"), py::arg("V_WT0") = py::none(),
          py::arg("A_WT0") = py::none(), py::arg("q_joint0") = 0.0, py::arg("qd_joint0") = 0.0,
          py::arg("F_WT0") = py::none(),
          "One tick: tau (dof,) [N m] from q, qd (dof,) [rad, rad/s], the measured wrench\n"
          "F_ext_WT (6,) [N; N m about the tool] in W (None: zero) and the target: pose X_WT0 (4, 4),\n"
          "twist V_WT0 (6,) [m/s; rad/s], acceleration A_WT0 (6,) [m/s^2; rad/s^2] (None: zero),\n"
          "PD-joint q_joint0 [rad], qd_joint0 [rad/s], target wrench F_WT0 (6,) [N; N m] (in eq. (2)\n"
          "only, not on the tool: bilateral control's other arm; None: zero).")
      .def(
          "step_from_sensor",
          [](ImpedanceController& c, const py::handle& q, const py::handle& qd, const py::handle& wrench_S,
             const py::handle& X_WT0, const py::handle& V_WT0, const py::handle& A_WT0, double q_joint0,
             double qd_joint0, const py::handle& F_WT0) {
            if (!c.has_wrist_sensor())
              throw py::value_error("the controller has no wrist sensor: call set_wrist_sensor");
            const int n = c.model().dof();
            const VectorXq qv = cv::vector<VectorXq>(q, n, "q"), qdv = cv::vector<VectorXq>(qd, n, "qd");
            const Vector6d w = cv::vector<Vector6d>(wrench_S, 6, "wrench_S");
            const ImpedanceTarget t = cv::target(X_WT0, V_WT0, A_WT0, q_joint0, qd_joint0, F_WT0);
            return cv::to_numpy(c.step_from_sensor(qv, qdv, w, t).tau);
          },
          py::arg("q"), py::arg("qd"), py::arg("wrench_S"), py::arg("X_WT0"), py::arg("V_WT0") = py::none(),
          py::arg("A_WT0") = py::none(), py::arg("q_joint0") = 0.0, py::arg("qd_joint0") = 0.0,
          py::arg("F_WT0") = py::none(),
          "The tick of step with F_ext_WT estimated from the raw wrist reading wrench_S (6,)\n"
          "[N; N m] in the sensor's axes (the hand's weight and inertia removed).");
}

}  // namespace

void bind_control(py::module_& m) {
  bind_sensor(m);
  bind_impedance(m);
  // The target impedance's defaults, from ImpedanceGains (written nowhere else): the
  // diagonal of each block, [kg, N s/m, N/m, kg m^2, N m s/rad, N m/rad].
  const ImpedanceGains g;
  py::dict defaults;
  defaults["Md"] = g.Md(0, 0), defaults["Bd"] = g.Bd(0, 0), defaults["Kd"] = g.Kd(0, 0);
  defaults["Md_rot"] = g.Md_rot(0, 0), defaults["Bd_rot"] = g.Bd_rot(0, 0), defaults["Kd_rot"] = g.Kd_rot(0, 0);
  m.attr("IMPEDANCE_DEFAULTS") = defaults;
}
