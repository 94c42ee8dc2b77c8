// Bindings of the real-time CAN host (telesar/host): CanHost, open_socketcan.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "arm.hpp"
#include "command.hpp"
#include "convert.hpp"
#include "faults.hpp"
#include "records.hpp"
#include "telesar/host/can_host.hpp"
#include "telesar/host/host_teleop.hpp"
#include "telesar/so3.hpp"

namespace py = pybind11;
namespace cv = telesar::py_convert;
using telesar::ImpedanceController;
using telesar::Vector6d;
using telesar::host::CanHost;
using telesar::host::HostConfig;
using telesar::host::Record;

namespace {

// The host and, for impedance, a controller copy that validates gains before posting.
struct PyHost {
  std::unique_ptr<CanHost> host;
  std::unique_ptr<ImpedanceController> validator;
  std::uint64_t gains_version = 0;
};

using DriveTuple = std::tuple<cv::Int, cv::Int, double, double, double, double>;
using MotorTuple = std::tuple<cv::Int, cv::Int, cv::Int, cv::Int, double, double, double, double, double>;
using FtTuple = std::tuple<cv::Int, cv::Int, cv::Int, double, double, bool>;

HostConfig host_config(const std::vector<std::pair<cv::Int, bool>>& ports, const std::vector<DriveTuple>& drives,
                       const std::vector<MotorTuple>& motors, const std::optional<FtTuple>& ft, cv::Int host_node_id,
                       cv::Int heartbeat_every, cv::Int heartbeat_lost_ticks, double dt, cv::Integer<std::int64_t> first_cycle,
                       cv::Int ring_capacity, double hold_deflection) {
  HostConfig c;
  for (const auto& [fd, fd_frames] : ports) c.ports.push_back({fd, fd_frames});
  // The CiA 402 drives in joint order, the Damiao motors at their joints.
  const std::size_t n = drives.size() + motors.size();
  std::vector<char> placed(n, 0);
  c.drives.resize(n);
  for (const auto& [joint, port, can_id, master_id, p_max, v_max, t_max, direction, zero] : motors) {
    if (joint < 0 || static_cast<std::size_t>(joint) >= n || placed[static_cast<std::size_t>(joint)])
      throw py::value_error("motors: each joint index once, in [0, " + std::to_string(n) + ")");
    telesar::host::DriveConfig& d = c.drives[static_cast<std::size_t>(joint)];
    d.protocol = telesar::host::Protocol::kDamiao;
    d.port = port, d.can_id = static_cast<std::uint32_t>(can_id), d.master_id = static_cast<std::uint32_t>(master_id);
    d.p_max = p_max, d.v_max = v_max, d.t_max = t_max, d.direction = direction, d.zero_offset = zero;
    placed[static_cast<std::size_t>(joint)] = 1;
  }
  std::size_t next = 0;
  for (const auto& [port, node, rad, rad_s, nm, zero] : drives) {
    while (placed[next]) ++next;
    c.drives[next++] = {port, node, rad, rad_s, nm, zero};
  }
  c.hold_deflection = hold_deflection;
  if (ft) {
    const auto& [port, force_id, torque_id, force_scale, torque_scale, big] = *ft;
    c.ft = {
        port, static_cast<std::uint32_t>(force_id), static_cast<std::uint32_t>(torque_id), force_scale, torque_scale,
        big};
  }
  c.host_node_id = host_node_id;
  c.heartbeat_every = heartbeat_every;
  c.heartbeat_lost_ticks = heartbeat_lost_ticks;
  c.dt = dt;
  c.first_cycle = first_cycle;
  c.ring_capacity = ring_capacity;
  return c;
}

// The new records as columns (dict of arrays, first axis: records).
py::dict pop_records(CanHost& host) {
  const int n = host.dof();
  cv::Columns<Record> c(host.ring());
  c.column("tick", [](const Record& r) { return r.tick; });
  c.column("t", [](const Record& r) { return r.t; });
  c.column("lateness", [](const Record& r) { return r.lateness; });
  c.column("work", [](const Record& r) { return r.work; });
  c.column("io", [](const Record& r) { return r.io; });
  c.rows("q", [](const Record& r) { return r.q; }, n);
  c.rows("qd", [](const Record& r) { return r.qd; }, n);
  c.rows("tau_command", [](const Record& r) { return r.tau_command; }, n);
  c.rows("tau_measured", [](const Record& r) { return r.tau_measured; }, n);
  c.rows("wrench_S", [](const Record& r) { return r.wrench_S; }, 6);
  c.rows("F_ext_WT", [](const Record& r) { return r.F_ext_WT; }, 6);
  c.rows("p_WT0", [](const Record& r) { return r.p_WT0; }, 3);
  c.column("yaw_target", [](const Record& r) { return r.yaw_target; });
  c.column("swivel_estimate", [](const Record& r) { return r.swivel_estimate; });
  c.rows("p_master", [](const Record& r) { return r.p_master; }, 3);
  c.rows("F_master", [](const Record& r) { return r.F_master; }, 3);
  c.rows("E_in", [](const Record& r) { return r.E_in; }, 2);
  c.rows("E_in_master", [](const Record& r) { return r.E_in_master; }, 2);
  c.column("link_accepted", [](const Record& r) { return r.link_accepted; });
  c.column("link_rejected", [](const Record& r) { return r.link_rejected; });
  c.column("state", [](const Record& r) { return r.state; });
  c.column("active", [](const Record& r) { return r.active; });
  c.column("latched", [](const Record& r) { return r.latched; });
  c.column("feedback_age", [](const Record& r) { return r.feedback_age; });
  c.column("sensor_age", [](const Record& r) { return r.sensor_age; });
  c.column("rx_frames", [](const Record& r) { return r.rx_frames; });
  c.column("malformed", [](const Record& r) { return r.malformed; });
  c.rows("statusword", [](const Record& r) { return r.statusword; }, n);
  c.rows("emergency_code", [](const Record& r) { return r.emergency_code; }, n);
  c.rows("nmt", [](const Record& r) { return r.nmt; }, n);
  c.rows("emergency", [](const Record& r) { return r.emergency; }, n);
  return c.dict();
}

void not_running(const PyHost& h, const char* what) {
  if (h.host->running()) throw std::runtime_error(std::string(what) + ": stop() the loop thread first");
}

}  // namespace

