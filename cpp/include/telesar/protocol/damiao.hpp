// The bytes of a Damiao motor in MIT mode (telesar.hw.damiao; the vendor's manual and OpenArm's
// openarm_can): one code for the Python driver (DamiaoArm), the simulated motor and the C++ host.
//
//   command   p[15:8] p[7:0] v[11:4] v[3:0]|kp[11:8] kp[7:0] kd[11:4] kd[3:0]|t[11:8] t[7:0]
//   feedback  id|state<<4 p[15:8] p[7:0] v[11:4] v[3:0]|t[11:8] t[7:0] t_mos t_rotor
//
// Each field maps [lo, hi] onto 2^bits - 1 codes: the host's map clamps and truncates
// (openarm_can double_to_uint), the inverse is u / (2^bits - 1) of the range. The values are
// the caller's to check (telesar.hw.damiao refuses what the motor would misread); these
// functions clamp, never throw, never allocate.
#pragma once

#include <cstdint>

namespace telesar::damiao {

inline constexpr int kFrameSize = 8;
inline constexpr int kPBits = 16, kVBits = 12, kKpBits = 12, kKdBits = 12, kTBits = 12;
inline constexpr double kKpMax = 500.0, kKdMax = 5.0;  // [N m/rad], [N m s/rad]
inline constexpr int kEnabled = 0x1, kFaultMin = 0x8;  // feedback states

// The MIT ranges: position [-p_max, p_max] [rad], velocity [rad/s], torque [N m].
struct MotorLimits {
  double p_max = 12.5, v_max = 30.0, t_max = 10.0;
};

// x clamped to [lo, hi], scaled to 2^bits - 1 and truncated; its inverse.
std::uint32_t float_to_uint(double x, double lo, double hi, int bits);
double uint_to_float(std::uint32_t u, double lo, double hi, int bits);

// The 12-bit code of the torque grid point nearest tau [N m] (clamped to +-t_max).
std::uint32_t torque_code(double tau, const MotorLimits& limits);

// A MIT command of five codes (p 16 bits, the others 12).
void pack_mit(std::uint32_t pu, std::uint32_t vu, std::uint32_t kpu, std::uint32_t kdu, std::uint32_t tu,
              std::uint8_t* out);
// A MIT command of p [rad], v [rad/s], kp [N m/rad], kd [N m s/rad], tau [N m].
void encode_mit(double p, double v, double kp, double kd, double tau, const MotorLimits& limits, std::uint8_t* out);
// A pure-torque command: p = v = 0, kp = kd = 0, t_ff the grid point nearest tau [N m].
void encode_torque(double tau, const MotorLimits& limits, std::uint8_t* out);

struct Command {
  double p = 0.0, v = 0.0, kp = 0.0, kd = 0.0, tau = 0.0;
};
// A command as the motor reads it.
Command decode_mit(const std::uint8_t* data, const MotorLimits& limits);

struct Feedback {
  int motor_id = 0;             // the CAN id's low 4 bits
  int state = 0;                // 0 disabled, 1 enabled, 0x8.. faults
  double p = 0.0, v = 0.0, tau = 0.0;  // [rad, rad/s, N m] motor side
  int t_mos = 0, t_rotor = 0;   // [degC]
};
Feedback decode_feedback(const std::uint8_t* data, const MotorLimits& limits);

// A motor fault in its feedback's state: a fault code, or, where it should be enabled
// (expect_enabled), any other state.
bool drive_fault(int state, bool expect_enabled);

}  // namespace telesar::damiao
