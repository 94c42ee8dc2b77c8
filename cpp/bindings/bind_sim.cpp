// Bindings of the simulated hand and the C++ MuJoCo rollout (telesar.sim uses them).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

#include "convert.hpp"
#include "mujoco_rollout.hpp"
#include "telesar/so3.hpp"

namespace py = pybind11;
namespace cv = telesar::py_convert;
using telesar::Vector3d;
using telesar::sim::MujocoPlant;
using telesar::sim::MujocoRollout;
using telesar::sim::PushingHand;
using telesar::sim::SensorModel;
using telesar::VectorXq;

namespace {

// The target of a C++ run: the pose X_WT0 (4, 4), checked as ImpedanceController.step does.
telesar::ImpedanceTarget target_pose(const py::handle& X_WT0) {
  telesar::ImpedanceTarget target;
  target.X_WT0 = cv::pose(X_WT0, "X_WT0");
  if (!telesar::is_rotation(target.X_WT0.R)) throw py::value_error("X_WT0 must hold a rotation matrix");
  return target;
}

const char* phase_name(PushingHand::Phase p) {
  switch (p) {
    case PushingHand::Phase::kPushing: return "pushing";
    case PushingHand::Phase::kHolding: return "holding";
    default: return "released";
  }
}

std::string type_name(const py::handle& obj) { return py::str(py::type::of(obj).attr("__name__")); }

// The buffer of obj, a float64 C-contiguous numpy array of exactly `size` entries (the caller keeps
// obj alive): TypeError if obj is not one, ValueError if its size differs or it is read-only.
double* buffer(const py::handle& obj, py::ssize_t size, const std::string& name, bool writeable = true) {
  if (!py::isinstance<py::array>(obj)) throw py::type_error(name + " must be a numpy.ndarray, got " + type_name(obj));
  py::array a = py::reinterpret_borrow<py::array>(obj);
  if (!a.dtype().is(py::dtype::of<double>()) || !(a.flags() & py::array::c_style))
    throw py::type_error(name + " must be a float64 C-contiguous array, got dtype " +
                         py::str(a.dtype()).cast<std::string>());
  if (a.size() != size)
    throw py::value_error(name + " must have " + std::to_string(size) + " entries, got " + std::to_string(a.size()));
  if (writeable && !a.writeable()) throw py::value_error(name + " must be writeable");
  return static_cast<double*>(a.mutable_data());
}

// index in [0, end) or ValueError naming it.
int index(int value, int end, const char* name, const char* bound) {
  if (value < 0 || value >= end)
    throw py::value_error(std::string(name) + " must be in [0, " + bound + " = " + std::to_string(end) + "), got " +
                          std::to_string(value));
  return value;
}

// TypeError naming the argument unless obj is a mujoco.<type>.
void check_mujoco(const py::object& obj, const char* type, const char* name) {
  if (!py::isinstance(obj, py::module_::import("mujoco").attr(type)))
    throw py::type_error(std::string(name) + " must be a mujoco." + type + ", got " + type_name(obj));
}

template <class F>
F function(const py::dict& table, const char* name) {
  const py::object address = table[name];
  return address.is_none() ? nullptr : reinterpret_cast<F>(address.cast<std::uintptr_t>());
}

// The rollout on mjData `data` of mjModel `model`, every argument checked: the function table and
// the views come from the mujoco package itself (telesar.sim.rollout), never from the caller.
std::unique_ptr<MujocoRollout> make_rollout(const py::object& model, const py::object& data, const py::handle& noise,
                                            cv::Int substeps, cv::Int tool_site, cv::Int hand_body, cv::Int force_adr, cv::Int torque_adr,
                                            SensorModel& sensors, const py::handle& brakes) {
  check_mujoco(model, "MjModel", "model");
  check_mujoco(data, "MjData", "data");
  if (!data.attr("model").attr("_address").equal(model.attr("_address")))
    throw py::value_error("data must be an mjData of model");
  const int nv = model.attr("nv").cast<int>(), nbody = model.attr("nbody").cast<int>();
  const int nsite = model.attr("nsite").cast<int>(), nsensor = model.attr("nsensordata").cast<int>();
  if (model.attr("nq").cast<int>() != nv || model.attr("nu").cast<int>() != nv)
    throw py::value_error("model must have one hinge joint and one motor per dof (nq = nv = nu)");
  if (substeps < 1) throw py::value_error("substeps must be >= 1, got " + std::to_string(substeps));
  if (force_adr < 0 || torque_adr < 0 || force_adr + 3 > nsensor || torque_adr + 3 > nsensor)
    throw py::value_error("force_adr and torque_adr must address 3 entries of sensordata (" + std::to_string(nsensor) +
                          "), got " + std::to_string(force_adr) + " and " + std::to_string(torque_adr));
  if (!py::isinstance<py::array>(noise) || py::reinterpret_borrow<py::array>(noise).ndim() != 2 ||
      py::reinterpret_borrow<py::array>(noise).shape(1) != 6 || py::reinterpret_borrow<py::array>(noise).shape(0) < 1)
    throw py::value_error("noise must be a numpy array of shape (ticks >= 1, 6)");
  const py::dict fn = py::module_::import("telesar.sim.rollout").attr("_functions_for")(model);
  telesar::sim::MujocoFunctions mj;
  mj.forward = function<decltype(mj.forward)>(fn, "forward");
  mj.jac_site = function<decltype(mj.jac_site)>(fn, "jac_site");
  mj.forward_skip = function<decltype(mj.forward_skip)>(fn, "forward_skip");
  mj.integrate = function<decltype(mj.integrate)>(fn, "integrate");
  mj.runge_kutta = function<decltype(mj.runge_kutta)>(fn, "runge_kutta");
  mj.stage_vel = fn["stage_vel"].cast<int>();
  MujocoPlant p;
  p.model = reinterpret_cast<const void*>(model.attr("_address").cast<std::uintptr_t>());
  p.data = reinterpret_cast<void*>(data.attr("_address").cast<std::uintptr_t>());
  p.nv = nv, p.timestep = model.attr("opt").attr("timestep").cast<double>(), p.substeps = substeps;
  p.tool_site = index(tool_site, nsite, "tool_site", "nsite");
  p.hand_body = index(hand_body, nbody, "hand_body", "nbody");
  p.force_adr = force_adr, p.torque_adr = torque_adr;
  p.qpos = buffer(data.attr("qpos"), nv, "data.qpos");
  p.qvel = buffer(data.attr("qvel"), nv, "data.qvel");
  p.qacc = buffer(data.attr("qacc"), nv, "data.qacc");
  p.ctrl = buffer(data.attr("ctrl"), nv, "data.ctrl");
  p.actuator_force = buffer(data.attr("actuator_force"), nv, "data.actuator_force");
  p.xfrc_applied = buffer(data.attr("xfrc_applied"), 6 * nbody, "data.xfrc_applied");
  p.xipos = buffer(data.attr("xipos"), 3 * nbody, "data.xipos");
  p.site_xpos = buffer(data.attr("site_xpos"), 3 * nsite, "data.site_xpos");
  p.site_xmat = buffer(data.attr("site_xmat"), 9 * nsite, "data.site_xmat");
  p.sensordata = buffer(data.attr("sensordata"), nsensor, "data.sensordata");
  const py::ssize_t rows = py::reinterpret_borrow<py::array>(noise).shape(0);
  p.noise = buffer(noise, 6 * rows, "noise", false);
  p.noise_rows = static_cast<long>(rows);
  // The brakes: the model's arrays, and their rows with every brake gripping (MujocoArm.brake_rows).
  p.dof_frictionloss = buffer(model.attr("dof_frictionloss"), nv, "model.dof_frictionloss");
  p.dof_solref = buffer(model.attr("dof_solref"), MujocoPlant::kSolref * nv, "model.dof_solref");
  p.dof_solimp = buffer(model.attr("dof_solimp"), MujocoPlant::kSolimp * nv, "model.dof_solimp");
  const double* engaged = buffer(brakes, MujocoPlant::kBrakeRow * nv, "brakes", false);
  p.brakes_engaged.assign(engaged, engaged + MujocoPlant::kBrakeRow * nv);
  return std::make_unique<MujocoRollout>(mj, p, sensors, data.attr("time").cast<double>());
}

// RuntimeError if r is running (its state is the loop's until it returns).
const MujocoRollout& idle(const MujocoRollout& r, const char* what) {
  if (const char* running = r.running())
    throw std::runtime_error(std::string(what) + " is not readable while the C++ loop runs " + running +
                             ": read snapshot() meanwhile");
  return r;
}

}  // namespace

