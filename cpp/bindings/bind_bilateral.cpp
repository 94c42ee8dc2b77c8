// Bindings of the bilateral loop in C++ (telesar.bilateral.session.run, engine "cpp"): one
// side's controller, the simulated operator and the loop, all private (telesar.bilateral.
// cpp_loop builds them from the Python session's parts).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>
#include <string>
#include <vector>

#include "arm.hpp"
#include "bilateral_rollout.hpp"
#include "convert.hpp"
#include "swivel_geometry.hpp"

namespace py = pybind11;
namespace cv = telesar::py_convert;
using namespace telesar;
using namespace telesar::sim;

namespace {

// A copy of a float64 array of exactly `size` entries (ValueError naming it otherwise).
std::vector<double> table(const py::handle& obj, py::ssize_t size, const char* name) {
  const cv::Array a = cv::as_array(obj, name);
  if (a.size() != size)
    throw py::value_error(std::string(name) + " must have " + std::to_string(size) + " entries, got " +
                          std::to_string(a.size()));
  cv::check_finite(a, name);
  return std::vector<double>(a.data(), a.data() + a.size());
}

// The simulated operator with the tables it reads (owned here).
struct Operator {
  std::vector<double> x, v, swivel, noise;
  std::unique_ptr<SimulatedOperator> op;
};

Operator make_operator(const cv::Geometry& geometry, const cv::Arm& site, const py::dict& s, const py::handle& x,
                       const py::handle& v, const py::handle& swivel, const py::handle& noise, const py::dict& state) {
  OperatorSettings o;
  o.dt = s["dt"].cast<double>(), o.period = s["period"].cast<double>();
  o.K = s["K"].cast<double>(), o.B = s["B"].cast<double>();
  o.K_rot = s["K_rot"].cast<double>(), o.B_rot = s["B_rot"].cast<double>();
  o.hand_weight = cv::vector<Vector3d>(s["hand_weight"], 3, "hand_weight");
  o.gravity = cv::vector<Vector3d>(s["gravity"], 3, "gravity");
  o.bias = cv::vector<Vector3d>(s["bias"], 3, "bias");
  o.X0 = cv::pose(s["X0"], "X0"), o.X_operator_world = cv::pose(s["X_operator_world"], "X_operator_world");
  Operator out;
  const py::ssize_t n = cv::as_array(x, "x").size();
  out.x = table(x, n, "x"), out.v = table(v, n, "v"), out.swivel = table(swivel, n, "swivel");
  const cv::Array a = cv::as_array(noise, "noise");
  if (a.ndim() != 2 || a.shape(1) != 3) throw py::value_error("noise must be (samples, 3)");
  out.noise = table(noise, a.size(), "noise");
  OperatorTables t{out.x.data(),         out.v.data(),     out.swivel.data(),
                   static_cast<long>(n), out.noise.data(), static_cast<long>(a.shape(0))};
  OperatorState st;
  st.tick = state["tick"].cast<long>();
  st.q = geometry.q(state["q"], "q");
  const py::list X_site = state["X_site"];
  if (X_site.size() != 3) throw py::value_error("X_site must hold 3 poses (ticks k, k-1, k-2)");
  for (int i = 0; i < 3; ++i) st.X_site[static_cast<size_t>(i)] = cv::pose(X_site[i], "X_site");
  st.sampled_at = state["sampled_at"].cast<double>();
  st.reading = cv::vector<Vector3d>(state["reading"], 3, "reading");
  out.op = std::make_unique<SimulatedOperator>(geometry.g, site.model, o, t, st);
  return out;
}

BilateralSide make_side(const cv::Arm& model, const WristSensor& sensor, ImpedanceController* controller,
                        const py::dict& s, const py::object& ports, PassiveReference* reference, WaveSide* wave) {
  if (controller && !controller->has_wrist_sensor())
    throw py::value_error("the impedance side's controller has no wrist sensor: call set_wrist_sensor");
  BilateralSideSettings b;
  const int n = model.model.dof();
  b.reflects = s["reflects"].cast<bool>(), b.force_scale = s["force_scale"].cast<double>();
  b.friction = cv::vector<VectorXq>(s["friction"], n, "friction");
  b.friction_speed = s["friction_speed"].cast<double>();
  b.twist_gain = cv::vector<Vector6d>(s["twist_gain"], 6, "twist_gain");
  b.wrench_gain = s["wrench_gain"].cast<double>();
  b.wave_K = cv::vector<Eigen::Vector2d>(s["wave_K"], 2, "wave_K");
  b.wave_B = cv::vector<Eigen::Vector2d>(s["wave_B"], 2, "wave_B");
  BilateralMethod m;
  if (!ports.is_none()) {
    const py::tuple p = ports;
    if (p.size() != 2) throw py::value_error("ports must be (translation, rotation)");
    m.port_v = &p[0].cast<PassivityPort&>(), m.port_w = &p[1].cast<PassivityPort&>();
  }
  m.reference = reference, m.wave = wave;
  return BilateralSide(model.model, sensor, controller, b, m);
}

double* rows(const py::dict& out, const char* key, py::ssize_t size) {
  const py::handle obj = out[key];
  if (!cv::Array::check_(obj)) throw py::value_error(std::string(key) + " must be a float64 C-contiguous array");
  auto a = py::reinterpret_borrow<py::array_t<double>>(obj);
  if (a.size() < size || !a.writeable()) throw py::value_error(std::string(key) + " is too small or read-only");
  return a.mutable_data();
}

}  // namespace

