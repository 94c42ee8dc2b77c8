// Bindings of the live closed loop (cpp/sim/live_run): telesar.sim.live.LiveRun uses them.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"
#include "convert.hpp"
#include "faults.hpp"
#include "live_run.hpp"
#include "records.hpp"

namespace py = pybind11;
namespace cv = telesar::py_convert;
using telesar::ImpedanceController;
using telesar::sim::LiveChannel;
using telesar::sim::LiveCommand;
using telesar::sim::LiveRecord;
using telesar::sim::LiveState;

namespace {

// The channel and a controller copy that validates gains before they are posted.
struct PyLive {
  std::unique_ptr<LiveChannel> channel;
  std::unique_ptr<ImpedanceController> validator;
  int dof = 0, nbody = 0;
};

double finite(const py::object& obj, const char* name, double low) {
  const double v = cv::scalar(obj, name);
  if (!(std::isfinite(v) && v >= low))
    throw py::value_error(std::string(name) + " must be finite and >= " + std::to_string(low));
  return v;
}

// The records since the last call as columns (first axis: records).
py::dict pop_records(PyLive& live) {
  auto& ring = live.channel->records();
  cv::Columns<LiveRecord> c(ring);
  c.column("t", [](const LiveRecord& r) { return r.t; });
  c.column("serial", [](const LiveRecord& r) { return r.serial; });
  c.rows("p_WT", [](const LiveRecord& r) { return r.p_WT; }, 3);
  c.rows("p_WT0", [](const LiveRecord& r) { return r.p_WT0; }, 3);
  c.rows("p_theory", [](const LiveRecord& r) { return r.p_theory; }, 3);
  c.rows("v_WT", [](const LiveRecord& r) { return r.v_WT; }, 3);
  c.rows("F_ext_WT", [](const LiveRecord& r) { return r.F_ext_WT; }, 6);
  c.rows("Md", [](const LiveRecord& r) { return r.Md; }, 3);
  c.rows("Bd", [](const LiveRecord& r) { return r.Bd; }, 3);
  c.rows("Kd", [](const LiveRecord& r) { return r.Kd; }, 3);
  c.rows("q", [](const LiveRecord& r) { return r.q; }, live.dof);
  c.rows("qd", [](const LiveRecord& r) { return r.qd; }, live.dof);
  c.rows("tau", [](const LiveRecord& r) { return r.tau; }, live.dof);
  c.column("redundancy", [](const LiveRecord& r) { return r.redundancy; });
  c.column("observer", [](const LiveRecord& r) { return r.observer; });
  c.column("saturated", [](const LiveRecord& r) { return r.saturated; });
  c.column("state", [](const LiveRecord& r) { return r.state; });
  c.column("active", [](const LiveRecord& r) { return r.active; });
  c.column("latched", [](const LiveRecord& r) { return r.latched; });
  c.dict()["dropped"] = ring.drops();
  return c.dict();
}

py::dict state_dict(const LiveState& s) {
  py::dict d;
  d["t"] = s.t, d["ticks"] = s.ticks, d["waiting"] = s.waiting, d["serial"] = s.serial;
  d["gains_refused"] = s.gains_refused;
  d["q"] = cv::to_numpy(s.q), d["qd"] = cv::to_numpy(s.qd), d["tau"] = cv::to_numpy(s.tau);
  d["X_WT"] = cv::to_numpy_2d(cv::homogeneous(s.X_WT)), d["X_WT0"] = cv::to_numpy_2d(cv::homogeneous(s.X_WT0));
  d["F_ext_WT"] = cv::to_numpy(s.F_ext_WT), d["error_WT"] = cv::to_numpy(s.error_WT);
  d["p_theory"] = cv::to_numpy(s.p_theory);
  py::dict g;
  g["Md"] = cv::to_numpy_2d(s.gains.Md), g["Bd"] = cv::to_numpy_2d(s.gains.Bd), g["Kd"] = cv::to_numpy_2d(s.gains.Kd);
  g["Md_rot"] = cv::to_numpy_2d(s.gains.Md_rot), g["Bd_rot"] = cv::to_numpy_2d(s.gains.Bd_rot);
  g["Kd_rot"] = cv::to_numpy_2d(s.gains.Kd_rot);
  d["gains"] = g, d["redundancy"] = s.redundancy, d["observer"] = s.observer, d["saturated"] = s.saturated;
  d["state"] = cv::state_name(static_cast<telesar::SafetyState>(s.state));
  d["active"] = cv::names(s.active), d["latched"] = cv::names(s.latched);
  return d;
}

}  // namespace

