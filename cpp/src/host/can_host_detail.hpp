// The C++ CAN host's shared pieces (private to cpp/src/host): the CANopen ids, what an id is
// on a port, the drives' codec settings from their configuration, the clock.
#pragma once

#include <time.h>

#include <cstdint>

#include "telesar/host/host_config.hpp"
#include "telesar/protocol/cia402.hpp"
#include "telesar/protocol/damiao.hpp"

namespace telesar::host::detail {

// CANopen ids (CiA 301) and the PDOs of telesar.hw.cia402.
inline constexpr std::uint32_t kSync = 0x080, kEmcy = 0x080, kTpdo1 = 0x180, kRpdo1 = 0x200, kTpdo2 = 0x280;
inline constexpr std::uint32_t kSdoRx = 0x600, kHeartbeat = 0x700;
inline constexpr int kNmtOperational = 0x05;
// What an id is on a port (lookup table entries: kind << 8 | index).
enum Kind : std::int32_t { kNone = 0, kTpdo1Of, kTpdo2Of, kEmcyOf, kHeartbeatOf, kFtForce, kFtTorque, kDamiaoOf };
inline constexpr int kDamiaoEnabled = damiao::kEnabled;

inline damiao::MotorLimits motor_limits(const DriveConfig& d) { return {d.p_max, d.v_max, d.t_max}; }
inline cia402::Units units(const DriveConfig& d) { return {d.rad_per_count, d.rad_s_per_unit, d.nm_per_mille, d.zero_offset}; }

inline std::int64_t now_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

inline std::uint16_t u16(const std::uint8_t* d) { return static_cast<std::uint16_t>(d[0] | d[1] << 8); }

}  // namespace telesar::host::detail
