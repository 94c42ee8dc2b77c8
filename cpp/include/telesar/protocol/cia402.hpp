// The bytes of a CiA 402 drive's cycle in cyclic synchronous torque (telesar.hw.cia402's PDO
// map) and of the wrist F/T sensor's frames: one code for the Python driver (CanArm), the
// simulated drives and the C++ host. Little endian, as CANopen (CiA 301) sends them.
//
//   RPDO1 (0x200 + node)  controlword 0x6040 (u16), target torque 0x6071 (i16, per mille)
//   TPDO1 (0x180 + node)  statusword 0x6041 (u16), torque actual 0x6077 (i16, per mille)
//   TPDO2 (0x280 + node)  position actual 0x6064 (i32, counts), velocity actual 0x606C (i32)
//   F/T   (two ids)        force or torque: 3 x i16 counts, little or big endian
// No allocation, no throw: the caller checks a frame's length (the k*Size constants).
#pragma once

#include <cstdint>

#include "telesar/types.hpp"

namespace telesar::cia402 {

inline constexpr int kRpdo1Size = 4, kTpdo1Size = 4, kTpdo2Size = 8, kFtSize = 6, kSdoSize = 8;
// Controlwords: "enable operation" (the torque applies), "disable operation" (switched on: the
// drive brakes, its power stage off).
inline constexpr std::uint16_t kEnableOperation = 0x000F, kDisableOperation = 0x0007;

// A joint's units (signs included): [rad] per count, [rad/s] per velocity unit, [N m] per per
// mille of the rated torque, and the joint angle [rad] at count 0.
struct Units {
  double rad_per_count = 0.0;
  double rad_s_per_unit = 0.0;
  double nm_per_mille = 0.0;
  double zero_offset = 0.0;
};

// tau [N m] as per mille of the rated torque: rounded half to even, saturated to int16.
std::int16_t torque_per_mille(double tau, double nm_per_mille);

// RPDO1: the controlword and the target torque tau [N m] (torque_per_mille).
void encode_rpdo1(std::uint16_t controlword, double tau, double nm_per_mille, std::uint8_t* out);

// TPDO1: the statusword and the measured torque [N m].
void decode_tpdo1(const std::uint8_t* data, double nm_per_mille, std::uint16_t& statusword, double& tau);
void encode_tpdo1(std::uint16_t statusword, std::int16_t torque_per_mille, std::uint8_t* out);

// TPDO2: the joint angle q [rad] and speed qd [rad/s].
void decode_tpdo2(const std::uint8_t* data, const Units& units, double& q, double& qd);
void encode_tpdo2(std::int32_t position, std::int32_t velocity, std::uint8_t* out);

// A drive fault in the statusword: its fault bit (FAULT, FAULT REACTION ACTIVE), or, where the
// drive should be in "operation enabled" (expect_enabled), any other state (mask 0x6F).
bool drive_fault(std::uint16_t statusword, bool expect_enabled);

// The expedited SDO download of the controlword (0x6040:00): what a drive that is not
// NMT-operational (and so ignores PDOs) takes.
void encode_controlword_sdo(std::uint16_t controlword, std::uint8_t* out);

// An F/T frame: 3 counts times scale [N or N m per count].
Vector3d decode_ft(const std::uint8_t* data, double scale, bool big_endian);
void encode_ft(const std::int16_t counts[3], bool big_endian, std::uint8_t* out);

}  // namespace telesar::cia402