void bind_live(py::module_& m) {
  py::class_<PyLive>(m, "_LiveChannel", "Commands to and state from a live C++ run (telesar.sim.LiveRun).")
      .def(py::init([](const ImpedanceController& controller, const py::handle& X_WT0, cv::Int nbody, cv::Int ring_capacity) {
             if (nbody < 1) throw py::value_error("nbody must be >= 1");
             if (ring_capacity < 2) throw py::value_error("ring_capacity must be >= 2");
             LiveCommand first;
             cv::update_target(first.target, py::reinterpret_borrow<py::object>(X_WT0), py::none(), py::none(),
                               py::none(), py::none());
             first.gains = controller.gains();
             first.redundancy = controller.redundancy();
             first.until = std::numeric_limits<double>::infinity();
             auto live = std::make_unique<PyLive>();
             live->dof = controller.model().dof(), live->nbody = nbody;
             live->validator = std::make_unique<ImpedanceController>(controller);
             live->channel = std::make_unique<LiveChannel>(first, live->dof, ring_capacity);
             return live;
           }),
           py::arg("controller"), py::arg("X_WT0"), py::arg("nbody"), py::arg("ring_capacity"),
           "The first command: target X_WT0 (4, 4), the controller's gains and strategy, no observer,\n"
           "pace 1, no gate. The controller is copied to validate the gains posted later.")
      .def(
          "post",
          [](PyLive& live, const py::object& X_WT0, const py::object& V_WT0, const py::object& A_WT0,
             const py::object& q_joint0, const py::object& qd_joint0, const py::dict& gains,
             const py::object& redundancy, const py::object& observer_gain, const py::object& observer_delay,
             const py::object& perturb_body, const py::object& perturb_wrench, const py::object& pace,
             const py::object& until, bool resync_theory, bool stop) {
            // Everything validated before anything is posted.
            LiveCommand c = live.channel->staged();
            cv::update_target(c.target, X_WT0, V_WT0, A_WT0, q_joint0, qd_joint0);
            if (gains.size()) {
              c.gains = cv::updated_gains(c.gains, gains, *live.validator);
              ++c.gains_version;
            }
            if (!redundancy.is_none()) {
              const auto r = redundancy.cast<telesar::Redundancy>();
              ImpedanceController probe = *live.validator;
              probe.set_redundancy(r);  // std::invalid_argument -> ValueError
              c.redundancy = r;
            }
            if (!observer_gain.is_none()) c.observer_gain = finite(observer_gain, "observer_gain", 0.0);
            if (!observer_delay.is_none()) {
              const int delay = cv::integer<int>(observer_delay, "observer_delay", 0, 5);
              if (delay < 0 || delay > 5) throw py::value_error("observer_delay must be in [0, 5] ticks");
              c.observer_delay = delay;
            }
            if (!perturb_body.is_none()) {
              const int body = cv::integer<int>(perturb_body, "perturb_body", -1);
              if (body < -1 || body >= live.nbody)
                throw py::value_error("perturb_body must be -1 (none) or in [0, nbody = " + std::to_string(live.nbody) +
                                      ")");
              c.perturb_body = body;
              if (body < 0) c.perturb_wrench.setZero();
            }
            if (!perturb_wrench.is_none())
              c.perturb_wrench = cv::vector<telesar::Vector6d>(perturb_wrench, 6, "perturb_wrench");
            if (!pace.is_none()) c.pace = finite(pace, "pace", 0.0);
            if (!until.is_none()) {
              const double u = cv::scalar(until, "until");
              if (std::isnan(u)) throw py::value_error("until must be a time [s] or inf");
              c.until = u;
            }
            c.resync_theory = resync_theory;
            c.stop = c.stop || stop;
            live.channel->staged() = c;
            live.channel->post();
            live.channel->staged().resync_theory = false;
            return live.channel->staged().serial;
          },
          py::arg("X_WT0") = py::none(), py::arg("V_WT0") = py::none(), py::arg("A_WT0") = py::none(),
          py::arg("q_joint0") = py::none(), py::arg("qd_joint0") = py::none(), py::arg("gains") = py::dict(),
          py::arg("redundancy") = py::none(), py::arg("observer_gain") = py::none(),
          py::arg("observer_delay") = py::none(), py::arg("perturb_body") = py::none(),
          py::arg("perturb_wrench") = py::none(), py::arg("pace") = py::none(), py::arg("until") = py::none(),
          py::arg("resync_theory") = false, py::arg("stop") = false,
          "Posts to the loop (applied at the next tick); what is not given keeps its last posted value.\n"
          "Returns the command's serial number. ValueError / TypeError: nothing posted.")
      .def(
          "state", [](const PyLive& live) { return state_dict(live.channel->state()); },
          "The state after the last tick (see telesar.sim.LiveState).")
      .def(
          "pop_records", [](PyLive& live) { return pop_records(live); },
          "Every tick's record since the last call, as columns {name: array}, and 'dropped'.");
  m.def(
      "_run_live",
      [](telesar::sim::MujocoRollout& loop, telesar::ControlTick& tick, PyLive& live) {
        py::gil_scoped_release release;
        return telesar::sim::run_live(loop, tick, *live.channel, live.nbody);
      },
      py::arg("rollout"), py::arg("tick"), py::arg("channel"),
      "Runs the live loop until a command says stop (the GIL released); returns the ticks run.");
}
