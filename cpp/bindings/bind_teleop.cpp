// Bindings of the teleoperation tick (swivel geometry, IK, estimator, mappings,
// filters, blend, TeleopTick) and of its C++ closed loop (telesar.teleop uses them).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>

#include "arm.hpp"
#include "convert.hpp"
#include "swivel_geometry.hpp"
#include "teleop_rollout.hpp"
#include "telesar/teleop.hpp"

namespace py = pybind11;
namespace cv = telesar::py_convert;
using namespace telesar;
using cv::Geometry;

namespace {

// A 4 x 4 pose read as it is (non-finite entries allowed: the estimator holds on them).
Pose raw_pose(const py::handle& obj, const char* name) {
  const cv::Array a = cv::as_array(obj, name);
  if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    throw py::value_error(std::string(name) + " must have shape (4, 4), got " + cv::shape_str(a));
  const double* d = a.data();
  Pose X;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X.R(r, c) = d[4 * r + c];
    X.p[r] = d[4 * r + 3];
  }
  return X;
}

py::array_t<double> pose4(const Pose& X) { return cv::to_numpy_2d(cv::homogeneous(X)); }

py::tuple estimate_tuple(const SwivelEstimate& e) { return py::make_tuple(e.psi, e.weight, e.observable); }

TrackingFilter::Vector channels(const py::handle& obj, const char* name) {
  const cv::Array a = cv::as_array(obj, name);
  if (a.size() < 1 || a.size() > 6) throw py::value_error(std::string(name) + " must have 1 to 6 entries");
  cv::check_finite(a, name);
  TrackingFilter::Vector v(a.size());
  for (py::ssize_t k = 0; k < a.size(); ++k) v[k] = a.data()[k];
  return v;
}

// The buffer of a float64 C-contiguous array of at least `size` entries.
double* out_buffer(const py::dict& d, const char* key, py::ssize_t size) {
  const py::handle obj = d[key];
  if (!cv::Array::check_(obj)) throw py::value_error(std::string(key) + " must be a float64 C-contiguous array");
  auto a = py::reinterpret_borrow<py::array_t<double>>(obj);
  if (a.size() < size) throw py::value_error(std::string(key) + " is too small");
  return a.mutable_data();
}

void bind_geometry(py::module_& m) {
  m.def(
      "swivel_angle",
      [](const Vector3d& S, const Vector3d& E, const Vector3d& W) {
        double observability = 0.0;
        const double psi = swivel_angle(S, E, W, &observability);
        return py::make_tuple(psi, observability);
      },
      py::arg("S"), py::arg("E"), py::arg("W"),
      "(psi [rad], sin of the shoulder-wrist axis's angle to the vertical) of S, E, W (3,) [m].");
  m.def(
      "elbow_on_circle",
      [](const Vector3d& S, const Vector3d& W, double psi, double l_upper, double l_fore) -> py::object {
        Vector3d E;
        if (!elbow_on_circle(S, W, psi, l_upper, l_fore, E)) return py::none();
        return cv::to_numpy(E);
      },
      py::arg("S"), py::arg("W"), py::arg("psi"), py::arg("l_upper"), py::arg("l_fore"),
      "Elbow (3,) [m] at swivel psi [rad]; None where psi is undefined.");
  py::class_<Geometry>(m, "SwivelGeometry", "An arm's hand, elbow and wrist models for the swivel angle.")
      .def(py::init([](const cv::Arm& hand, const cv::Arm& elbow, const cv::Arm& wrist, const py::object& S) {
             if (S.is_none()) return Geometry(SwivelGeometry(hand.model, elbow.model, wrist.model));
             return Geometry(
                 SwivelGeometry(hand.model, elbow.model, wrist.model, cv::vector<Vector3d>(S, 3, "shoulder")));
           }),
           py::arg("hand"), py::arg("elbow"), py::arg("wrist"), py::arg("shoulder") = py::none(),
           "shoulder (3,) [m]: the shoulder centre (on joint 0's axis); None: link 0's frame origin.")
      .def_property_readonly("dof", [](const Geometry& g) { return g.g.dof(); })
      .def_property_readonly("shoulder", [](const Geometry& g) { return cv::to_numpy(g.g.shoulder()); })
      .def_property_readonly("upper_arm_length", [](const Geometry& g) { return g.g.upper_arm_length(); })
      .def_property_readonly("forearm_length", [](const Geometry& g) { return g.g.forearm_length(); })
      .def_property_readonly(
          "wrist_offset", [](const Geometry& g) { return g.g.wrist_offset(); },
          "[m] the wrist centre's largest distance from the hand-side wrist axes (0: spherical).")
      .def_property_readonly("wrist_in_hand", [](const Geometry& g) { return cv::to_numpy(g.g.wrist_in_hand()); })
      .def(
          "wrist_from_hand",
          [](const Geometry& g, const py::handle& X) {
            return cv::to_numpy(g.g.wrist_from_hand(raw_pose(X, "X_hand")));
          },
          py::arg("X_hand"), "(3,) [m] the wrist centre of a hand pose (4, 4).")
      .def(
          "points",
          [](Geometry& g, const py::handle& q) {
            swivel_points(g.g, g.d, g.q(q));
            return py::make_tuple(cv::to_numpy(g.g.shoulder()), cv::to_numpy(g.d.E), cv::to_numpy(g.d.W));
          },
          py::arg("q"), "Shoulder, elbow and wrist centres (3,) [m] at q (dof,) [rad].")
      .def(
          "swivel", [](Geometry& g, const py::handle& q) { return swivel(g.g, g.d, g.q(q)); }, py::arg("q"),
          "psi [rad] at q (dof,) [rad].")
      .def(
          "swivel_gradient",
          [](Geometry& g, const py::handle& q, double h) { return cv::to_numpy(swivel_gradient(g.g, g.d, g.q(q), h)); },
          py::arg("q"), py::arg("h") = 1e-7, "d psi / dq (dof,) at q (dof,) [rad].")
      .def(
          "solve_ik",
          [](Geometry& g, const py::handle& X, double psi, const py::handle& q0, double tolerance, cv::Int iterations) {
            if (iterations < 0 || iterations > 100000) throw py::value_error("iterations must be in [0, 100000]");
            VectorXq q;
            const bool ok =
                solve_swivel_ik(g.g, g.d, raw_pose(X, "X_target"), psi, g.q(q0, "q0"), q, {tolerance, iterations});
            return py::make_tuple(cv::to_numpy(q), ok);
          },
          py::arg("X_target"), py::arg("psi"), py::arg("q0"), py::arg("tolerance") = 1e-10, py::arg("iterations") = 30,
          "(q (dof,) [rad], converged): the hand at X_target (4, 4), swivel psi [rad].");
}

