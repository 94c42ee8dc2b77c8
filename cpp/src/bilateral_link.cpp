#include "telesar/bilateral_link.hpp"
#include "telesar/detail/bytes.hpp"


#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "telesar/master_stream.hpp"  // crc32

namespace telesar {
namespace {

using detail::load;
using detail::store;

constexpr char kLinkMagic[4] = {'T', 'S', 'B', 'L'};
constexpr std::uint16_t kLinkVersion = 4;
constexpr int kCrcAt = kLinkPacketSize - 4;

// (w, x, y, z) of a rotation matrix, w >= 0 (Shepperd's method).
Eigen::Vector4d quaternion_of(const Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  Eigen::Vector4d out(q.w(), q.x(), q.y(), q.z());
  return out[0] < 0 ? Eigen::Vector4d(-out) : out;
}

}  // namespace

void encode_link_packet(LinkSide side, std::uint32_t seq, double timestamp, const Pose& X, const Vector6d& V,
                        const Vector6d& F, const Vector3d& f_elbow, const Eigen::Vector2d& E_in, const Vector6d& W,
                        std::uint8_t* out) {
  std::memcpy(out, kLinkMagic, 4);
  store<std::uint16_t>(out + 4, kLinkVersion);
  store<std::uint16_t>(out + 6, static_cast<std::uint16_t>(side));
  store<std::uint32_t>(out + 8, seq);
  store<double>(out + 12, timestamp);
  const Eigen::Vector4d q = quaternion_of(X.R);
  for (int k = 0; k < 3; ++k) store<double>(out + 20 + 8 * k, X.p[k]);
  for (int k = 0; k < 4; ++k) store<double>(out + 44 + 8 * k, q[k]);
  for (int k = 0; k < 6; ++k) store<double>(out + 76 + 8 * k, V[k]);
  for (int k = 0; k < 6; ++k) store<double>(out + 124 + 8 * k, F[k]);
  for (int k = 0; k < 3; ++k) store<double>(out + 172 + 8 * k, f_elbow[k]);
  for (int k = 0; k < 2; ++k) store<double>(out + 196 + 8 * k, E_in[k]);
  for (int k = 0; k < 6; ++k) store<double>(out + 212 + 8 * k, W[k]);
  store<std::uint32_t>(out + kCrcAt, crc32(out, kCrcAt));
}

LinkReceiver::LinkReceiver(LinkSide expected, const LinkLimits& limits)
    : expected_(expected), limits_(limits), order_(limits.resync_after) {
  auto positive = [](double x) { return x > 0.0; };  // infinity allowed: unbounded
  if (!positive(limits.workspace_radius) || !positive(limits.max_jump) || !positive(limits.max_speed) ||
      !limits.workspace_centre.allFinite())
    throw std::invalid_argument("workspace_radius, max_jump and max_speed must be > 0, the centre finite");
  if (limits.resync_after < 1 || limits.max_per_poll < 1)
    throw std::invalid_argument("resync_after and max_per_poll must be >= 1");
}

bool LinkReceiver::consider(const std::uint8_t* p, int size, double now) {
  // The frame, its integrity, its values, its direction, then its place in the sequence.
  int reason = -1;
  if (size != kLinkPacketSize || std::memcmp(p, kLinkMagic, 4) != 0 || load<std::uint16_t>(p + 4) != kLinkVersion ||
      load<std::uint16_t>(p + 6) > 1) {
    reason = kLinkMalformed;
  } else if (load<std::uint32_t>(p + kCrcAt) != crc32(p, kCrcAt)) {
    reason = kLinkCorrupt;
  }
  LinkSample s;
  if (reason < 0) {
    s.seq = load<std::uint32_t>(p + 8);
    s.timestamp = load<double>(p + 12);
    Eigen::Vector4d q;
    for (int k = 0; k < 3; ++k) s.X.p[k] = load<double>(p + 20 + 8 * k);
    for (int k = 0; k < 4; ++k) q[k] = load<double>(p + 44 + 8 * k);
    for (int k = 0; k < 6; ++k) s.V[k] = load<double>(p + 76 + 8 * k), s.F[k] = load<double>(p + 124 + 8 * k);
    for (int k = 0; k < 3; ++k) s.f_elbow[k] = load<double>(p + 172 + 8 * k);
    for (int k = 0; k < 2; ++k) s.E_in[k] = load<double>(p + 196 + 8 * k);
    for (int k = 0; k < 6; ++k) s.W[k] = load<double>(p + 212 + 8 * k);
    const bool finite = std::isfinite(s.timestamp) && s.X.p.allFinite() && q.allFinite() && s.V.allFinite() &&
                        s.F.allFinite() && s.f_elbow.allFinite() && s.E_in.allFinite() && s.W.allFinite();
    if (!finite || std::abs(q.norm() - 1.0) > 1e-6) {
      reason = kLinkInvalid;
    } else if (load<std::uint16_t>(p + 6) != static_cast<std::uint16_t>(expected_)) {
      reason = kLinkWrongSide;
    } else if ((s.X.p - limits_.workspace_centre).norm() > limits_.workspace_radius) {
      reason = kLinkOutside;
    } else {
      // Its place in the sequence (a restarted sender followed again), then its motion.
      const SequenceOrder::Verdict o = order_.check(has_, latest_.seq, s.seq);
      const bool resync = o == SequenceOrder::kRestart;
      if (o == SequenceOrder::kRepeat) reason = kLinkDuplicate;
      else if (o == SequenceOrder::kBehind) reason = kLinkOutOfOrder;
      if (reason < 0 && has_) {
        const double step = (s.X.p - latest_.X.p).norm();
        const double dt = std::max(s.timestamp - latest_.timestamp, 0.0);
        if (step > limits_.max_jump) reason = kLinkJump;
        else if (!resync && step > limits_.max_speed * dt + 1e-9) reason = kLinkSpeed;
      }
      if (reason < 0 && resync) ++resyncs_;
    }
    if (reason < 0) s.X.R = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
  }
  if (reason >= 0) {
    ++rejected_[static_cast<std::size_t>(reason)];
    return false;
  }
  s.received = now;
  latest_ = s;
  has_ = true;
  ++accepted_;
  return true;
}

}  // namespace telesar
