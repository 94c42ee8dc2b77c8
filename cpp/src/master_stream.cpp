#include "telesar/master_stream.hpp"
#include "telesar/detail/bytes.hpp"


#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace telesar {
namespace {

using detail::load;
using detail::store;

// The CRC-32 table, built once at compile time.
constexpr std::array<std::uint32_t, 256> crc_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t n = 0; n < 256; ++n) {
    std::uint32_t c = n;
    for (int k = 0; k < 8; ++k) c = c & 1u ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[n] = c;
  }
  return t;
}
constexpr std::array<std::uint32_t, 256> kCrcTable = crc_table();

}  // namespace

std::uint32_t crc32(const std::uint8_t* data, int n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (int i = 0; i < n; ++i) c = kCrcTable[(c ^ data[i]) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

void encode_master_packet(std::uint32_t seq, double timestamp, const Eigen::Vector3d& position,
                          const Eigen::Vector4d& quaternion, const Eigen::Vector3d& elbow_accel, std::uint8_t* out) {
  std::memcpy(out, "TSMS", 4);
  store<std::uint16_t>(out + 4, 1);
  store<std::uint16_t>(out + 6, 0);
  store<std::uint32_t>(out + 8, seq);
  store<double>(out + 12, timestamp);
  for (int i = 0; i < 3; ++i) store<double>(out + 20 + 8 * i, position[i]);
  for (int i = 0; i < 4; ++i) store<double>(out + 44 + 8 * i, quaternion[i]);
  for (int i = 0; i < 3; ++i) store<double>(out + 76 + 8 * i, elbow_accel[i]);
  store<std::uint32_t>(out + 100, crc32(out, 100));
}

MasterReceiver::MasterReceiver(const MasterLimits& limits) : limits_(limits), order_(limits.resync_after) {
  auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  if (!positive(limits.workspace_radius) || !positive(limits.max_jump) || !positive(limits.max_speed))
    throw std::invalid_argument("workspace_radius, max_jump and max_speed must be finite and > 0");
  if (limits.resync_after < 1 || limits.max_per_poll < 1)
    throw std::invalid_argument("resync_after and max_per_poll must be >= 1");
}

SequenceOrder::Verdict SequenceOrder::check(bool has_last, std::uint32_t last, std::uint32_t seq) {
  if (!has_last) return kFollows;
  const std::uint32_t ahead = seq - last;  // serial-number arithmetic (RFC 1982)
  if (ahead != 0 && ahead < (1u << 31)) {
    new_count_ = 0;
    return kFollows;
  }
  if (ahead == 0) return kRepeat;
  // Behind: perhaps a restarted sender; follow it after resync_after packets in order.
  new_count_ = new_count_ > 0 && seq - new_last_ == 1u ? new_count_ + 1 : 1;
  new_last_ = seq;
  if (new_count_ >= resync_after_) {
    new_count_ = 0;
    return kRestart;
  }
  return kBehind;
}

int MasterReceiver::order(std::uint32_t seq) {
  switch (order_.check(has_, latest_.seq, seq)) {
    case SequenceOrder::kFollows: return -1;
    case SequenceOrder::kRepeat: return kDuplicate;
    case SequenceOrder::kBehind: return kOutOfOrder;
    default: return kMasterRejectCount;  // a restarted master followed again
  }
}

bool MasterReceiver::consider(const std::uint8_t* p, int size, double now) {
  int reason = -1;
  double f[10];
  // Format, CRC, values.
  if (size != kMasterPacketSize || std::memcmp(p, "TSMS", 4) != 0 || load<std::uint16_t>(p + 4) != 1) {
    reason = kMalformed;
  } else if (load<std::uint32_t>(p + 100) != crc32(p, 100)) {
    reason = kCorrupt;
  } else {
    bool finite = std::isfinite(load<double>(p + 12));
    for (int i = 0; i < 10; ++i) finite = finite && std::isfinite(f[i] = load<double>(p + 20 + 8 * i));
    const double qn = std::sqrt(f[3] * f[3] + f[4] * f[4] + f[5] * f[5] + f[6] * f[6]);
    if (!finite || std::abs(qn - 1.0) > 1e-3) reason = kInvalid;
  }
  // Workspace, order, jump and speed.
  if (reason < 0) {
    const Eigen::Vector3d position(f[0], f[1], f[2]);
    const double timestamp = load<double>(p + 12);
    if (position.norm() > limits_.workspace_radius) {
      reason = kOutside;
    } else {
      const int o = order(load<std::uint32_t>(p + 8));
      const bool resync = o == kMasterRejectCount;
      reason = resync ? -1 : o;
      if (reason < 0 && has_) {
        const double step = (position - latest_.position).norm();
        const double dt = std::max(timestamp - latest_.timestamp, 0.0);
        if (step > limits_.max_jump) reason = kJump;
        else if (!resync && step > limits_.max_speed * dt + 1e-9) reason = kSpeed;
      }
      if (reason < 0 && resync) ++resyncs_;
    }
  }
  if (reason >= 0) {
    ++rejected_[static_cast<std::size_t>(reason)];
    return false;
  }
  // Accepted: the newest sample.
  latest_.seq = load<std::uint32_t>(p + 8);
  latest_.timestamp = load<double>(p + 12);
  latest_.position = Eigen::Vector3d(f[0], f[1], f[2]);
  latest_.quaternion = Eigen::Vector4d(f[3], f[4], f[5], f[6]);
  latest_.elbow_accel = Eigen::Vector3d(f[7], f[8], f[9]);
  latest_.received = now;
  has_ = true;
  ++accepted_;
  return true;
}

}  // namespace telesar
