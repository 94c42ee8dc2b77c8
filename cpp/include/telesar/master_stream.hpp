// The master's stream to the slave: UDP datagrams decoded and checked, one poll per tick.
//
// Packet (little endian, 104 bytes): magic "TSMS", version u16 (1), flags u16,
// sequence u32, timestamp f64 [s] (the sender's clock), hand position 3 x f64 [m]
// (master frame), hand quaternion (w, x, y, z) 4 x f64, elbow accelerometer
// 3 x f64 [m/s^2], CRC-32 (zlib's) of bytes 0..99. The receiver keeps the newest
// valid sample and counts each rejection by reason (MasterReject); it follows a
// restarted master after `resync_after` packets in order from the new stream,
// and reads at most `max_per_poll` datagrams per poll. No allocation.
#pragma once


#include <array>
#include <cstdint>

#include <Eigen/Core>

namespace telesar {

inline constexpr int kMasterPacketSize = 104;

enum MasterReject : int {
  kMalformed = 0,   // size, magic or version
  kCorrupt,         // CRC
  kInvalid,         // non-finite, non-unit quaternion
  kOutside,         // hand beyond the workspace sphere
  kDuplicate,       // the sequence number of the last accepted packet
  kOutOfOrder,      // behind it (serial-number order)
  kJump,            // farther than max_jump from the last accepted pose
  kSpeed,           // faster than max_speed by the sender's timestamps
  kMasterRejectCount
};
inline constexpr const char* kMasterRejectNames[kMasterRejectCount] = {
    "malformed", "corrupt", "invalid", "outside", "duplicate", "out_of_order", "jump", "speed"};

struct MasterSample {
  std::uint32_t seq = 0;
  double timestamp = 0.0;             // [s] sender's clock
  Eigen::Vector3d position;           // [m] master frame
  Eigen::Vector4d quaternion;         // (w, x, y, z)
  Eigen::Vector3d elbow_accel;        // [m/s^2] sensor frame
  double received = 0.0;              // [s] receiver's clock
};

struct MasterLimits {
  double workspace_radius = 1.0;  // [m] about the master's origin (the operator's shoulder)
  double max_jump = 0.5;          // [m] between two accepted packets
  double max_speed = 3.0;         // [m/s] of the hand
  int resync_after = 5;           // packets in order from a restarted master
  int max_per_poll = 16;          // datagrams read per poll
};

// A stream's sequence numbers in serial-number order (RFC 1982, a wrap of the u32 is in
// order): a packet follows the last accepted one, repeats it or is behind it; a sender that
// restarted (its numbers behind) is followed again after `resync_after` packets in order
// from it. Shared by the master stream and the bilateral link.
class SequenceOrder {
 public:
  enum Verdict { kFollows, kRepeat, kBehind, kRestart };
  explicit SequenceOrder(int resync_after) : resync_after_(resync_after) {}
  // seq against the last accepted number `last` (has_last false: none yet, it follows).
  Verdict check(bool has_last, std::uint32_t last, std::uint32_t seq);

 private:
  int resync_after_;
  std::uint32_t new_last_ = 0;
  int new_count_ = 0;  // packets in order from a restarted sender
};

// CRC-32 (zlib's polynomial 0xEDB88320) of n bytes.
std::uint32_t crc32(const std::uint8_t* data, int n);

// Encodes one packet into out (kMasterPacketSize bytes).
void encode_master_packet(std::uint32_t seq, double timestamp, const Eigen::Vector3d& position,
                          const Eigen::Vector4d& quaternion, const Eigen::Vector3d& elbow_accel, std::uint8_t* out);

class MasterReceiver {
 public:
  explicit MasterReceiver(const MasterLimits& limits = MasterLimits{});  // validates the limits

  // Considers one datagram received at `now` [s]; true if it was accepted.
  bool consider(const std::uint8_t* packet, int size, double now);

  // (The host reads the socket: telesar/host/datagram_port.hpp.)
  bool has_sample() const { return has_; }
  const MasterSample& latest() const { return latest_; }
  // No valid packet for stale_after [s] at `now` (or none yet).
  bool stale(double now, double stale_after) const { return !has_ || now - latest_.received > stale_after; }
  long accepted() const { return accepted_; }
  long resyncs() const { return resyncs_; }
  const std::array<long, kMasterRejectCount>& rejected() const { return rejected_; }
  const MasterLimits& limits() const { return limits_; }

 private:
  int order(std::uint32_t seq);  // -1: follows; else a MasterReject, or kMasterRejectCount: resync

  MasterLimits limits_;
  SequenceOrder order_;
  MasterSample latest_;
  bool has_ = false;
  long accepted_ = 0, resyncs_ = 0;
  std::array<long, kMasterRejectCount> rejected_{};
};

}  // namespace telesar
