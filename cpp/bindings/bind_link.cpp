// The bilateral link's packets (telesar/bilateral_link.hpp) and the network channel between its
// ends (telesar/link_channel.hpp) for Python.
#include <pybind11/pybind11.h>

#include <cmath>
#include <limits>
#include <string>

#include "convert.hpp"
#include "telesar/bilateral_link.hpp"
#include "telesar/link_channel.hpp"
#include "telesar/passive_reference.hpp"
#include "telesar/passivity.hpp"
#include "telesar/wave.hpp"

namespace py = pybind11;
namespace cv = telesar::py_convert;

using telesar::LinkReceiver;
using telesar::LinkSide;

namespace {

LinkSide side_of(int side) {
  if (side != 0 && side != 1) throw py::value_error("side must be 0 (master to slave) or 1 (slave to master)");
  return static_cast<LinkSide>(side);
}

}  // namespace

telesar::LinkLimits link_limits(const py::dict& limits) {
  telesar::LinkLimits l;
  for (const auto& [key, value] : limits) {
    const std::string k = py::str(key);
    if (k == "workspace_centre") l.workspace_centre = cv::vector<telesar::Vector3d>(value, 3, "workspace_centre");
    else if (k == "workspace_radius") l.workspace_radius = value.cast<double>();
    else if (k == "max_jump") l.max_jump = value.cast<double>();
    else if (k == "max_speed") l.max_speed = value.cast<double>();
    else if (k == "resync_after") l.resync_after = cv::integer<int>(value, "resync_after");
    else if (k == "max_per_poll") l.max_per_poll = cv::integer<int>(value, "max_per_poll");
    else throw py::value_error("unknown link limit '" + k + "'");
  }
  return l;
}

py::dict link_rejected(const LinkReceiver& r) {
  py::dict d;
  for (int k = 0; k < telesar::kLinkRejectCount; ++k)
    if (r.rejected()[static_cast<std::size_t>(k)])
      d[telesar::kLinkRejectNames[k]] = r.rejected()[static_cast<std::size_t>(k)];
  return d;
}