void bind_sim(py::module_& m) {
  py::class_<PushingHand>(m, "PushingHand", "A simulated hand: pushes the tool, holds it, lets go (Fig. 4).")
      .def(py::init([](const py::handle& axis, const py::handle& p_rest, double distance, double speed, double hold) {
             return PushingHand(cv::vector<Vector3d>(axis, 3, "axis", true),
                                cv::vector<Vector3d>(p_rest, 3, "p_rest", true), distance, speed, hold);
           }),
           py::arg("axis"), py::arg("p_rest"), py::arg("distance") = 0.03, py::arg("speed") = 0.05,
           py::arg("hold") = 1.0,
           "axis (3,) in W: the push direction (normalised); p_rest (3,) [m]: the tool's rest\n"
           "position the distance [m] is measured from; speed [m/s]; hold [s]. ValueError on bad\n"
           "values.")
      .def(
          "force",
          [](PushingHand& h, double t, const py::handle& p, const py::handle& v) {
            return cv::to_numpy(h.force(t, cv::vector<Vector3d>(p, 3, "p_tool"), cv::vector<Vector3d>(v, 3, "v_tool")));
          },
          py::arg("t"), py::arg("p_tool"), py::arg("v_tool"),
          "(3,) [N] force on the tool at time t [s], tool position (3,) [m], velocity (3,) [m/s].")
      .def_property_readonly("axis", [](const PushingHand& h) { return cv::to_numpy(h.axis()); })
      .def_property_readonly("p_rest", [](const PushingHand& h) { return cv::to_numpy(h.p_rest()); })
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
      .def(py::init([](cv::Int dof, cv::Int counts, bool from_encoders, double alpha, cv::Int delay, double dt) {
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

  py::class_<MujocoRollout>(m, "_MujocoRollout",
                            "Private: the closed loop in C++ on one mjData (use telesar.sim.rollout).")
      .def(py::init(&make_rollout), py::arg("model"), py::arg("data"), py::arg("noise"), py::arg("substeps"),
           py::arg("tool_site"), py::arg("hand_body"), py::arg("force_adr"), py::arg("torque_adr"), py::arg("sensors"),
           py::arg("brakes"), py::keep_alive<1, 2>(), py::keep_alive<1, 3>(), py::keep_alive<1, 4>(), py::keep_alive<1, 10>())
      .def_property_readonly("noise_used", [](const MujocoRollout& r) { return idle(r, "noise_used").noise_used(); })
      .def_property(
          "time", [](const MujocoRollout& r) { return idle(r, "time").time(); },
          [](MujocoRollout& r, double t) {
            idle(r, "time");
            r.set_time(t);
          },
          "[s] the mjData's time as the loop counts it; set it where something else advanced the mjData.")
      .def_property_readonly("running",
                             [](const MujocoRollout& r) -> py::object {
                               if (const char* what = r.running()) return py::str(what);
                               return py::none();
                             })
      .def_property(
          "pace", [](const MujocoRollout& r) { return r.pace(); },
          [](MujocoRollout& r, double factor) {
            idle(r, "pace");
            r.set_pace(factor);  // std::invalid_argument -> ValueError
          },
          "Simulated seconds per wall-clock second of the runs (0: as fast as possible, the default).")
      .def(
          "snapshot",
          [](const MujocoRollout& r) {
            const telesar::sim::RolloutSnapshot s = r.snapshot();
            telesar::Pose X;
            X.R = s.R_WT, X.p = s.p_WT;
            py::dict d;
            d["t"] = s.t, d["ticks"] = s.ticks, d["q"] = cv::to_numpy(s.q), d["qd"] = cv::to_numpy(s.qd);
            d["X_WT"] = cv::to_numpy_2d(cv::homogeneous(X));
            return d;
          },
          "{t [s], ticks, q (nv,) [rad], qd (nv,) [rad/s], X_WT (4, 4)}: the state at the last tick's read.")
      .def(
          "run_until",
          [](MujocoRollout& r, telesar::ControlTick& c, const py::handle& X_WT0, double t_end) {
            const telesar::ImpedanceTarget target = target_pose(X_WT0);
            py::gil_scoped_release release;
            return r.run_until(c, target, t_end);
          },
          py::arg("tick"), py::arg("X_WT0"), py::arg("t_end"))
      .def(
          "push",
          [](MujocoRollout& r, telesar::ControlTick& c, const py::handle& X_WT0, PushingHand& hand,
             double record, double timeout) {
            const telesar::ImpedanceTarget target = target_pose(X_WT0);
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
          py::arg("tick"), py::arg("X_WT0"), py::arg("hand"), py::arg("record"), py::arg("timeout"))
      .def_property_readonly(
          "braked", [](const MujocoRollout& r) { return idle(r, "braked").braked(); },
          "The supervisor braked the arm in a run (its brakes grip from then on).");
}
