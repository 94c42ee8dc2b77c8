// Bindings of the simulated hand and the C++ MuJoCo rollout (telesar.sim uses them).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cmath>
#include <cstdint>

#include "convert.hpp"
#include "mujoco_rollout.hpp"

namespace py = pybind11;
namespace cv = telesar::py_convert;
using telesar::Vector3d;
using telesar::sim::MujocoPlant;
using telesar::sim::MujocoRollout;
using telesar::sim::PushingHand;
using telesar::sim::SensorModel;
using telesar::VectorXq;

namespace {

const char* phase_name(PushingHand::Phase p) {
  switch (p) {
    case PushingHand::Phase::kPushing: return "pushing";
    case PushingHand::Phase::kHolding: return "holding";
    default: return "released";
  }
}

// The buffer of a float64 C-contiguous numpy array of exactly `size` entries.
double* buffer(const py::handle& obj, py::ssize_t size, const char* name) {
  if (!cv::Array::check_(obj)) throw py::value_error(std::string(name) + " must be a float64 C-contiguous array");
  py::array_t<double> a = py::reinterpret_borrow<py::array_t<double>>(obj);
  if (a.size() != size) throw py::value_error(std::string(name) + " has the wrong size");
  return a.mutable_data();
}

}  // namespace

void bind_sim(py::module_& m) {
  py::class_<PushingHand>(m, "PushingHand", "A simulated hand: pushes the tool, holds it, lets go (Fig. 4).")
      .def(py::init([](const py::handle& axis, const py::handle& x0, double distance, double speed, double hold) {
             return PushingHand(cv::vector<Vector3d>(axis, 3, "axis", true), cv::vector<Vector3d>(x0, 3, "x0", true),
                                distance, speed, hold);
           }),
           py::arg("axis"), py::arg("x0"), py::arg("distance") = 0.03, py::arg("speed") = 0.05,
           py::arg("hold") = 1.0)
      .def(
          "force",
          [](PushingHand& h, double t, const py::handle& p, const py::handle& v) {
            return cv::to_numpy(h.force(t, cv::vector<Vector3d>(p, 3, "p_tool"), cv::vector<Vector3d>(v, 3, "v_tool")));
          },
          py::arg("t"), py::arg("p_tool"), py::arg("v_tool"),
          "(3,) [N] force on the tool at time t [s], tool position (3,) [m], velocity (3,) [m/s].")
      .def_property_readonly("axis", [](const PushingHand& h) { return cv::to_numpy(h.axis()); })
      .def_property_readonly("x0", [](const PushingHand& h) { return cv::to_numpy(h.x0()); })
      .def_property_readonly("distance", &PushingHand::distance)
      .def_property_readonly("speed", &PushingHand::speed)
      .def_property_readonly("hold", &PushingHand::hold)
      .def_property_readonly("phase", [](const PushingHand& h) { return phase_name(h.phase()); })
      .def_property_readonly("release_time",
                             [](const PushingHand& h) -> py::object {
                               if (!h.released()) return py::none();
                               return py::float_(h.release_time());
                             })
      .def_readonly_static("STIFFNESS", &PushingHand::kStiffness)
      .def_readonly_static("DAMPING", &PushingHand::kDamping);

  py::class_<SensorModel>(m, "SensorModel", "Encoders, velocity filter, F/T noise and delay of the simulated arm.")
      .def(py::init([](int dof, int counts, bool from_encoders, double alpha, int delay, double dt) {
             telesar::sim::SensorSettings s;
             s.dof = dof, s.encoder_counts_per_rev = counts, s.velocity_from_encoders = from_encoders;
             s.velocity_alpha = alpha, s.delay_ticks = delay, s.dt = dt;
             return SensorModel(s);
           }),
           py::arg("dof"), py::arg("encoder_counts_per_rev"), py::arg("velocity_from_encoders"),
           py::arg("velocity_alpha"), py::arg("delay_ticks"), py::arg("dt"))
      .def(
          "reset",
          [](SensorModel& sm, const py::handle& q, const py::handle& qd) {
            const int n = sm.settings().dof;
            sm.reset(cv::vector<VectorXq>(q, n, "q"), cv::vector<VectorXq>(qd, n, "qd"));
          },
          py::arg("q"), py::arg("qd"), "Starts over from the true state q, qd (dof,).")
      .def(
          "sense",
          [](SensorModel& sm, double t, const py::handle& q, const py::handle& qd, const py::handle& wrench,
             const py::handle& noise, const py::handle& tau) {
            const int n = sm.settings().dof;
            const telesar::sim::SensorReading& r =
                // A diverged plant's NaN passes through: the loop's supervisor handles it.
                sm.sense(t, cv::vector<VectorXq>(q, n, "q", true), cv::vector<VectorXq>(qd, n, "qd", true),
                         cv::vector<telesar::Vector6d>(wrench, 6, "wrench_S", true),
                         cv::vector<telesar::Vector6d>(noise, 6, "noise"), cv::vector<VectorXq>(tau, n, "tau", true));
            return py::make_tuple(r.t, cv::to_numpy(r.q), cv::to_numpy(r.qd), cv::to_numpy(r.wrench_S),
                                  cv::to_numpy(r.tau));
          },
          py::arg("t"), py::arg("q"), py::arg("qd"), py::arg("wrench_S"), py::arg("noise"), py::arg("tau"),
          "(t, q, qd, wrench_S, tau) delay_ticks old, after a reading of the true state now.");

  py::class_<MujocoRollout>(m, "MujocoRollout", "The closed loop in C++ on one MuJoCo mjData (see telesar.sim.rollout).")
      .def(py::init([](const py::dict& fn, std::uintptr_t model, std::uintptr_t data, const py::dict& views, int nv,
                       double timestep, int substeps, int tool_site, int hand_body, int force_adr, int torque_adr,
                       SensorModel& sensors, double time) {
             telesar::sim::MujocoFunctions mj;
             mj.step = reinterpret_cast<decltype(mj.step)>(fn["step"].cast<std::uintptr_t>());
             mj.forward = reinterpret_cast<decltype(mj.forward)>(fn["forward"].cast<std::uintptr_t>());
             mj.jac_site = reinterpret_cast<decltype(mj.jac_site)>(fn["jac_site"].cast<std::uintptr_t>());
             if (fn.contains("forward_skip") && fn.contains("integrate") && !fn["integrate"].is_none()) {
               mj.forward_skip = reinterpret_cast<decltype(mj.forward_skip)>(fn["forward_skip"].cast<std::uintptr_t>());
               mj.integrate = reinterpret_cast<decltype(mj.integrate)>(fn["integrate"].cast<std::uintptr_t>());
               mj.stage_vel = fn["stage_vel"].cast<int>();
             }
             MujocoPlant p;
             p.model = reinterpret_cast<const void*>(model);
             p.data = reinterpret_cast<void*>(data);
             p.nv = nv, p.timestep = timestep, p.substeps = substeps, p.tool_site = tool_site;
             p.hand_body = hand_body, p.force_adr = force_adr, p.torque_adr = torque_adr;
             p.qpos = buffer(views["qpos"], nv, "qpos");
             p.qvel = buffer(views["qvel"], nv, "qvel");
             p.ctrl = buffer(views["ctrl"], nv, "ctrl");
             const py::ssize_t nbody = py::reinterpret_borrow<py::array>(views["xipos"]).shape(0);
             const py::ssize_t nsite = py::reinterpret_borrow<py::array>(views["site_xpos"]).shape(0);
             const py::ssize_t nsensor = py::reinterpret_borrow<py::array>(views["sensordata"]).size();
             if (hand_body < 0 || hand_body >= nbody || tool_site < 0 || tool_site >= nsite || force_adr < 0 ||
                 torque_adr < 0 || force_adr + 3 > nsensor || torque_adr + 3 > nsensor)
               throw py::value_error("MujocoRollout: an index is out of range of the mjData");
             p.xfrc_applied = buffer(views["xfrc_applied"], 6 * nbody, "xfrc_applied");
             p.xipos = buffer(views["xipos"], 3 * nbody, "xipos");
             p.site_xpos = buffer(views["site_xpos"], 3 * nsite, "site_xpos");
             p.sensordata = buffer(views["sensordata"], nsensor, "sensordata");
             p.actuator_force = buffer(views["actuator_force"], nv, "actuator_force");
             const py::ssize_t noise_size = py::reinterpret_borrow<py::array>(views["noise"]).size();
             if (noise_size % 6 != 0) throw py::value_error("noise must have shape (n, 6)");
             p.noise = buffer(views["noise"], noise_size, "noise");
             p.noise_rows = static_cast<long>(noise_size / 6);
             return MujocoRollout(mj, p, sensors, time);
           }),
           py::arg("functions"), py::arg("model"), py::arg("data"), py::arg("views"), py::arg("nv"),
           py::arg("timestep"), py::arg("substeps"), py::arg("tool_site"), py::arg("hand_body"),
           py::arg("force_adr"), py::arg("torque_adr"), py::arg("sensors"), py::arg("time"),
           py::keep_alive<1, 5>(), py::keep_alive<1, 13>())
      .def_property_readonly("noise_used", &MujocoRollout::noise_used)
      .def_property_readonly("time", &MujocoRollout::time)
      .def(
          "run_until",
          [](MujocoRollout& r, telesar::ImpedanceController& c, const py::handle& x0, double t_end) {
            telesar::ImpedanceTarget target;
            target.X_WT0 = cv::pose(x0, "x0");
            py::gil_scoped_release release;
            return r.run_until(c, target, t_end);
          },
          py::arg("controller"), py::arg("x0"), py::arg("t_end"))
      .def(
          "push",
          [](MujocoRollout& r, telesar::ImpedanceController& c, const py::handle& x0, PushingHand& hand,
             double record, double timeout) {
            telesar::ImpedanceTarget target;
            target.X_WT0 = cv::pose(x0, "x0");
            telesar::sim::PushRecord out;
            {
              py::gil_scoped_release release;
              out = r.push(c, target, hand, record, timeout);
            }
            py::array_t<double> t(static_cast<py::ssize_t>(out.t.size()));
            py::array_t<double> p({static_cast<py::ssize_t>(out.t.size()), py::ssize_t{3}});
            for (size_t i = 0; i < out.t.size(); ++i) {
              t.mutable_at(i) = out.t[i];
              for (int k = 0; k < 3; ++k) p.mutable_at(i, k) = out.p_WT[i][k];
            }
            py::dict d;
            d["t"] = t, d["p_tool"] = p, d["v0"] = out.v0, d["ticks"] = out.ticks;
            d["saturated_ticks"] = out.saturated_ticks, d["timed_out"] = out.timed_out;
            return d;
          },
          py::arg("controller"), py::arg("x0"), py::arg("hand"), py::arg("record"), py::arg("timeout"));
}