namespace {

// Wave variables (telesar/wave.hpp): one 3-D port, and one side's two ports with the slave's target.
void bind_wave(py::module_& m) {
  using telesar::Vector3d;
  using telesar::Vector6d;
  using Vector2d = Eigen::Vector2d;
  py::class_<telesar::WavePort>(m, "WavePort",
                                "One 3-D port's wave transforms with wave integrals and energy-bounded\n"
                                "reconstruction (telesar/wave.hpp; Niemeyer and Slotine).")
      .def(py::init<double, double, bool>(), py::arg("dt"), py::arg("b"), py::arg("energy_limit") = true,
           "dt [s]; b the wave impedance [N s/m or N m s/rad]; energy_limit: the received wave never\n"
           "uses more energy than was received.")
      .def(
          "master",
          [](telesar::WavePort& p, const py::handle& V, const py::handle& W, double E) {
            if (!std::isfinite(E)) throw py::value_error("E_received must be finite [J]");
            return cv::to_numpy(p.master(cv::vector<Vector3d>(V, 3, "V"), cv::vector<Vector3d>(W, 3, "W_received"), E));
          },
          py::arg("V"), py::arg("W_received"), py::arg("E_received"),
          "F_m (3,): the link's force against the handle's velocity V (3,), from the slave's wave\n"
          "integral W_received (3,) and energy E_received [J] as last received.")
      .def(
          "slave",
          [](telesar::WavePort& p, const py::handle& e, const py::handle& V_s, double K, double B, const py::handle& W,
             double E, const py::handle& d, double drift_gain) {
            if (!(std::isfinite(K) && K >= 0.0 && std::isfinite(B) && B >= 0.0))
              throw py::value_error("K and B must be finite and >= 0");
            if (!(std::isfinite(drift_gain) && drift_gain >= 0.0))
              throw py::value_error("drift_gain must be finite and >= 0 [1/s]");
            if (!std::isfinite(E)) throw py::value_error("E_received must be finite [J]");
            const Vector3d drift = d.is_none() ? Vector3d::Zero() : cv::vector<Vector3d>(d, 3, "d");
            return cv::to_numpy(p.slave(cv::vector<Vector3d>(e, 3, "e"), cv::vector<Vector3d>(V_s, 3, "V_s"), K, B,
                                        cv::vector<Vector3d>(W, 3, "W_received"), E, drift, drift_gain));
          },
          py::arg("e"), py::arg("V_s"), py::arg("K"), py::arg("B"), py::arg("W_received"), py::arg("E_received"),
          py::arg("d") = py::none(), py::arg("drift_gain") = 0.0,
          "V_sd (3,): the target's velocity, from its offset e = x_sd - x_s (3,) from the tool, the tool's\n"
          "velocity V_s (3,), the local coupling K, B, the master's W_received (3,), E_received [J] and\n"
          "the target's drift d = x_m - x_sd (3,) (None: zeros) corrected at drift_gain [1/s] within the\n"
          "reserve.")

      .def_property_readonly("sent_integral",
                             [](const telesar::WavePort& p) { return cv::to_numpy(p.sent_integral()); })
      .def_property_readonly("sent_energy", &telesar::WavePort::sent_energy)
      .def_property_readonly("used_energy", &telesar::WavePort::used_energy)
      .def_property_readonly("limited", &telesar::WavePort::limited)
      .def_property_readonly("corrected", &telesar::WavePort::corrected)
      .def_property_readonly("force", [](const telesar::WavePort& p) { return cv::to_numpy(p.force()); })
      .def_property_readonly("b", &telesar::WavePort::b);
  py::class_<telesar::WaveSide>(m, "WaveSide",
                                "One side's wave transforms, translation and rotation, and the playout of\n"
                                "the other side's waves (telesar/wave.hpp).")
      .def(py::init<double, double, double, bool, double, double>(), py::arg("dt"), py::arg("b"), py::arg("b_rot"),
           py::arg("energy_limit") = true, py::arg("drift_gain") = 2.0, py::arg("playout") = 0.0,
           "dt [s]; b [N s/m], b_rot [N m s/rad] the wave impedances; drift_gain [1/s] the slave's drift\n"
           "correction toward the master's pose, paid from the energy held back; playout [s] the jitter\n"
           "margin of the constant-delay playout.")
      .def(
          "receive",
          [](telesar::WaveSide& w, double t_sent, const py::handle& W, const py::handle& E, double now) {
            if (!std::isfinite(now)) throw py::value_error("now must be finite [s]");
            if (!std::isfinite(t_sent)) throw py::value_error("t_sent must be finite [s]");
            w.receive(t_sent, cv::vector<Vector6d>(W, 6, "W"), cv::vector<Vector2d>(E, 2, "E"), now);
          },
          py::arg("t_sent"), py::arg("W"), py::arg("E"), py::arg("now"),
          "The other side's newest packet (sent at t_sent [s], W (6,), E (2,) [J]) at now [s], before\n"
          "master() or slave(); the tick uses the playout's W and E for now.")
      .def(
          "play",
          [](telesar::WaveSide& w, double now) {
            w.receive(std::nan(""), telesar::Vector6d::Zero(), Vector2d::Zero(), now);
          },
          py::arg("now"), "This tick's playout at now [s] with no new packet.")
      .def(
          "master",
          [](telesar::WaveSide& w, const py::handle& V) {
            return cv::to_numpy(w.master(cv::vector<Vector6d>(V, 6, "V_WM")));
          },
          py::arg("V_WM"), "The link's wrench (6,) [N; N m] on the handle, world frame, at its twist V_WM (6,).")
      .def(
          "start", [](telesar::WaveSide& w, const py::handle& X) { w.start(cv::pose(X, "X_WT0")); }, py::arg("X_WT0"),
          "The slave's target pose (4, 4) to start from.")
      .def(
          "slave",
          [](telesar::WaveSide& w, const py::handle& X, const py::handle& V, const py::handle& K, const py::handle& B,
             const py::handle& X_WM) {
            const Vector2d k = cv::vector<Vector2d>(K, 2, "K"), b = cv::vector<Vector2d>(B, 2, "B");
            if ((k.array() < 0.0).any() || (b.array() < 0.0).any()) throw py::value_error("K and B must be >= 0");
            const telesar::Pose& X_WT0 =
                w.slave(cv::pose(X, "X_WT"), cv::vector<Vector6d>(V, 6, "V_WT"), k, b, cv::pose(X_WM, "X_WM"));
            return py::make_tuple(cv::to_numpy_2d(cv::homogeneous(X_WT0)), cv::to_numpy(w.target_twist()));
          },
          py::arg("X_WT"), py::arg("V_WT"), py::arg("K"), py::arg("B"), py::arg("X_WM"),
          "(X_WT0 (4, 4), V_WT0 (6,)): the target moved by the master's wave, from the tool's pose X_WT and\n"
          "twist V_WT (6,), the local coupling K (2,) [N/m, N m/rad], B (2,) [N s/m, N m s/rad] and the\n"
          "master's pose X_WM (4, 4) as received.")
      .def_property_readonly("sent_integral",
                             [](const telesar::WaveSide& w) { return cv::to_numpy(w.sent_integral()); })
      .def_property_readonly("sent_energy", [](const telesar::WaveSide& w) { return cv::to_numpy(w.sent_energy()); })
      .def(
          "port",
          [](const telesar::WaveSide& w, cv::Int k) -> const telesar::WavePort& {
            if (k != 0 && k != 1) throw py::value_error("k must be 0 (translation) or 1 (rotation)");
            return w.port(k);
          },
          py::arg("k"), py::return_value_policy::reference_internal, "Port 0 (translation) or 1 (rotation).");
}

}  // namespace