void bind_estimation(py::module_& m) {
  py::class_<SwivelEstimator>(m, "SwivelEstimator", "The operator's swivel from the upper-arm accelerometer.")
      .def(py::init([](const Geometry& g, double min_s, double full_s, double accel, double hz, double psi0) {
             return SwivelEstimator(g.g, {min_s, full_s, accel, hz, psi0});
           }),
           py::arg("geometry"), py::arg("min_sensitivity") = 0.15, py::arg("full_sensitivity") = 0.35,
           py::arg("accel_tolerance") = 1.5, py::arg("filter_hz") = 8.0, py::arg("psi0") = 0.0)
      .def(
          "predicted",
          [](const SwivelEstimator& e, const py::handle& X, double psi) -> py::object {
            Vector3d out;
            if (!e.predicted(raw_pose(X, "X_hand"), psi, out)) return py::none();
            return cv::to_numpy(out);
          },
          py::arg("X_hand"), py::arg("psi"), "Unit (3,) direction of -g in the upper-arm frame; None if undefined.")
      .def(
          "update",
          [](SwivelEstimator& e, const py::handle& X, const py::handle& f, double dt) {
            return estimate_tuple(e.update(raw_pose(X, "X_hand"), cv::vector<Vector3d>(f, 3, "f_S", true), dt));
          },
          py::arg("X_hand"), py::arg("f_S"), py::arg("dt"), "(psi [rad], weight, observable) after one update.")
      .def_property_readonly("psi", [](const SwivelEstimator& e) { return e.last().psi; })
      .def_property_readonly("raw", &SwivelEstimator::raw)
      .def_readonly_static("GRAVITY", &SwivelEstimator::kGravity);

  py::class_<YawMapping>(m, "YawMapping", "Operator's swivel -> the slave's shoulder-yaw target.")
      .def(
          "yaw",
          [](YawMapping& y, double psi, const py::handle& X, const py::handle& q) {
            return y.yaw(psi, cv::pose(X, "X_target"), cv::vector<VectorXq>(q, cv::as_array(q, "q").size(), "q"));
          },
          py::arg("psi"), py::arg("X_target"), py::arg("q"), "Shoulder-yaw target [rad].");
  py::class_<PaperMapping, YawMapping>(m, "PaperMapping", "The paper's one-to-one swivel -> yaw mapping.")
      .def(py::init([](const Geometry& g, cv::Int joint, const py::handle& q_ref, double psi_ref) {
             return PaperMapping(g.g, joint, g.q(q_ref, "q_ref"), psi_ref);
           }),
           py::arg("geometry"), py::arg("joint"), py::arg("q_ref"), py::arg("psi_ref") = 0.0)
      .def_property_readonly("sign", &PaperMapping::sign)
      .def_property_readonly("q_ref", &PaperMapping::q_ref)
      .def_property_readonly("psi_ref", &PaperMapping::psi_ref);
  py::class_<SwivelMapping, YawMapping>(m, "SwivelMapping", "The slave's swivel set to the operator's (IK, limits).")
      .def(py::init([](const Geometry& g, cv::Int joint, double margin, cv::Int bisections, cv::Int iterations, double tolerance) {
             SwivelMappingSettings s;
             s.limit_margin = margin, s.bisections = bisections, s.ik.iterations = iterations,
             s.ik.tolerance = tolerance;
             return SwivelMapping(g.g, joint, s);
           }),
           py::arg("geometry"), py::arg("joint"), py::arg("limit_margin") = 0.05, py::arg("bisections") = 8,
           py::arg("ik_iterations") = 30, py::arg("tolerance") = 1e-10)
      .def_property_readonly("clamped", &SwivelMapping::clamped)
      .def_property_readonly("solution",
                             [](const SwivelMapping& s) -> py::object {
                               if (!s.has_solution()) return py::none();
                               return cv::to_numpy(s.solution());
                             })
      .def_property_readonly("lower", [](const SwivelMapping& s) { return cv::to_numpy(s.lower()); })
      .def_property_readonly("upper", [](const SwivelMapping& s) { return cv::to_numpy(s.upper()); });
}