py::dict master_rejected(const telesar::MasterReceiver& r);  // bind_master.cpp
py::dict link_rejected(const telesar::LinkReceiver& r);      // bind_link.cpp
telesar::LinkLimits link_limits(const py::dict& limits);     // bind_link.cpp

namespace {

// The slave side of the teleop tick for a host of period dt.
telesar::TeleopSettings teleop_settings(double dt, double engage_time, double feedforward_hz, double yaw_filter_hz,
                                        double sensor_period, const py::handle& X_start, double yaw_start,
                                        const telesar::Pose& X_world_master) {
  telesar::TeleopSettings s;
  s.dt = dt, s.engage_time = engage_time, s.feedforward_hz = feedforward_hz;
  s.yaw_filter_hz = yaw_filter_hz, s.sensor_period = sensor_period;
  s.X_start = cv::pose(X_start, "X_start"), s.yaw_start = yaw_start;
  const telesar::Pose& X = X_world_master;
  s.X_operator_master = telesar::Pose{X.R.transpose(), -(X.R.transpose() * X.p)};
  return s;
}

}  // namespace

void bind_host(py::module_& m) {
  py::class_<PyHost>(m, "CanHost",
                     "The real-time CAN host (C++): one tick = drain, decode, controller, supervisor,\n"
                     "RPDO1s, heartbeat, SYNC. Built by telesar.hw.cpp_host.CppHost.")
      .def(py::init([](const std::vector<std::pair<cv::Int, bool>>& ports, const std::vector<DriveTuple>& drives,
                       const std::optional<FtTuple>& ft, cv::Int host_node_id, cv::Int heartbeat_every,
                       cv::Int heartbeat_lost_ticks, double dt, cv::Integer<std::int64_t> first_cycle, cv::Int ring_capacity,
                       const cv::Arm& arm, const telesar::SafetySupervisor& supervisor,
                       const ImpedanceController* controller, const telesar::WristSensor* sensor, double damping,
                       const std::vector<MotorTuple>& motors, double hold_deflection) {
             const HostConfig c = host_config(ports, drives, motors, ft, host_node_id, heartbeat_every,
                                              heartbeat_lost_ticks, dt, first_cycle, ring_capacity, hold_deflection);
             auto h = std::make_unique<PyHost>();
             if (controller) {
               h->host = std::make_unique<CanHost>(c, *controller, supervisor.limits());
               h->validator = std::make_unique<ImpedanceController>(*controller);
             } else {
               if (!sensor) throw py::value_error("gravity compensation needs the wrist sensor");
               h->host = std::make_unique<CanHost>(c, arm.model, *sensor, damping, supervisor.limits());
             }
             return h;
           }),
           py::arg("ports"), py::arg("drives"), py::arg("ft"), py::arg("host_node_id"), py::arg("heartbeat_every"),
           py::arg("heartbeat_lost_ticks"), py::arg("dt"), py::arg("first_cycle"), py::arg("ring_capacity"),
           py::arg("arm"), py::arg("supervisor"), py::arg("controller"), py::arg("sensor"), py::arg("damping"),
           py::arg("motors") = std::vector<MotorTuple>{}, py::arg("hold_deflection") = 0.0,
           "ports: [(fd, fd_frames)]; drives: [(port, node_id, rad_per_count, rad_s_per_unit, nm_per_mille,\n"
           "zero_offset [rad])] in joint order; ft: (port, force_id, torque_id, N per count, N m per count,\n"
           "big_endian) or None; supervisor: its limits are used; controller: an ImpedanceController (copied,\n"
           "with a wrist sensor) or None for gravity compensation with sensor and damping [N m s/rad];\n"
           "motors: Damiao joints [(joint, port, can_id, master_id, p_max [rad], v_max [rad/s], t_max [N m],\n"
           "direction, zero_offset [rad])] (drives then lists the other joints); hold_deflection [rad]: the\n"
           "brakeless joints' hold once disabled (HostConfig::hold_deflection).")
      .def(
          "tick", [](PyHost& h) { h.host->tick(); }, py::call_guard<py::gil_scoped_release>(),
          "One cycle now (lockstep; the GIL is released). RuntimeError while the thread runs.")
      .def(
          "start",
          [](PyHost& h, double rate_hz, cv::Int priority, cv::Int cpu, bool lock_memory) {
            h.host->start(rate_hz, priority, cpu, lock_memory);
          },
          py::arg("rate_hz"), py::arg("priority") = 0, py::arg("cpu") = -1, py::arg("lock_memory") = false,
          py::call_guard<py::gil_scoped_release>())
      .def(
          "stop", [](PyHost& h) { h.host->stop(); }, py::call_guard<py::gil_scoped_release>())
      .def(
          "enable_teleop",
          [](PyHost& h, cv::Int udp_fd, double stale_after, double grace, const py::handle& X_world_master,
             double engage_time, double feedforward_hz, double yaw_filter_hz, double sensor_period,
             const py::handle& X_start, double yaw_start, const telesar::SwivelEstimator& estimator,
             const telesar::YawMapping* mapping, const py::dict& limits) {
            not_running(h, "enable_teleop");
            const telesar::Pose X_wm = cv::pose(X_world_master, "X_world_master");
            const telesar::TeleopSettings s = teleop_settings(h.host->config().dt, engage_time, feedforward_hz,
                                                              yaw_filter_hz, sensor_period, X_start, yaw_start, X_wm);
            telesar::MasterLimits l;
            for (const auto& [key, value] : limits) {
              const std::string k = py::str(key);
              if (k == "workspace_radius") l.workspace_radius = value.cast<double>();
              else if (k == "max_jump") l.max_jump = value.cast<double>();
              else if (k == "max_speed") l.max_speed = value.cast<double>();
              else if (k == "resync_after") l.resync_after = cv::integer<int>(value, "resync_after");
              else if (k == "max_per_poll") l.max_per_poll = cv::integer<int>(value, "max_per_poll");
              else throw py::value_error("unknown master limit '" + k + "'");
            }
            h.host->enable_teleop(std::make_unique<telesar::host::HostTeleop>(udp_fd, l, stale_after, grace, X_wm, s,
                                                                              estimator, mapping));
          },
          py::arg("udp_fd"), py::arg("stale_after"), py::arg("grace"), py::arg("X_world_master"),
          py::arg("engage_time"), py::arg("feedforward_hz"), py::arg("yaw_filter_hz"), py::arg("sensor_period"),
          py::arg("X_start"), py::arg("yaw_start"), py::arg("estimator"), py::arg("mapping").none(true),
          py::arg("limits") = py::dict(),
          "Teleoperation: each tick reads the master's UDP stream on udp_fd (a bound non-blocking socket)\n"
          "and sets the target through the C++ teleop tick (impedance control only).")
      .def(
          "enable_bilateral",
          [](PyHost& h, cv::Int link_fd, double stale_after, double grace, const py::handle& X_world_master,
             double engage_time, double feedforward_hz, double yaw_filter_hz, double sensor_period,
             const py::handle& X_start, double yaw_start, const telesar::SwivelEstimator& estimator,
             const telesar::YawMapping* mapping, const py::handle& twist_gain, double wrench_gain,
             const py::dict& limits, const py::object& tdpa, const py::object& wave) {
            not_running(h, "enable_bilateral");
            const telesar::Pose X_wm = cv::pose(X_world_master, "X_world_master");
            const telesar::TeleopSettings s = teleop_settings(h.host->config().dt, engage_time, feedforward_hz,
                                                              yaw_filter_hz, sensor_period, X_start, yaw_start, X_wm);
            telesar::host::BilateralCoupling c;
            c.twist_gain = cv::vector<telesar::Vector6d>(twist_gain, 6, "twist_gain");
            c.wrench_gain = wrench_gain;
            if (!tdpa.is_none()) {
              // {alpha_max (2,), band [J], reserve [J], stiffness [N/m], reference_energy [J], drift_gain [1/s]}
              const py::dict d = tdpa.cast<py::dict>();
              for (const char* key : {"alpha_max", "band", "reserve", "stiffness", "reference_energy", "drift_gain"})
                if (!d.contains(key)) throw py::value_error(std::string("tdpa needs the key ") + key);
              c.tdpa = true;
              c.alpha_max = cv::vector<Eigen::Vector2d>(d["alpha_max"], 2, "tdpa alpha_max");
              c.band = cv::scalar(d["band"], "tdpa band"), c.reserve = cv::scalar(d["reserve"], "tdpa reserve");
              c.tdpa_stiffness = cv::scalar(d["stiffness"], "tdpa stiffness");
              c.reference_energy = cv::scalar(d["reference_energy"], "tdpa reference_energy");
              c.reference_drift_gain = cv::scalar(d["drift_gain"], "tdpa drift_gain");
            }
            if (!wave.is_none()) {
              // {b, K, B (2,) each: translation, rotation; drift_gain [1/s]; playout [s]}
              const py::dict w = wave.cast<py::dict>();
              for (const char* key : {"b", "K", "B", "drift_gain", "playout"})
                if (!w.contains(key)) throw py::value_error(std::string("wave needs the key ") + key);
              c.wave = true;
              c.wave_b = cv::vector<Eigen::Vector2d>(w["b"], 2, "wave b");
              c.wave_K = cv::vector<Eigen::Vector2d>(w["K"], 2, "wave K");
              c.wave_B = cv::vector<Eigen::Vector2d>(w["B"], 2, "wave B");
              c.drift_gain = cv::scalar(w["drift_gain"], "wave drift_gain");
              c.playout = cv::scalar(w["playout"], "wave playout");
            }
            h.host->enable_teleop(std::make_unique<telesar::host::HostTeleop>(
                link_fd, link_limits(limits), c, stale_after, grace, X_wm, s, estimator, mapping));
          },
          py::arg("link_fd"), py::arg("stale_after"), py::arg("grace"), py::arg("X_world_master"),
          py::arg("engage_time"), py::arg("feedforward_hz"), py::arg("yaw_filter_hz"), py::arg("sensor_period"),
          py::arg("X_start"), py::arg("yaw_start"), py::arg("estimator"), py::arg("mapping").none(true),
          py::arg("twist_gain"), py::arg("wrench_gain"), py::arg("limits") = py::dict(), py::arg("tdpa") = py::none(),
          py::arg("wave") = py::none(),
          "Bilateral teleoperation: each tick reads the master's link packets on link_fd (a bound,\n"
          "non-blocking UDP socket connected to the master), sets the target through the C++ teleop tick\n"
          "with the packet's twist (times twist_gain) and wrench (times wrench_gain), and sends the\n"
          "slave's packet back (impedance control only); tdpa: {alpha_max (2,), band, reserve, stiffness,\n"
          "reference_energy, drift_gain} the passivity approach at its port; wave:\n"
          "{b, K, B (2,), drift_gain [1/s], playout [s]} wave variables move the target once engaged.")
      .def_property_readonly("link",
                             [](const PyHost& h) -> py::object {
                               const telesar::host::HostTeleop* t = h.host->teleop();
                               if (!t || !t->bilateral()) return py::none();
                               not_running(h, "link");
                               py::dict d;
                               d["accepted"] = t->link().accepted();
                               d["resyncs"] = t->link().resyncs();
                               d["rejected"] = link_rejected(t->link());
                               d["sent"] = t->sent();
                               d["unsent"] = t->unsent();
                               d["send_failed"] = t->send_failed();
                               return std::move(d);
                             })
      .def_property_readonly("master",
                             [](const PyHost& h) -> py::object {
                               const telesar::host::HostTeleop* t = h.host->teleop();
                               if (!t || t->bilateral()) return py::none();
                               not_running(h, "master");
                               py::dict d;
                               d["accepted"] = t->master().accepted();
                               d["resyncs"] = t->master().resyncs();
                               d["rejected"] = master_rejected(t->master());
                               return std::move(d);
                             })
      .def(
          "set_reference",
          [](PyHost& h, const py::handle& tau) {
            h.host->set_reference(cv::vector<telesar::VectorXq>(tau, h.host->dof(), "tau"));
          },
          py::arg("tau"), "The torque (dof,) [N m] the supervisor's rate limit starts from (not while running).")
      .def(
          "seed",
          [](PyHost& h, const py::handle& q, const py::handle& qd) {
            h.host->seed(cv::vector<telesar::VectorXq>(q, h.host->dof(), "q"),
                         cv::vector<telesar::VectorXq>(qd, h.host->dof(), "qd"));
          },
          py::arg("q"), py::arg("qd"), "The joint state measured before the host took over.")
      .def_property_readonly("running", [](const PyHost& h) { return h.host->running(); })
      .def_property_readonly("impedance", [](const PyHost& h) { return h.host->impedance(); })
      .def(
          "post",
          [](PyHost& h, const py::object& X_WT0, const py::object& V_WT0, const py::object& A_WT0,
             const py::object& q_joint0, const py::object& qd_joint0, const py::dict& gains, bool stop) {
            // Everything validated before anything is posted.
            telesar::host::HostCommand c = h.host->staged();
            c.has_target = cv::update_target(c.target, X_WT0, V_WT0, A_WT0, q_joint0, qd_joint0) || c.has_target;
            if (gains.size()) {
              if (!h.validator) throw py::value_error("gains need the impedance controller (this host is gravity)");
              c.gains = cv::updated_gains(c.gains, gains, *h.validator);
              c.gains_version = ++h.gains_version;
            }
            c.stop = c.stop || stop;
            h.host->staged() = c;
            h.host->post();
          },
          py::arg("X_WT0") = py::none(), py::arg("V_WT0") = py::none(), py::arg("A_WT0") = py::none(),
          py::arg("q_joint0") = py::none(), py::arg("qd_joint0") = py::none(), py::arg("gains") = py::dict(),
          py::arg("stop") = false,
          "Posts to the loop (applied at the next tick): target pose X_WT0 (4, 4), twist V_WT0 (6,)\n"
          "[m/s; rad/s], acceleration A_WT0 (6,) [m/s^2; rad/s^2], q_joint0 [rad], qd_joint0 [rad/s],\n"
          "gains {name: (3, 3) or scalar}, stop (sticky). What is not given keeps its last posted\n"
          "value. ValueError: nothing posted.")
      .def(
          "pop_records", [](PyHost& h) { return pop_records(*h.host); },
          "Every record since the last call, as columns {name: array}.")
      .def("stats",
           [](const PyHost& h) {
             const telesar::host::HostStats s = h.host->stats();
             py::dict d;
             d["ticks"] = s.ticks, d["drops"] = s.drops, d["rx"] = s.rx, d["tx"] = s.tx;
             d["tx_failed"] = s.tx_failed, d["read_errors"] = s.read_errors, d["error_frames"] = s.error_frames;
             d["bus_off"] = s.bus_off, d["malformed"] = s.malformed, d["unexpected"] = s.unexpected;
             d["overruns"] = s.overruns, d["gains_refused"] = s.gains_refused;
             d["max_work"] = s.max_work, d["max_lateness"] = s.max_lateness;
             return d;
           })
      .def_property_readonly(
          "realtime",
          [](const PyHost& h) {
            const telesar::host::RealtimeReport& r = h.host->realtime();
            auto item = [](bool asked, bool granted, const std::string& error, py::object value) {
              py::dict d;
              d["asked"] = asked, d["granted"] = granted, d["value"] = value;
              d["error"] = error.empty() ? py::object(py::none()) : py::object(py::str(error));
              return d;
            };
            py::dict d;
            d["priority"] = item(r.priority > 0, r.priority_granted, r.priority_error, py::int_(r.priority));
            d["cpu"] = item(r.cpu >= 0, r.cpu_granted, r.cpu_error, py::int_(r.cpu));
            d["lock_memory"] = item(r.lock_memory, r.lock_granted, r.lock_error, py::bool_(r.lock_memory));
            return d;
          },
          "What the last start() asked and got: {priority|cpu|lock_memory: {asked, granted,\n"
          "value, error}}.")
      .def_property_readonly("state",
                             [](const PyHost& h) {
                               not_running(h, "state");
                               return cv::state_name(h.host->supervisor().state());
                             })
      .def_property_readonly("latched_bits",
                             [](const PyHost& h) {
                               not_running(h, "latched");
                               return h.host->supervisor().latched();
                             })
      .def(
          "safety",
          [](const PyHost& h) {
            not_running(h, "safety");
            return cv::safety_summary(h.host->control_tick());
          },
          "What the supervisor did (as ControlTick.summary()); not while the thread runs.")
      .def_property_readonly("braked", [](const PyHost& h) { return h.host->braked(); })
      .def(
          "monitor_only", [](PyHost& h) { h.host->monitor_only(); },
          "Every cycle keeps the drives switched on (controlword 0x0007, zero torque, brakes\n"
          "closed) while the host reads them (telesar hw check). Not while running; no way back.")
      .def_property_readonly("monitoring", [](const PyHost& h) { return h.host->monitoring(); })
      .def_property_readonly("cycle", [](const PyHost& h) { return h.host->cycle(); })
      .def(
          "drives",
          [](const PyHost& h) {
            not_running(h, "drives");
            py::list out;
            for (int i = 0; i < h.host->dof(); ++i) {
              py::dict d;
              d["statusword"] = h.host->statusword(i), d["nmt"] = h.host->nmt_state(i);
              d["emergency"] = h.host->emergency(i), d["emergency_code"] = h.host->emergency_code(i);
              out.append(d);
            }
            return out;
          },
          "Per drive: {statusword, nmt, emergency (active), emergency_code (last)}.");

  m.def("open_socketcan", &telesar::host::open_socketcan, py::arg("ifname"), py::arg("fd_frames") = false,
        "A raw SocketCAN socket bound to ifname (non-blocking, error frames on); returns the fd.\n"
        "RuntimeError saying which call failed (e.g. no AF_CAN in the kernel).");
}
