// Bindings of the drives' wire codecs (telesar/protocol): the bytes of CiA 402's PDOs, the F/T
// frames and the Damiao MIT frames, for the Python drivers and the simulated drives (the C++
// host calls the same functions).
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <string>

#include "convert.hpp"
#include "telesar/protocol/cia402.hpp"
#include "telesar/protocol/damiao.hpp"

namespace py = pybind11;
namespace cv = telesar::py_convert;

namespace protocol_binding {

// The data bytes of a frame, of exactly `size` bytes (ValueError naming the frame otherwise).
std::string frame(const py::bytes& data, std::size_t size, const char* what) {
  std::string s = data;
  if (s.size() != size)
    throw py::value_error(std::string(what) + " has " + std::to_string(size) + " data bytes, got " +
                          std::to_string(s.size()));
  return s;
}

const std::uint8_t* bytes_of(const std::string& s) { return reinterpret_cast<const std::uint8_t*>(s.data()); }

py::bytes out(const std::uint8_t* data, int size) { return py::bytes(reinterpret_cast<const char*>(data), size); }

// An integer field in [lo, hi] (ValueError naming it otherwise).
std::int64_t field(std::int64_t value, std::int64_t lo, std::int64_t hi, const char* name) {
  if (value < lo || value > hi)
    throw py::value_error(std::string(name) + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                          "], got " + std::to_string(value));
  return value;
}

double finite(double x, const char* name) {
  if (!std::isfinite(x)) throw py::value_error(std::string(name) + " must be finite, got " + std::to_string(x));
  return x;
}

telesar::damiao::MotorLimits limits(double p_max, double v_max, double t_max) {
  for (const double x : {p_max, v_max, t_max})
    if (!(std::isfinite(x) && x > 0.0)) throw py::value_error("p_max, v_max and t_max must be finite and > 0");
  return {p_max, v_max, t_max};
}

void bind_cia402(py::module_& m) {
  namespace co = telesar::cia402;
  m.def(
      "cia402_rpdo1",
      [](cv::Integer<std::int64_t> controlword, double tau, double nm_per_mille) {
        std::uint8_t d[co::kRpdo1Size];
        co::encode_rpdo1(static_cast<std::uint16_t>(field(controlword, 0, 0xFFFF, "controlword")),
                         finite(tau, "tau"), finite(nm_per_mille, "nm_per_mille"), d);
        return out(d, co::kRpdo1Size);
      },
      py::arg("controlword"), py::arg("tau"), py::arg("nm_per_mille"),
      "RPDO1's 4 bytes: the controlword and the target torque tau [N m] in per mille of\n"
      "nm_per_mille (rounded half to even, saturated to int16).");
  m.def(
      "cia402_tpdo1",
      [](const py::bytes& data, double nm_per_mille) {
        const std::string s = frame(data, co::kTpdo1Size, "TPDO1");
        std::uint16_t sw = 0;
        double tau = 0.0;
        co::decode_tpdo1(bytes_of(s), nm_per_mille, sw, tau);
        return py::make_tuple(sw, tau);
      },
      py::arg("data"), py::arg("nm_per_mille"), "(statusword, measured torque [N m]) of a TPDO1.");
  m.def(
      "cia402_tpdo2",
      [](const py::bytes& data, double rad_per_count, double rad_s_per_unit, double zero_offset) {
        const std::string s = frame(data, co::kTpdo2Size, "TPDO2");
        double q = 0.0, qd = 0.0;
        co::decode_tpdo2(bytes_of(s), co::Units{rad_per_count, rad_s_per_unit, 0.0, zero_offset}, q, qd);
        return py::make_tuple(q, qd);
      },
      py::arg("data"), py::arg("rad_per_count"), py::arg("rad_s_per_unit"), py::arg("zero_offset"),
      "(q [rad], qd [rad/s]) of a TPDO2.");
  m.def(
      "cia402_encode_tpdo1",
      [](cv::Integer<std::int64_t> statusword, cv::Integer<std::int64_t> per_mille) {
        std::uint8_t d[co::kTpdo1Size];
        co::encode_tpdo1(static_cast<std::uint16_t>(field(statusword, 0, 0xFFFF, "statusword")),
                         static_cast<std::int16_t>(field(per_mille, -32768, 32767, "per_mille")), d);
        return out(d, co::kTpdo1Size);
      },
      py::arg("statusword"), py::arg("per_mille"), "A drive's TPDO1: statusword, torque actual [per mille].");
  m.def(
      "cia402_encode_tpdo2",
      [](cv::Integer<std::int64_t> position, cv::Integer<std::int64_t> velocity) {
        std::uint8_t d[co::kTpdo2Size];
        const std::int64_t lo = INT32_MIN, hi = INT32_MAX;
        co::encode_tpdo2(static_cast<std::int32_t>(field(position, lo, hi, "position")),
                         static_cast<std::int32_t>(field(velocity, lo, hi, "velocity")), d);
        return out(d, co::kTpdo2Size);
      },
      py::arg("position"), py::arg("velocity"), "A drive's TPDO2: position and velocity actual [counts].");
  m.def(
      "cia402_controlword_sdo",
      [](cv::Integer<std::int64_t> controlword) {
        std::uint8_t d[co::kSdoSize];
        co::encode_controlword_sdo(static_cast<std::uint16_t>(field(controlword, 0, 0xFFFF, "controlword")), d);
        return out(d, co::kSdoSize);
      },
      py::arg("controlword"), "The expedited SDO download of the controlword (0x6040:00), 8 bytes.");
  m.attr("CIA402_ENABLE_OPERATION") = co::kEnableOperation;
  m.attr("CIA402_DISABLE_OPERATION") = co::kDisableOperation;
  m.def(
      "cia402_drive_fault",
      [](cv::Integer<std::int64_t> statusword, bool expect_enabled) {
        return co::drive_fault(static_cast<std::uint16_t>(field(statusword, 0, 0xFFFF, "statusword")), expect_enabled);
      },
      py::arg("statusword"), py::arg("expect_enabled"),
      "A drive fault in the statusword: its fault bit, or, expect_enabled, not 'operation enabled'.");
  m.def(
      "ft_frame",
      [](const py::bytes& data, double scale, bool big_endian) {
        const std::string s = frame(data, co::kFtSize, "an F/T frame");
        return cv::to_numpy(co::decode_ft(bytes_of(s), scale, big_endian));
      },
      py::arg("data"), py::arg("scale"), py::arg("big_endian"),
      "(3,) the frame's 3 int16 counts times scale [N or N m per count].");
  m.def(
      "encode_ft_frame",
      [](const std::vector<cv::Integer<std::int64_t>>& counts, bool big_endian) {
        if (counts.size() != 3) throw py::value_error("counts must hold 3 integers");
        std::int16_t c[3];
        for (int k = 0; k < 3; ++k) c[k] = static_cast<std::int16_t>(field(counts[k], -32768, 32767, "counts"));
        std::uint8_t d[co::kFtSize];
        co::encode_ft(c, big_endian, d);
        return out(d, co::kFtSize);
      },
      py::arg("counts"), py::arg("big_endian"), "An F/T frame of 3 int16 counts.");
}

void bind_damiao(py::module_& m) {
  namespace dm = telesar::damiao;
  m.attr("DAMIAO_BITS") = py::make_tuple(dm::kPBits, dm::kVBits, dm::kKpBits, dm::kKdBits, dm::kTBits);
  m.attr("DAMIAO_KP_MAX") = dm::kKpMax;
  m.attr("DAMIAO_KD_MAX") = dm::kKdMax;
  m.def(
      "damiao_encode_mit",
      [](double p, double v, double kp, double kd, double tau, double p_max, double v_max, double t_max) {
        std::uint8_t d[dm::kFrameSize];
        dm::encode_mit(finite(p, "p"), finite(v, "v"), finite(kp, "kp"), finite(kd, "kd"), finite(tau, "tau"),
                       limits(p_max, v_max, t_max), d);
        return out(d, dm::kFrameSize);
      },
      py::arg("p"), py::arg("v"), py::arg("kp"), py::arg("kd"), py::arg("tau"), py::arg("p_max"), py::arg("v_max"),
      py::arg("t_max"), "A MIT command's 8 bytes (each value clamped to its range and truncated).");
  m.def(
      "damiao_encode_torque",
      [](double tau, double p_max, double v_max, double t_max) {
        std::uint8_t d[dm::kFrameSize];
        dm::encode_torque(finite(tau, "tau"), limits(p_max, v_max, t_max), d);
        return out(d, dm::kFrameSize);
      },
      py::arg("tau"), py::arg("p_max"), py::arg("v_max"), py::arg("t_max"),
      "A pure-torque MIT command: p = v = kp = kd = 0, t_ff the grid point nearest tau [N m].");
  m.def(
      "damiao_torque_code",
      [](double tau, double p_max, double v_max, double t_max) {
        return dm::torque_code(finite(tau, "tau"), limits(p_max, v_max, t_max));
      },
      py::arg("tau"), py::arg("p_max"), py::arg("v_max"), py::arg("t_max"),
      "The 12-bit code of the torque grid point nearest tau [N m] (clamped to +-t_max).");
  m.def(
      "damiao_decode_mit",
      [](const py::bytes& data, double p_max, double v_max, double t_max) {
        const std::string s = frame(data, dm::kFrameSize, "a MIT command");
        const dm::Command c = dm::decode_mit(bytes_of(s), limits(p_max, v_max, t_max));
        return py::make_tuple(c.p, c.v, c.kp, c.kd, c.tau);
      },
      py::arg("data"), py::arg("p_max"), py::arg("v_max"), py::arg("t_max"),
      "(p [rad], v [rad/s], kp, kd, tau [N m]) of a MIT command as the motor reads it.");
  m.def(
      "damiao_decode_feedback",
      [](const py::bytes& data, double p_max, double v_max, double t_max) {
        const std::string s = frame(data, dm::kFrameSize, "a feedback frame");
        const dm::Feedback f = dm::decode_feedback(bytes_of(s), limits(p_max, v_max, t_max));
        return py::make_tuple(f.motor_id, f.state, f.p, f.v, f.tau, f.t_mos, f.t_rotor);
      },
      py::arg("data"), py::arg("p_max"), py::arg("v_max"), py::arg("t_max"),
      "(motor_id, state, p [rad], v [rad/s], tau [N m], t_mos, t_rotor [degC]) of a feedback frame.");
  m.def(
      "damiao_drive_fault",
      [](cv::Integer<std::int64_t> state, bool expect_enabled) {
        return dm::drive_fault(static_cast<int>(field(state, 0, 15, "state")), expect_enabled);
      },
      py::arg("state"), py::arg("expect_enabled"),
      "A motor fault in its state: a fault code (>= 0x8), or, expect_enabled, not enabled.");
  m.def(
      "damiao_float_to_uint",
      [](double x, double lo, double hi, cv::Int bits) {
        return dm::float_to_uint(finite(x, "x"), lo, hi, static_cast<int>(field(bits, 1, 16, "bits")));
      },
      py::arg("x"), py::arg("x_min"), py::arg("x_max"), py::arg("bits"),
      "The host's map: x clamped to [x_min, x_max], scaled to 2^bits - 1, truncated.");
  m.def(
      "damiao_uint_to_float",
      [](cv::Integer<std::int64_t> u, double lo, double hi, cv::Int bits) {
        const int b = static_cast<int>(field(bits, 1, 16, "bits"));
        return dm::uint_to_float(static_cast<std::uint32_t>(field(u, 0, (1 << b) - 1, "u")), lo, hi, b);
      },
      py::arg("u"), py::arg("x_min"), py::arg("x_max"), py::arg("bits"), "The inverse map: u / (2^bits - 1) of the range.");
}

}  // namespace protocol_binding

void bind_protocol(py::module_& m) {
  protocol_binding::bind_cia402(m);
  protocol_binding::bind_damiao(m);
}