void bind_tick(py::module_& m) {
  m.def("minimum_jerk", &minimum_jerk, py::arg("s"), "10 s^3 - 15 s^4 + 6 s^5 for s clipped to [0, 1].");
  m.def(
      "slerp_blend",
      [](const py::handle& a, const py::handle& b, double s) {
        return pose4(slerp_blend(cv::pose(a, "X_a"), cv::pose(b, "X_b"), s));
      },
      py::arg("X_a"), py::arg("X_b"), py::arg("s"),
      "Pose (4, 4) s of the way from X_a to X_b (position linear, rotation geodesic).");
  py::class_<TrackingFilter>(m, "TrackingFilter", "Critically damped second-order tracking filter (1 to 6 channels).")
      .def(py::init([](const py::handle& value, double hz, double dt) {
             return TrackingFilter(channels(value, "value"), hz, dt);
           }),
           py::arg("value"), py::arg("hz"), py::arg("dt"))
      .def(
          "update",
          [](TrackingFilter& f, const py::handle& target) {
            const TrackingFilter::Vector v = channels(target, "target");
            if (v.size() != f.size()) throw py::value_error("target has another size than the filter");
            f.update(v);
          },
          py::arg("target"))
      .def_property_readonly("value", [](const TrackingFilter& f) { return cv::to_numpy(f.value()); })
      .def_property_readonly("rate", [](const TrackingFilter& f) { return cv::to_numpy(f.rate()); })
      .def_property_readonly("acceleration", [](const TrackingFilter& f) { return cv::to_numpy(f.acceleration()); })
      .def_property_readonly("w", &TrackingFilter::w)
      .def_property_readonly("dt", &TrackingFilter::dt);
  py::class_<TeleopTick>(m, "TeleopTick", "The slave side of one teleoperation tick (telesar/teleop.hpp).")
      .def(py::init([](double dt, double engage_time, double feedforward_hz, double yaw_filter_hz, double sensor_period,
                       const py::handle& X_start, double yaw_start, const py::handle& X_operator_master,
                       double master_scale, SwivelEstimator& estimator, YawMapping* mapping) {
             TeleopSettings s;
             s.dt = dt, s.engage_time = engage_time, s.feedforward_hz = feedforward_hz;
             s.yaw_filter_hz = yaw_filter_hz, s.sensor_period = sensor_period;
             s.X_start = cv::pose(X_start, "X_start"), s.yaw_start = yaw_start;
             s.X_operator_master = raw_pose(X_operator_master, "X_operator_master"), s.master_scale = master_scale;
             return TeleopTick(s, estimator, mapping);
           }),
           py::arg("dt"), py::arg("engage_time"), py::arg("feedforward_hz"), py::arg("yaw_filter_hz"),
           py::arg("sensor_period"), py::arg("X_start"), py::arg("yaw_start"), py::arg("X_operator_master"),
           py::arg("master_scale"), py::arg("estimator"), py::arg("mapping").none(true), py::keep_alive<1, 11>(),
           py::keep_alive<1, 12>())
      .def("sensor_due", &TeleopTick::sensor_due, py::arg("t"), "True if the tick at t [s] reads the sensor.")
      .def("disengage", &TeleopTick::disengage,
           "The master was lost: the next tick engages again, blending from the target as it is now.")
      .def_property_readonly("engaged", &TeleopTick::engaged,
                             "Whether a tick engaged the master (the blend runs from that tick's time).")
      .def(
          "tick",
          [](TeleopTick& tt, double t, const py::handle& X_M, const py::handle& f_S, const py::handle& q) {
            const Vector3d f = f_S.is_none() ? Vector3d::Zero() : cv::vector<Vector3d>(f_S, 3, "f_S", true);
            const TeleopCommand& c =
                tt.tick(t, raw_pose(X_M, "X_M"), f, cv::vector<VectorXq>(q, cv::as_array(q, "q").size(), "q"));
            return py::make_tuple(pose4(c.target.X_WT0), cv::to_numpy(c.target.V_WT0), cv::to_numpy(c.target.A_WT0),
                                  c.target.q_joint0, c.target.qd_joint0, c.estimate.psi, c.sensed);
          },
          py::arg("t"), py::arg("X_M"), py::arg("f_S"), py::arg("q_measured"),
          "(X_WT0 (4, 4), V_WT0 (6,), A_WT0 (6,), yaw [rad], yaw rate [rad/s], estimated psi [rad], sensed).");
}

