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

  OperatorTables tables() const {
    return {x.data(), v.data(), swivel.data(), static_cast<long>(x.size()), noise.data(),
            static_cast<long>(noise.size() / 3)};
  }
};

OperatorSettings operator_settings(const py::dict& s) {
  OperatorSettings o;
  o.dt = s["dt"].cast<double>(), o.period = s["period"].cast<double>();
  o.K = s["K"].cast<double>(), o.B = s["B"].cast<double>();
  o.K_rot = s["K_rot"].cast<double>(), o.B_rot = s["B_rot"].cast<double>();
  o.hand_weight = cv::vector<Vector3d>(s["hand_weight"], 3, "hand_weight");
  o.gravity = cv::vector<Vector3d>(s["gravity"], 3, "gravity");
  o.bias = cv::vector<Vector3d>(s["bias"], 3, "bias");
  o.X0 = cv::pose(s["X0"], "X0"), o.X_operator_world = cv::pose(s["X_operator_world"], "X_operator_world");
  return o;
}

// The operator before its first tick, following the plan (x, v, swivel per tick) from q0.
std::unique_ptr<Operator> make_operator(const cv::Geometry& geometry, const cv::Arm& site, const py::dict& s,
                                        const py::handle& x, const py::handle& v, const py::handle& swivel,
                                        const py::handle& q0) {
  auto out = std::make_unique<Operator>();
  const py::ssize_t n = cv::as_array(x, "x").size();
  out->x = table(x, n, "x"), out->v = table(v, n, "v"), out->swivel = table(swivel, n, "swivel");
  OperatorState st;
  st.q = geometry.q(q0, "q0");
  out->op = std::make_unique<SimulatedOperator>(geometry.g, site.model, operator_settings(s), out->tables(), st);
  return out;
}

// A copy of `o` for the C++ loop, reading its accelerometer's noise from `noise` (samples, 3).
std::unique_ptr<Operator> with_noise(const Operator& o, const py::handle& noise) {
  const cv::Array a = cv::as_array(noise, "noise");
  if (a.ndim() != 2 || a.shape(1) != 3) throw py::value_error("noise must be (samples, 3)");
  auto out = std::make_unique<Operator>();
  out->x = o.x, out->v = o.v, out->swivel = o.swivel, out->noise = table(noise, a.size(), "noise");
  out->op = std::make_unique<SimulatedOperator>(o.op->with_tables(out->tables()));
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

// A packet (telesar.bilateral.control.Packet: X, V, F, f_elbow, E_in, W, timestamp) as the
// link's sample; received: it was sent (timestamp not None), not the start packet.
LinkSample sample(const py::handle& p, bool& received) {
  LinkSample s;
  s.X = cv::pose(p.attr("X"), "other.X");
  s.V = cv::vector<Vector6d>(p.attr("V"), 6, "other.V");
  s.F = cv::vector<Vector6d>(p.attr("F"), 6, "other.F");
  s.f_elbow = cv::vector<Vector3d>(p.attr("f_elbow"), 3, "other.f_elbow");
  s.E_in = cv::vector<Eigen::Vector2d>(p.attr("E_in"), 2, "other.E_in");
  s.W = cv::vector<Vector6d>(p.attr("W"), 6, "other.W");
  const py::object stamp = p.attr("timestamp");
  received = !stamp.is_none();
  s.timestamp = received ? stamp.cast<double>() : 0.0;
  return s;
}

double* rows(const py::dict& out, const char* key, py::ssize_t size) {
  const py::handle obj = out[key];
  if (!cv::Array::check_(obj)) throw py::value_error(std::string(key) + " must be a float64 C-contiguous array");
  auto a = py::reinterpret_borrow<py::array_t<double>>(obj);
  if (a.size() < size || !a.writeable()) throw py::value_error(std::string(key) + " is too small or read-only");
  return a.mutable_data();
}

void bind_operator(py::module_& m) {
  py::class_<Operator>(m, "SimulatedOperator",
                       "The operator on the master's handle (cpp/sim/simulated_operator.hpp), the one\n"
                       "implementation: telesar.bilateral.operator.SimulatedOperator wraps it.")
      .def(py::init(&make_operator), py::arg("geometry"), py::arg("site"), py::arg("settings"), py::arg("x"),
           py::arg("v"), py::arg("swivel"), py::arg("q0"))
      .def(
          "intended",
          [](const Operator& o, cv::Integer<long> k) {
            telesar::Pose X;
            Vector6d V;
            o.op->intended(k, X, V);
            return py::make_tuple(cv::to_numpy_2d(cv::homogeneous(X)), cv::to_numpy(V));
          },
          py::arg("k"), "The intended handle pose (4, 4) and twist (6,) [m/s; rad/s] at tick k.")
      .def(
          "swivel", [](const Operator& o, cv::Integer<long> k) { return o.op->swivel(k); }, py::arg("k"),
          "[rad] the intended elbow swivel at tick k.")
      .def(
          "wrench",
          [](const Operator& o, cv::Integer<long> k, const py::handle& X, const py::handle& V) {
            return cv::to_numpy(o.op->wrench(k, cv::pose(X, "X_handle"), cv::vector<Vector6d>(V, 6, "V_handle")));
          },
          py::arg("k"), py::arg("X_handle"), py::arg("V_handle"),
          "(6,) [N; N m] the hand's wrench on the handle at tick k (the grasp's less the hand's weight).")
      .def("sample_due", [](const Operator& o, cv::Integer<long> k) { return o.op->sample_due(k); }, py::arg("k"))
      .def(
          "observe",
          [](Operator& o, cv::Integer<long> k, const py::handle& X, const py::handle& noise) {
            return cv::to_numpy(o.op->observe(k, cv::pose(X, "X_handle"), cv::vector<Vector3d>(noise, 3, "noise")));
          },
          py::arg("k"), py::arg("X_handle"), py::arg("noise"),
          "The arm at tick k (the next) with the hand at X_handle (4, 4); the reading (3,) [m/s^2],\n"
          "new (with the noise sample (3,)) when sample_due(k), else held.")
      .def("with_noise", &with_noise, py::arg("noise"), "A copy reading its noise from a (samples, 3) table.")
      .def_property_readonly("reading", [](const Operator& o) { return cv::to_numpy(o.op->reading()); })
      .def_property(
          "q", [](const Operator& o) { return cv::to_numpy(o.op->state().q); },
          [](Operator& o, const py::handle& q) {
            o.op->set_posture(cv::vector<VectorXq>(q, o.op->dof(), "q"));  // ValueError if not finite
          },
          "(dof,) [rad] the arm's posture (set: the next IK's warm start).")
      .def_property_readonly("tick", [](const Operator& o) { return o.op->state().tick; });
  m.def(
      "grasp_wrench",
      [](double K, double B, double K_rot, double B_rot, const py::handle& X_i, const py::handle& V_i,
         const py::handle& X_h, const py::handle& V_h) {
        return cv::to_numpy(grasp_wrench(K, B, K_rot, B_rot, cv::pose(X_i, "X_intended"),
                                         cv::vector<Vector6d>(V_i, 6, "V_intended"), cv::pose(X_h, "X_handle"),
                                         cv::vector<Vector6d>(V_h, 6, "V_handle")));
      },
      py::arg("K"), py::arg("B"), py::arg("K_rot"), py::arg("B_rot"), py::arg("X_intended"), py::arg("V_intended"),
      py::arg("X_handle"), py::arg("V_handle"),
      "(6,) [N; N m about the handle point] the grasp's wrench on the handle, world: a spring K and\n"
      "damper B toward the intended pose and twist, K_rot, B_rot in rotation (the simulated operator's).");
}

}  // namespace

