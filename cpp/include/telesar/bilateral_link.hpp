// The bilateral link's packets: each side's pose, twist and measured wrench, one datagram
// per control period in each direction (docs/bilateral.md; telesar.bilateral.link).
//
// Packet (little endian, 200 bytes): magic "TSBL", version u16 (2), side u16 (0: master to
// slave, 1: slave to master), sequence u32, timestamp f64 [s] (the sender's clock), position
// 3 x f64 [m], quaternion (w, x, y, z) 4 x f64, twist [v; w] 6 x f64 [m/s; rad/s], wrench
// [f; t] 6 x f64 [N; N m] (the external wrench the sender measured on its tool or handle,
// about that point), all in the slave's world frame; the operator's elbow accelerometer
// 3 x f64 [m/s^2] in its sensor frame (master to slave; zeros from the slave, or from a
// master without the sensor); CRC-32 (zlib's) of bytes 0..195.
// The receiver keeps the newest valid sample and counts each rejection by reason. No
// allocation.
#pragma once

#include <array>
#include <cstdint>

#include "telesar/types.hpp"

namespace telesar {

inline constexpr int kLinkPacketSize = 200;

enum class LinkSide : std::uint16_t { kMasterToSlave = 0, kSlaveToMaster = 1 };

enum LinkReject : int {
  kLinkMalformed = 0,  // size, magic, version or side field
  kLinkCorrupt,        // CRC
  kLinkInvalid,        // non-finite, non-unit quaternion
  kLinkWrongSide,      // a packet of the other direction
  kLinkDuplicate,      // the sequence number of the last accepted packet
  kLinkOutOfOrder,     // behind it (serial-number order, RFC 1982)
  kLinkRejectCount
};
inline constexpr const char* kLinkRejectNames[kLinkRejectCount] = {"malformed",  "corrupt",   "invalid",
                                                                   "wrong_side", "duplicate", "out_of_order"};

struct LinkSample {
  std::uint32_t seq = 0;
  double timestamp = 0.0;            // [s] the sender's clock
  Pose X;                            // the sender's tool (handle) pose
  Vector6d V = Vector6d::Zero();     // [m/s; rad/s]
  Vector6d F = Vector6d::Zero();     // [N; N m]
  Vector3d f_elbow = Vector3d::Zero();  // [m/s^2] the elbow accelerometer, its sensor frame
};

// Encodes one packet into out (kLinkPacketSize bytes); the rotation is written as a unit
// quaternion (w >= 0).
void encode_link_packet(LinkSide side, std::uint32_t seq, double timestamp, const Pose& X, const Vector6d& V,
                        const Vector6d& F, const Vector3d& f_elbow, std::uint8_t* out);

class LinkReceiver {
 public:
  explicit LinkReceiver(LinkSide expected) : expected_(expected) {}
  // Considers one datagram; true if it was accepted (then latest() is its sample).
  bool consider(const std::uint8_t* packet, int size);
  bool has_sample() const { return has_; }
  const LinkSample& latest() const { return latest_; }
  long accepted() const { return accepted_; }
  const std::array<long, kLinkRejectCount>& rejected() const { return rejected_; }
  LinkSide expected() const { return expected_; }

 private:
  LinkSide expected_;
  LinkSample latest_;
  bool has_ = false;
  long accepted_ = 0;
  std::array<long, kLinkRejectCount> rejected_{};
};

}  // namespace telesar
