// Bindings of the master stream receiver (telesar.hw.master_stream wraps them).
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <string>

#include "convert.hpp"
#include "telesar/host/datagram_port.hpp"
#include "telesar/master_stream.hpp"

namespace py = pybind11;
namespace cv = telesar::py_convert;
using telesar::MasterLimits;
using telesar::MasterReceiver;

using telesar::kMasterRejectNames;

// {reason: count} of the rejections so far (only the reasons that occurred).
py::dict master_rejected(const MasterReceiver& r) {
  py::dict d;
  for (int k = 0; k < telesar::kMasterRejectCount; ++k)
    if (r.rejected()[static_cast<std::size_t>(k)]) d[kMasterRejectNames[k]] = r.rejected()[static_cast<std::size_t>(k)];
  return d;
}

void bind_master(py::module_& m) {
  py::list names;
  for (const char* n : kMasterRejectNames) names.append(n);
  m.attr("MASTER_REJECTS") = py::tuple(names);
  m.attr("MASTER_PACKET_SIZE") = telesar::kMasterPacketSize;

  m.def(
      "encode_master_packet",
      [](cv::Integer<std::uint32_t> seq, double timestamp, const py::handle& position, const py::handle& quaternion,
         const py::handle& elbow_accel) {
        std::uint8_t out[telesar::kMasterPacketSize];
        // Values are sent as given (a sender may be wrong: the receiver checks).
        telesar::encode_master_packet(seq, timestamp, cv::vector<Eigen::Vector3d>(position, 3, "position", true),
                                      cv::vector<Eigen::Vector4d>(quaternion, 4, "quaternion", true),
                                      cv::vector<Eigen::Vector3d>(elbow_accel, 3, "elbow_accel", true), out);
        return py::bytes(reinterpret_cast<const char*>(out), telesar::kMasterPacketSize);
      },
      py::arg("seq"), py::arg("timestamp"), py::arg("position"), py::arg("quaternion"), py::arg("elbow_accel"),
      "One 104-byte packet: position (3,) [m], quaternion (4,) (w, x, y, z), elbow_accel (3,) [m/s^2].");

  py::class_<MasterReceiver>(m, "MasterReceiver", "Decodes and checks the master's UDP packets (no socket).")
      .def(py::init([](double workspace_radius, double max_jump, double max_speed, cv::Int resync_after, cv::Int max_per_poll) {
             MasterLimits l;
             l.workspace_radius = workspace_radius;
             l.max_jump = max_jump;
             l.max_speed = max_speed;
             l.resync_after = resync_after;
             l.max_per_poll = max_per_poll;
             return MasterReceiver(l);
           }),
           py::arg("workspace_radius") = MasterLimits{}.workspace_radius, py::arg("max_jump") = MasterLimits{}.max_jump,
           py::arg("max_speed") = MasterLimits{}.max_speed, py::arg("resync_after") = MasterLimits{}.resync_after,
           py::arg("max_per_poll") = MasterLimits{}.max_per_poll)
      .def(
          "consider",
          [](MasterReceiver& r, const py::bytes& packet, double now) {
            if (!std::isfinite(now)) throw py::value_error("now must be a finite time [s], got " + std::to_string(now));
            const std::string s = packet;
            return r.consider(reinterpret_cast<const std::uint8_t*>(s.data()), static_cast<int>(s.size()), now);
          },
          py::arg("packet"), py::arg("now"), "One datagram received at now [s]; True if accepted.")
      .def(
          "poll",
          [](MasterReceiver& r, cv::Int fd, double now) {
            thread_local telesar::host::DatagramPort port;  // the host's reads (its buffers a thread's)
            py::gil_scoped_release release;
            return port.poll(fd, r, now);
          },
          py::arg("fd"), py::arg("now"), "Reads at most max_per_poll datagrams from a non-blocking socket.")
      .def("stale", &MasterReceiver::stale, py::arg("now"), py::arg("stale_after"))
      .def_property_readonly("accepted", &MasterReceiver::accepted)
      .def_property_readonly("resyncs", &MasterReceiver::resyncs)
      .def_property_readonly("max_per_poll", [](const MasterReceiver& r) { return r.limits().max_per_poll; })
      .def_property_readonly("rejected", &master_rejected)
      .def_property_readonly("latest", [](const MasterReceiver& r) -> py::object {
        if (!r.has_sample()) return py::none();
        const telesar::MasterSample& s = r.latest();
        py::dict d;
        d["seq"] = s.seq;
        d["timestamp"] = s.timestamp;
        d["position"] = cv::to_numpy(s.position);
        d["quaternion"] = cv::to_numpy(s.quaternion);
        d["elbow_accel"] = cv::to_numpy(s.elbow_accel);
        d["received"] = s.received;
        return std::move(d);
      });
}
