// The C++ CAN host's shared pieces (private to cpp/src/host): the CANopen ids, what an id is
// on a port, the clock.
#pragma once

#include <time.h>

#include <cstdint>

#include "telesar/host/host_config.hpp"

namespace telesar::host::detail {

// CANopen ids (CiA 301) and the PDOs of telesar.hw.cia402; NMT's "operational".
inline constexpr std::uint32_t kSync = 0x080, kEmcy = 0x080, kTpdo1 = 0x180, kRpdo1 = 0x200, kTpdo2 = 0x280;
inline constexpr std::uint32_t kSdoRx = 0x600, kHeartbeat = 0x700;
inline constexpr int kNmtOperational = 0x05;
// What an id is on a port (lookup table entries: kind << 8 | index): the F/T sensor's frames,
// or a drive's route (kDriveOf + its `what`, the index its joint).
enum Kind : std::int32_t { kNone = 0, kFtForce, kFtTorque, kDriveOf };

inline std::int64_t now_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

}  // namespace telesar::host::detail
