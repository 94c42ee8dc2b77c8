// What the C++ CAN host needs to know about the bus set-up: ports, drives
// (node ids and unit factors, as the SDO set-up found them), the wrist F/T
// sensor's frames, the host heartbeat and the control period. SI units.
#pragma once

#include <cstdint>
#include <vector>

#include "telesar/types.hpp"

namespace telesar::host {

// One CAN port: a descriptor carrying struct can_frame (see can_port.hpp).
struct PortConfig {
  int fd = -1;
  bool fd_frames = false;  // also accept struct canfd_frame
};

// One CiA 402 drive (joint i of the arm is drives[i]) with the PDOs of cia402.py:
// RPDO1 0x200+node "<Hh" (controlword, target torque [per mille]);
// TPDO1 0x180+node "<Hh" (statusword, torque actual [per mille]);
// TPDO2 0x280+node "<ii" (position [counts], velocity [drive units]).
struct DriveConfig {
  int port = 0;                 // index into HostConfig::ports
  int node_id = 1;              // 1..127
  double rad_per_count = 0.0;   // [rad of the joint] per position count (sign included)
  double rad_s_per_unit = 0.0;  // [rad/s of the joint] per velocity unit
  double nm_per_mille = 0.0;    // [N m of the joint] per per-mille of target/actual torque (sign included)
  double zero_offset = 0.0;     // [rad] joint angle at count 0
};

// The wrist F/T sensor: two frames of 3 x int16 (force, torque) on one port.
struct FtConfig {
  int port = -1;              // -1: no sensor
  std::uint32_t force_id = 0;
  std::uint32_t torque_id = 0;
  double force_scale = 0.0;   // [N per count]
  double torque_scale = 0.0;  // [N m per count]
  bool big_endian = false;
};

struct HostConfig {
  std::vector<PortConfig> ports;
  std::vector<DriveConfig> drives;  // one per joint, in joint order
  FtConfig ft;
  int host_node_id = 127;         // the host heartbeat is 0x700 + id, data [0x05]
  int heartbeat_every = 10;       // [ticks] between host heartbeats (sent when cycle % N == 0)
  int heartbeat_lost_ticks = 300; // [ticks] without a drive heartbeat before kHeartbeatLost
  double dt = 1e-3;               // [s] control period
  std::int64_t first_cycle = 0;   // cycle counter at take-over (heartbeat phase; CanArm.cycle)
  int ring_capacity = 4096;       // records kept for Python (rounded up to a power of two)
};

// Throws std::invalid_argument naming the field unless the configuration is
// usable for an arm of dof joints (ports valid, node ids unique per port,
// factors finite and non-zero, F/T ids distinct from the drives' ids, ...).
void validate_host_config(const HostConfig& config, int dof);

}  // namespace telesar::host