void bind_run(py::module_& m) {
  m.def(
      "run_teleop",
      [](sim::MujocoRollout& loop, telesar::ControlTick& control, TeleopTick& teleop, const Geometry& slave,
         const py::handle& site_xmat, double end, const py::handle& q0, const py::handle& X_M, const py::handle& f_S,
         const py::dict& out) {
        const int n = slave.g.dof();
        const cv::Array xm = cv::as_array(X_M, "X_M"), fs = cv::as_array(f_S, "f_S");
        const cv::Array xmat = cv::as_array(site_xmat, "site_xmat");
        if (xm.ndim() != 3 || xm.shape(1) != 4 || xm.shape(2) != 4) throw py::value_error("X_M must be (ticks, 4, 4)");
        if (fs.ndim() != 2 || fs.shape(1) != 3) throw py::value_error("f_S must be (samples, 3)");
        if (xmat.size() < 9 * (loop.plant().tool_site + 1)) throw py::value_error("site_xmat is too small");
        if (!cv::Array::check_(site_xmat)) throw py::value_error("site_xmat must be the mjData's own view");
        sim::TeleopInputs in{xm.data(), static_cast<long>(xm.shape(0)), fs.data(), static_cast<long>(fs.shape(0))};
        const py::ssize_t rows = xm.shape(0);
        sim::TeleopOutputs o;
        o.t = out_buffer(out, "t", rows), o.target = out_buffer(out, "target", 3 * rows);
        o.slave = out_buffer(out, "slave", 3 * rows), o.slave_R = out_buffer(out, "slave_R", 9 * rows);
        o.estimated_swivel = out_buffer(out, "estimated_swivel", rows);
        o.slave_swivel = out_buffer(out, "slave_swivel", rows), o.yaw_target = out_buffer(out, "yaw_target", rows);
        o.tau = out_buffer(out, "tau", n * rows), o.q = out_buffer(out, "q", n * rows);
        const VectorXq q_start = cv::vector<VectorXq>(q0, n, "q0");
        sim::TeleopRunResult r;
        {
          py::gil_scoped_release release;
          r = sim::run_teleop(loop, control, teleop, slave.g, xmat.data(), end, q_start, in, o);
        }
        py::dict d;
        d["ticks"] = r.ticks, d["samples_used"] = r.samples_used, d["saturated_ticks"] = r.saturated_ticks;
        return d;
      },
      py::arg("rollout"), py::arg("tick"), py::arg("teleop"), py::arg("slave"), py::arg("site_xmat"),
      py::arg("end"), py::arg("q0"), py::arg("X_M"), py::arg("f_S"), py::arg("out"),
      "The teleoperation loop in C++ while the time < end [s]; rows into `out` (see rollout.teleop).");
}

}  // namespace

void bind_teleop(py::module_& m) {
  bind_geometry(m);
  bind_estimation(m);
  bind_tick(m);
  bind_run(m);
  // The teleop tick's defaults, from TeleopSettings (written nowhere else): the engagement's
  // blend [s], the target's feed-forward filter [Hz], the shoulder-yaw filter [Hz].
  const telesar::TeleopSettings settings;
  py::dict defaults;
  defaults["engage_time"] = settings.engage_time;
  defaults["feedforward_hz"] = settings.feedforward_hz;
  defaults["yaw_filter_hz"] = settings.yaw_filter_hz;
  m.attr("TELEOP_DEFAULTS") = defaults;
}
