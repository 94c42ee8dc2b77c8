#include "telesar/protocol/damiao.hpp"

#include <algorithm>
#include <cmath>

namespace telesar::damiao {

namespace {

double full(int bits) { return static_cast<double>((1u << bits) - 1u); }

}  // namespace

std::uint32_t float_to_uint(double x, double lo, double hi, int bits) {
  return static_cast<std::uint32_t>((std::clamp(x, lo, hi) - lo) / (hi - lo) * full(bits));
}

double uint_to_float(std::uint32_t u, double lo, double hi, int bits) {
  return static_cast<double>(u) / full(bits) * (hi - lo) + lo;
}

std::uint32_t torque_code(double tau, const MotorLimits& limits) {
  const double x = std::clamp(tau, -limits.t_max, limits.t_max);
  return static_cast<std::uint32_t>(std::nearbyint((x + limits.t_max) / (2.0 * limits.t_max) * full(kTBits)));
}

void pack_mit(std::uint32_t pu, std::uint32_t vu, std::uint32_t kpu, std::uint32_t kdu, std::uint32_t tu,
              std::uint8_t* out) {
  out[0] = static_cast<std::uint8_t>(pu >> 8), out[1] = static_cast<std::uint8_t>(pu & 0xFF);
  out[2] = static_cast<std::uint8_t>(vu >> 4);
  out[3] = static_cast<std::uint8_t>((vu & 0xF) << 4 | kpu >> 8), out[4] = static_cast<std::uint8_t>(kpu & 0xFF);
  out[5] = static_cast<std::uint8_t>(kdu >> 4);
  out[6] = static_cast<std::uint8_t>((kdu & 0xF) << 4 | tu >> 8), out[7] = static_cast<std::uint8_t>(tu & 0xFF);
}

void encode_mit(double p, double v, double kp, double kd, double tau, const MotorLimits& L, std::uint8_t* out) {
  pack_mit(float_to_uint(p, -L.p_max, L.p_max, kPBits), float_to_uint(v, -L.v_max, L.v_max, kVBits),
           float_to_uint(kp, 0.0, kKpMax, kKpBits), float_to_uint(kd, 0.0, kKdMax, kKdBits),
           float_to_uint(tau, -L.t_max, L.t_max, kTBits), out);
}

void encode_torque(double tau, const MotorLimits& L, std::uint8_t* out) {
  pack_mit(float_to_uint(0.0, -L.p_max, L.p_max, kPBits), float_to_uint(0.0, -L.v_max, L.v_max, kVBits), 0, 0,
           torque_code(tau, L), out);
}

Command decode_mit(const std::uint8_t* d, const MotorLimits& L) {
  Command c;
  c.p = uint_to_float(static_cast<std::uint32_t>(d[0] << 8 | d[1]), -L.p_max, L.p_max, kPBits);
  c.v = uint_to_float(static_cast<std::uint32_t>(d[2] << 4 | d[3] >> 4), -L.v_max, L.v_max, kVBits);
  c.kp = uint_to_float(static_cast<std::uint32_t>((d[3] & 0xF) << 8 | d[4]), 0.0, kKpMax, kKpBits);
  c.kd = uint_to_float(static_cast<std::uint32_t>(d[5] << 4 | d[6] >> 4), 0.0, kKdMax, kKdBits);
  c.tau = uint_to_float(static_cast<std::uint32_t>((d[6] & 0xF) << 8 | d[7]), -L.t_max, L.t_max, kTBits);
  return c;
}

Feedback decode_feedback(const std::uint8_t* d, const MotorLimits& L) {
  Feedback f;
  f.motor_id = d[0] & 0xF, f.state = d[0] >> 4;
  f.p = uint_to_float(static_cast<std::uint32_t>(d[1] << 8 | d[2]), -L.p_max, L.p_max, kPBits);
  f.v = uint_to_float(static_cast<std::uint32_t>(d[3] << 4 | d[4] >> 4), -L.v_max, L.v_max, kVBits);
  f.tau = uint_to_float(static_cast<std::uint32_t>((d[4] & 0x0F) << 8 | d[5]), -L.t_max, L.t_max, kTBits);
  f.t_mos = d[6], f.t_rotor = d[7];
  return f;
}

bool drive_fault(int state, bool expect_enabled) {
  return state >= kFaultMin || (expect_enabled && state != kEnabled);
}

}  // namespace telesar::damiao