void bind_bilateral(py::module_& m) {
  py::class_<BilateralSide>(m, "BilateralSide",
                            "One side's controller of the bilateral loop (telesar/bilateral_side.hpp): the\n"
                            "one implementation the Python loop (telesar.bilateral.control.Side), the C++ loop\n"
                            "and the host run; its controller, ports, reference and wave side used in place.")
      .def(py::init(&make_side), py::arg("model"), py::arg("sensor"), py::arg("controller").none(true),
           py::arg("settings"), py::arg("ports").none(true), py::arg("reference").none(true),
           py::arg("wave").none(true), py::keep_alive<1, 4>(), py::keep_alive<1, 6>(), py::keep_alive<1, 7>(),
           py::keep_alive<1, 8>())
      .def(
          "torque",
          [](BilateralSide& s, const py::handle& q, const py::handle& qd, const py::handle& wrench_S,
             const py::handle& other, double q_joint0, double qd_joint0, double now) {
            const int n = s.dof();
            bool received = false;
            const LinkSample o = sample(other, received);
            return cv::to_numpy(s.torque(cv::vector<VectorXq>(q, n, "q"), cv::vector<VectorXq>(qd, n, "qd"),
                                         cv::vector<Vector6d>(wrench_S, 6, "wrench_S"), o, received, q_joint0,
                                         qd_joint0, now));
          },
          py::arg("q"), py::arg("qd"), py::arg("wrench_S"), py::arg("other"), py::arg("q_joint0") = 0.0,
          py::arg("qd_joint0") = 0.0, py::arg("now") = 0.0,
          "tau (dof,) [N m] from this side's reading and the other side's last packet `other` (a\n"
          "telesar.bilateral.control.Packet; its timestamp None: the start packet), the PD joint's\n"
          "target q_joint0 [rad], qd_joint0 [rad/s], the tick's time now [s].")
      .def_property_readonly("dof", &BilateralSide::dof)
      .def_property_readonly(
          "F_measured", [](const BilateralSide& s) { return cv::to_numpy(s.F_measured()); },
          "(6,) [N; N m] the wrench the last tick measured (the packet's)")
      .def_property_readonly(
          "E_in", [](const BilateralSide& s) { return cv::to_numpy(s.E_in()); },
          "(2,) [J] the energy its port (TDPA) or its waves put into the link")
      .def_property_readonly(
          "W", [](const BilateralSide& s) { return cv::to_numpy(s.W()); }, "(6,) the integral of the waves it sent");
  bind_operator(m);
  m.def(
      "_run_bilateral",
      [](MujocoRollout& master, MujocoRollout& slave, BilateralSide& master_side, BilateralSide& slave_side,
         ControlTick& master_tick, ControlTick& slave_tick, Operator& op, TeleopTick& teleop, const cv::Geometry& slave_geometry, Channel& to_slave, Channel& to_master,
         const py::handle& X_start, cv::Integer<long> ticks, cv::Int contact_body, const py::handle& cfrc_ext, const py::dict& out) {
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
