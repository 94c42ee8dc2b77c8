#include "telesar/protocol/cia402.hpp"

#include <algorithm>
#include <cmath>

#include "telesar/detail/bytes.hpp"

namespace telesar::cia402 {

using detail::load;
using detail::store;

namespace {

std::int16_t i16_big(const std::uint8_t* c) { return static_cast<std::int16_t>(c[0] << 8 | c[1]); }

}  // namespace

std::int16_t torque_per_mille(double tau, double nm_per_mille) {
  const double per_mille = std::nearbyint(tau / nm_per_mille);  // half to even (the default mode), as numpy
  return static_cast<std::int16_t>(std::clamp(per_mille, -32768.0, 32767.0));
}

void encode_rpdo1(std::uint16_t controlword, double tau, double nm_per_mille, std::uint8_t* out) {
  store<std::uint16_t>(out, controlword);
  store<std::int16_t>(out + 2, torque_per_mille(tau, nm_per_mille));
}

void decode_tpdo1(const std::uint8_t* data, double nm_per_mille, std::uint16_t& statusword, double& tau) {
  statusword = load<std::uint16_t>(data);
  tau = static_cast<double>(load<std::int16_t>(data + 2)) * nm_per_mille;
}

void encode_tpdo1(std::uint16_t statusword, std::int16_t torque_per_mille, std::uint8_t* out) {
  store<std::uint16_t>(out, statusword);
  store<std::int16_t>(out + 2, torque_per_mille);
}

void decode_tpdo2(const std::uint8_t* data, const Units& units, double& q, double& qd) {
  q = static_cast<double>(load<std::int32_t>(data)) * units.rad_per_count + units.zero_offset;
  qd = static_cast<double>(load<std::int32_t>(data + 4)) * units.rad_s_per_unit;
}

void encode_tpdo2(std::int32_t position, std::int32_t velocity, std::uint8_t* out) {
  store<std::int32_t>(out, position);
  store<std::int32_t>(out + 4, velocity);
}

bool drive_fault(std::uint16_t statusword, bool expect_enabled) {
  return (statusword & 0x0008) || (expect_enabled && (statusword & 0x6F) != 0x27);
}

void encode_controlword_sdo(std::uint16_t controlword, std::uint8_t* out) {
  const std::uint8_t head[4] = {0x2B, 0x40, 0x60, 0x00};  // download 2 bytes to 0x6040:00
  for (int k = 0; k < 4; ++k) out[k] = head[k];
  store<std::uint16_t>(out + 4, controlword);
  out[6] = out[7] = 0;
}

Vector3d decode_ft(const std::uint8_t* data, double scale, bool big_endian) {
  Vector3d out;
  for (int k = 0; k < 3; ++k) {
    const std::uint8_t* c = data + 2 * k;
    out[k] = static_cast<double>(big_endian ? i16_big(c) : load<std::int16_t>(c)) * scale;
  }
  return out;
}

void encode_ft(const std::int16_t counts[3], bool big_endian, std::uint8_t* out) {
  for (int k = 0; k < 3; ++k) {
    const auto u = static_cast<std::uint16_t>(counts[k]);
    if (big_endian) out[2 * k] = static_cast<std::uint8_t>(u >> 8), out[2 * k + 1] = static_cast<std::uint8_t>(u);
    else store<std::uint16_t>(out + 2 * k, u);
  }
}

}  // namespace telesar::cia402