void bind_bilateral(py::module_& m) {
  py::class_<BilateralSide>(m, "_BilateralSide", "Private: one side's controller of the C++ bilateral loop.")
      .def(py::init(&make_side), py::arg("model"), py::arg("sensor"), py::arg("controller").none(true),
           py::arg("settings"), py::arg("ports").none(true), py::arg("reference").none(true),
           py::arg("wave").none(true), py::keep_alive<1, 4>(), py::keep_alive<1, 6>(), py::keep_alive<1, 7>(),
           py::keep_alive<1, 8>())
      .def_property_readonly("dof", &BilateralSide::dof)
      .def_property_readonly(
          "F_measured", [](const BilateralSide& s) { return cv::to_numpy(s.F_measured()); },
          "(6,) [N; N m] the wrench the last tick measured (the packet's)");
  py::class_<Operator>(m, "_SimulatedOperator", "Private: the operator on the handle, for the C++ bilateral loop.")
      .def(py::init(&make_operator), py::arg("geometry"), py::arg("site"), py::arg("settings"), py::arg("x"),
           py::arg("v"), py::arg("swivel"), py::arg("noise"), py::arg("state"))
      .def_property_readonly(
          "reading", [](const Operator& o) { return cv::to_numpy(o.op->reading()); },
          "(3,) [m/s^2] the accelerometer's held reading");
  m.def(
      "_run_bilateral",
      [](MujocoRollout& master, MujocoRollout& slave, BilateralSide& master_side, BilateralSide& slave_side,
         ControlTick& master_tick, ControlTick& slave_tick, Operator& op, TeleopTick& teleop, const cv::Geometry& slave_geometry, Channel& to_slave, Channel& to_master,
         const py::handle& X_start, long ticks, int contact_body, const py::handle& cfrc_ext, const py::dict& out) {
        if (ticks < 0) throw py::value_error("ticks must be >= 0");
        BilateralParts p{&master,           &slave,
                         &master_side,      &slave_side,
                         &master_tick,      &slave_tick,
                         op.op.get(),       &teleop,
                         &slave_geometry.g, &to_slave,
                         &to_master,        cv::pose(X_start, "X_start"),
                         nullptr,           contact_body};
        if (contact_body >= 0) {
          const cv::Array a = cv::as_array(cfrc_ext, "cfrc_ext");
          if (!cv::Array::check_(cfrc_ext) || a.size() < 6 * (contact_body + 1))
            throw py::value_error("cfrc_ext must be the slave mjData's own (nbody, 6) view, the body within it");
          p.cfrc_ext = a.data();
        }
        BilateralOutputs o;
        o.xm = rows(out, "xm", 3 * ticks), o.xs = rows(out, "xs", 3 * ticks), o.fh = rows(out, "fh", 3 * ticks);
        o.fe = rows(out, "fe", 3 * ticks), o.xi = rows(out, "xi", 3 * ticks);
        o.operator_swivel = rows(out, "operator", ticks), o.estimated_swivel = rows(out, "estimated", ticks);
        o.slave_swivel = rows(out, "slave", ticks);
        py::gil_scoped_release release;
        return run_bilateral(p, ticks, o);
      },
      py::arg("master"), py::arg("slave"), py::arg("master_side"), py::arg("slave_side"), py::arg("master_tick"),
      py::arg("slave_tick"), py::arg("operator"),
      py::arg("teleop"), py::arg("slave_geometry"), py::arg("to_slave"), py::arg("to_master"), py::arg("X_start"),
      py::arg("ticks"), py::arg("contact_body"), py::arg("cfrc_ext").none(true), py::arg("out"),
      "Private: the bilateral loop in C++ for `ticks` periods; rows into `out` (telesar.bilateral.cpp_loop).");
}