void bind_link_packets(py::module_& m) {
  py::list names;
  for (const char* n : telesar::kLinkRejectNames) names.append(n);
  m.attr("LINK_REJECTS") = py::tuple(names);
  m.attr("LINK_PACKET_SIZE") = telesar::kLinkPacketSize;
  m.def(
      "encode_link_packet",
      [](cv::Int side, cv::Integer<std::uint32_t> seq, double timestamp, const py::handle& X, const py::handle& V, const py::handle& F,
         const py::handle& f_elbow, const py::handle& E_in, const py::handle& W) {
        std::uint8_t out[telesar::kLinkPacketSize];
        const telesar::Vector6d w = W.is_none() ? telesar::Vector6d::Zero() : cv::vector<telesar::Vector6d>(W, 6, "W");
        telesar::encode_link_packet(side_of(side), seq, timestamp, cv::pose(X, "X"),
                                    cv::vector<telesar::Vector6d>(V, 6, "V"), cv::vector<telesar::Vector6d>(F, 6, "F"),
                                    cv::vector<telesar::Vector3d>(f_elbow, 3, "f_elbow"),
                                    cv::vector<Eigen::Vector2d>(E_in, 2, "E_in"), w, out);
        return py::bytes(reinterpret_cast<const char*>(out), telesar::kLinkPacketSize);
      },
      py::arg("side"), py::arg("seq"), py::arg("timestamp"), py::arg("X"), py::arg("V"), py::arg("F"),
      py::arg("f_elbow"), py::arg("E_in"), py::arg("W") = py::none(),
      "One 264-byte packet: side 0 (master to slave) or 1, pose X (4, 4), twist V (6,) [m/s; rad/s],\n"
      "wrench F (6,) [N; N m], elbow accelerometer f_elbow (3,) [m/s^2], energy put into the link\n"
      "E_in (2,) [J] (translation, rotation), the waves' integral W (6,) (None: zeros), finite (checked).");
  py::class_<LinkReceiver>(m, "LinkReceiver", "Decodes and checks the bilateral link's packets (no socket).")
      .def(py::init([](cv::Int side, const py::dict& limits) { return LinkReceiver(side_of(side), link_limits(limits)); }),
           py::arg("side"), py::arg("limits") = py::dict(),
           "side: the direction it receives, 0 (master to slave) or 1 (slave to master); limits: any of\n"
           "workspace_centre (3,) [m], workspace_radius [m], max_jump [m], max_speed [m/s] (unbounded by\n"
           "default), resync_after, max_per_poll.")
      .def(
          "consider",
          [](LinkReceiver& r, const py::bytes& packet, double now) {
            if (!std::isfinite(now)) throw py::value_error("now must be a finite time [s], got " + std::to_string(now));
            const std::string s = packet;
            return r.consider(reinterpret_cast<const std::uint8_t*>(s.data()), static_cast<int>(s.size()), now);
          },
          py::arg("packet"), py::arg("now") = 0.0, "One datagram received at now [s]; True if accepted.")
      .def_property_readonly("accepted", &LinkReceiver::accepted)
      .def_property_readonly("resyncs", &LinkReceiver::resyncs)
      .def_property_readonly("rejected", &link_rejected)
      .def_property_readonly("latest", [](const LinkReceiver& r) -> py::object {
        if (!r.has_sample()) return py::none();
        const telesar::LinkSample& s = r.latest();
        return py::make_tuple(s.seq, s.timestamp, cv::to_numpy_2d(cv::homogeneous(s.X)), cv::to_numpy(s.V),
                              cv::to_numpy(s.F), cv::to_numpy(s.f_elbow), cv::to_numpy(s.E_in), cv::to_numpy(s.W));
      });
  py::class_<telesar::Channel>(m, "Channel",
                               "One direction of a network between the link's ends: delay, jitter, loss,\n"
                               "duplication, rate mismatch; seeded (telesar/link_channel.hpp).")
      .def(py::init([](double delay, double jitter, double loss, double duplicate, double rate, cv::Integer<std::uint64_t> seed,
                       cv::Int capacity) {
             telesar::ChannelSettings s;
             s.delay = delay, s.jitter = jitter, s.loss = loss, s.duplicate = duplicate, s.rate = rate;
             s.seed = seed, s.capacity = capacity;
             return telesar::Channel(s);
           }),
           py::arg("delay") = 0.0, py::arg("jitter") = 0.0, py::arg("loss") = 0.0, py::arg("duplicate") = 0.0,
           py::arg("rate") = 1.0, py::arg("seed") = 0, py::arg("capacity") = 4096,
           "delay [s] one way, jitter [s] (latency uniform within delay +- jitter, >= 0), loss and\n"
           "duplicate probabilities in [0, 1), rate in (0, 1] of the offered datagrams sent.")
      .def(
          "send",
          [](telesar::Channel& c, const py::bytes& datagram, double t) {
            const std::string d = datagram;
            c.send(reinterpret_cast<const std::uint8_t*>(d.data()), static_cast<int>(d.size()), t);
          },
          py::arg("datagram"), py::arg("t"), "Offers one datagram (<= 512 bytes) sent at t [s].")
      .def(
          "receive",
          [](telesar::Channel& c, double t) -> py::object {
            std::uint8_t out[telesar::Channel::kMaxDatagram];
            int size = 0;
            if (!c.receive(t, out, size)) return py::none();
            return py::bytes(reinterpret_cast<const char*>(out), static_cast<std::size_t>(size));
          },
          py::arg("t"), "The next datagram arrived by t [s], or None.")
      .def_property_readonly("in_flight", &telesar::Channel::in_flight)
      .def_property_readonly("stats", [](const telesar::Channel& c) {
        const telesar::ChannelStats& s = c.stats();
        py::dict d;
        d["offered"] = s.offered, d["sent"] = s.sent, d["lost"] = s.lost, d["duplicated"] = s.duplicated;
        d["delivered"] = s.delivered, d["overflowed"] = s.overflowed;
        return d;
      });
  py::class_<telesar::PassivityPort>(
      m, "PassivityPort",
      "One side's passivity observer and controller of the delayed link, one 3-D port\n"
      "(telesar/passivity.hpp: Ryu and Hannaford; Artigas et al.'s time-delay power network).")
      .def(py::init([](double dt, double alpha_max, double v_min, bool admittance, double band, double reserve,
                       double scale_energy, double scale_tau) {
             telesar::PassivitySettings s;
             s.alpha_max = alpha_max, s.v_min = v_min, s.admittance = admittance;
             s.band = band, s.reserve = reserve, s.scale_energy = scale_energy, s.scale_tau = scale_tau;
             return telesar::PassivityPort(dt, s);
           }),
           py::arg("dt"), py::arg("alpha_max") = std::numeric_limits<double>::infinity(), py::arg("v_min") = 1e-5,
           py::arg("admittance") = false, py::arg("band") = 0.0,
           py::arg("reserve") = std::numeric_limits<double>::infinity(), py::arg("scale_energy") = 1e-3,
           py::arg("scale_tau") = 5e-3,
           "dt [s]; alpha_max the largest damping [N s/m or N m s/rad]; v_min [m/s or rad/s] below which\n"
           "nothing is dissipated; admittance: the port's force measured, the damping acting a tick late\n"
           "(E_out counts the measured power, the deficit is damped; unbounded: the largest deficit);\n"
           "band [J] the observers' dead band on the net energy; reserve [J] the budget kept (beyond it\n"
           "handed back to the other side); scale_energy [J] the budget below which scale_force scales\n"
           "down; scale_tau [s] the low-pass on the velocity it judges the force's work by.")
      .def(
          "step",
          [](telesar::PassivityPort& p, const py::handle& F_ch, const py::handle& V, double E_in_other) {
            if (!std::isfinite(E_in_other)) throw py::value_error("E_in_other must be finite [J]");
            return cv::to_numpy(p.step(cv::vector<telesar::Vector3d>(F_ch, 3, "F_ch", false),
                                       cv::vector<telesar::Vector3d>(V, 3, "V", false), E_in_other));
          },
          py::arg("F_ch"), py::arg("V"), py::arg("E_in_other"),
          "The force (3,) to apply for the link's F_ch (3,) at the arm's velocity V (3,) and the other\n"
          "side's E_in [J] as received (non-finite input: NaN out).")
      .def("observed", py::overload_cast<double>(&telesar::PassivityPort::observed, py::const_), py::arg("E_in_other"),
           "E_obs [J] against E_in_other.")
      .def_property_readonly("budget", py::overload_cast<>(&telesar::PassivityPort::observed, py::const_),
                             "E_obs [J] after the last step (the largest E_in_other received).")
      .def(
          "scale_force",
          [](telesar::PassivityPort& p, const py::handle& F, const py::handle& V) {
            return cv::to_numpy(p.scale_force(cv::vector<telesar::Vector3d>(F, 3, "F", false),
                                              cv::vector<telesar::Vector3d>(V, 3, "V", false)));
          },
          py::arg("F"), py::arg("V"),
          "A rendered force F (3,) at the arm's velocity V (3,): scaled by clamp(E_obs / scale_energy,\n"
          "0, 1) where it works along V (low-passed), as it is elsewhere; once per tick.")
      .def_property_readonly("scale", &telesar::PassivityPort::scale, "scale_force's last factor.")
      .def_property_readonly("returned", &telesar::PassivityPort::returned)
      .def_property_readonly("credited", &telesar::PassivityPort::credited,
                             "[J] entered at this port while in deficit: kept to pay it, not sent.")
      .def_property_readonly("energy_in", &telesar::PassivityPort::energy_in)
      .def_property_readonly("energy_out", &telesar::PassivityPort::energy_out)
      .def_property_readonly("dissipated", &telesar::PassivityPort::dissipated)
      .def_property_readonly("unbounded", &telesar::PassivityPort::unbounded)
      .def_property_readonly("alpha", &telesar::PassivityPort::alpha);
  py::class_<telesar::PassiveReference>(
      m, "PassiveReference",
      "The slave's position-modulating passivity controller (telesar/passive_reference.hpp): its\n"
      "reference follows the master's position but pushes only as far as the port's budget pays.")
      .def(py::init([](double dt, double stiffness, double energy_ref, double drift_gain) {
             telesar::PassiveReferenceSettings s;
             s.stiffness = stiffness, s.energy_ref = energy_ref, s.drift_gain = drift_gain;
             return telesar::PassiveReference(dt, s);
           }),
           py::arg("dt"), py::arg("stiffness") = 1500.0, py::arg("energy_ref") = 3e-3, py::arg("drift_gain") = 5.0,
           "dt [s]; stiffness the slave's Kd [N/m]; energy_ref [J] the budget over which the push is\n"
           "scaled down; drift_gain [1/s] the drift's give-back rate.")
      .def(
          "step",
          [](telesar::PassiveReference& r, const py::handle& p_m, const py::handle& v_m, const py::handle& F,
             const py::handle& p_s, double E_obs) {
            r.step(cv::vector<telesar::Vector3d>(p_m, 3, "p_m", false),
                   cv::vector<telesar::Vector3d>(v_m, 3, "v_m", false), cv::vector<telesar::Vector3d>(F, 3, "F", false),
                   cv::vector<telesar::Vector3d>(p_s, 3, "p_s", false), E_obs);
          },
          py::arg("p_m"), py::arg("v_m"), py::arg("F"), py::arg("p_s"), py::arg("E_obs"),
          "One tick: the master's position p_m (3,) [m] and velocity v_m (3,) [m/s] as received, the\n"
          "measured contact force F (3,) [N] on the tool, the tool's position p_s (3,) [m], the port's\n"
          "E_obs [J] (non-finite input: the reference NaN).")
      .def("reset", &telesar::PassiveReference::reset, "Restart at the master's next position.")
      .def_property_readonly(
          "position", [](const telesar::PassiveReference& r) { return cv::to_numpy(r.position()); },
          "(3,) [m] the modulated reference.")
      .def_property_readonly(
          "velocity", [](const telesar::PassiveReference& r) { return cv::to_numpy(r.velocity()); },
          "(3,) [m/s] its velocity.")
      .def_property_readonly(
          "drift", [](const telesar::PassiveReference& r) { return cv::to_numpy(r.drift()); },
          "(3,) [m] the master's received position less the reference.")
      .def_property_readonly("scale", &telesar::PassiveReference::scale, "The last tick's push factor.");
  bind_wave(m);
}
