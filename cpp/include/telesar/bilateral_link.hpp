// The bilateral link's packets: each side's pose, twist and measured wrench, one datagram
// per control period in each direction (docs/bilateral.md; telesar.bilateral.link).
//
// Packet (little endian, 264 bytes): magic "TSBL", version u16 (4), side u16 (0: master to
// slave, 1: slave to master), sequence u32, timestamp f64 [s] (the sender's clock), position
// 3 x f64 [m], quaternion (w, x, y, z) 4 x f64, twist [v; w] 6 x f64 [m/s; rad/s], wrench
// [f; t] 6 x f64 [N; N m] (the external wrench the sender measured on its tool or handle,
// about that point), all in the slave's world frame; the operator's elbow accelerometer
// 3 x f64 [m/s^2] in its sensor frame (master to slave; zeros from the slave, or from a
// master without the sensor); the energy the sender's port has put into the link so far,
// translation and rotation, 2 x f64 [J] (the time-domain passivity approach, or the energy of
// the waves sent; zeros without either); the integral of the waves sent [u; w] 6 x f64 (wave
// variables, telesar/wave.hpp; zeros without); CRC-32 (zlib's) of bytes 0..259.
// The receiver keeps the newest valid sample and counts each rejection by reason; it follows
// a restarted sender after `resync_after` packets in order from it, and may bound the pose
// (a workspace sphere, a jump, a speed by the sender's timestamps: LinkLimits, unbounded by
// default). No allocation.
#pragma once

#include <array>
#include <cstdint>
#include <limits>

#include "telesar/master_stream.hpp"
#include "telesar/types.hpp"

namespace telesar {

inline constexpr int kLinkPacketSize = 264;

enum class LinkSide : std::uint16_t { kMasterToSlave = 0, kSlaveToMaster = 1 };

enum LinkReject : int {
  kLinkMalformed = 0,  // size, magic, version or side field
  kLinkCorrupt,        // CRC
  kLinkInvalid,        // non-finite, non-unit quaternion
  kLinkWrongSide,      // a packet of the other direction
  kLinkDuplicate,      // the sequence number of the last accepted packet
  kLinkOutOfOrder,     // behind it (serial-number order, RFC 1982)
  kLinkOutside,        // beyond the workspace sphere
  kLinkJump,           // farther than max_jump from the last accepted position
  kLinkSpeed,          // faster than max_speed by the sender's timestamps
  kLinkRejectCount
};
inline constexpr const char* kLinkRejectNames[kLinkRejectCount] = {
    "malformed", "corrupt", "invalid", "wrong_side", "duplicate", "out_of_order", "outside", "jump", "speed"};

// What a receiver accepts of the sender's tool position (slave world), and how it follows it.
struct LinkLimits {
  static constexpr double kUnbounded = std::numeric_limits<double>::infinity();
  Vector3d workspace_centre = Vector3d::Zero();  // [m]
  double workspace_radius = kUnbounded;           // [m] about the centre
  double max_jump = kUnbounded;                   // [m] between two accepted packets
  double max_speed = kUnbounded;                  // [m/s] by the sender's timestamps
  int resync_after = 5;                           // packets in order from a restarted sender
  int max_per_poll = 16;                          // datagrams read per poll
};

struct LinkSample {
  std::uint32_t seq = 0;
  double timestamp = 0.0;            // [s] the sender's clock
  Pose X;                            // the sender's tool (handle) pose
  Vector6d V = Vector6d::Zero();     // [m/s; rad/s]
  Vector6d F = Vector6d::Zero();     // [N; N m]
  Vector3d f_elbow = Vector3d::Zero();  // [m/s^2] the elbow accelerometer, its sensor frame
  Eigen::Vector2d E_in = Eigen::Vector2d::Zero();  // [J] put into the link: translation, rotation
  Vector6d W = Vector6d::Zero();     // the integral of the waves sent (wave variables)
  double received = 0.0;             // [s] the receiver's clock
};

// Encodes one packet into out (kLinkPacketSize bytes); the rotation is written as a unit
// quaternion (w >= 0).
void encode_link_packet(LinkSide side, std::uint32_t seq, double timestamp, const Pose& X, const Vector6d& V,
                        const Vector6d& F, const Vector3d& f_elbow, const Eigen::Vector2d& E_in, const Vector6d& W,
                        std::uint8_t* out);

class LinkReceiver {
 public:
  // Throws std::invalid_argument on limits not > 0 (NaN included) or counts below 1.
  explicit LinkReceiver(LinkSide expected, const LinkLimits& limits = LinkLimits{});
  // Considers one datagram received at `now` [s]; true if it was accepted (then latest()
  // is its sample).
  bool consider(const std::uint8_t* packet, int size, double now = 0.0);
  // (The host reads the socket: telesar/host/datagram_port.hpp.)
  // No valid packet for stale_after [s] at `now` (or none yet).
  bool stale(double now, double stale_after) const { return !has_ || now - latest_.received > stale_after; }
  bool has_sample() const { return has_; }
  const LinkSample& latest() const { return latest_; }
  long accepted() const { return accepted_; }
  long resyncs() const { return resyncs_; }
  const std::array<long, kLinkRejectCount>& rejected() const { return rejected_; }
  LinkSide expected() const { return expected_; }
  const LinkLimits& limits() const { return limits_; }

 private:
  LinkSide expected_;
  LinkLimits limits_;
  SequenceOrder order_;
  LinkSample latest_;
  bool has_ = false;
  long accepted_ = 0, resyncs_ = 0;
  std::array<long, kLinkRejectCount> rejected_{};
};

}  // namespace telesar
