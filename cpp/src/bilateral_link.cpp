#include "telesar/bilateral_link.hpp"

#include <cmath>
#include <cstring>

#include "telesar/master_stream.hpp"  // crc32

namespace telesar {
namespace {

constexpr char kMagic[4] = {'T', 'S', 'B', 'L'};
constexpr std::uint16_t kVersion = 2;
constexpr int kCrcAt = kLinkPacketSize - 4;

template <typename T>
T load(const std::uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);  // little-endian hosts (x86-64, aarch64)
  return v;
}
template <typename T>
void store(std::uint8_t* p, T v) {
  std::memcpy(p, &v, sizeof v);
}

// (w, x, y, z) of a rotation matrix, w >= 0 (Shepperd's method).
Eigen::Vector4d quaternion_of(const Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  Eigen::Vector4d out(q.w(), q.x(), q.y(), q.z());
  return out[0] < 0 ? Eigen::Vector4d(-out) : out;
}

}  // namespace

void encode_link_packet(LinkSide side, std::uint32_t seq, double timestamp, const Pose& X, const Vector6d& V,
                        const Vector6d& F, const Vector3d& f_elbow, std::uint8_t* out) {
  std::memcpy(out, kMagic, 4);
  store<std::uint16_t>(out + 4, kVersion);
  store<std::uint16_t>(out + 6, static_cast<std::uint16_t>(side));
  store<std::uint32_t>(out + 8, seq);
  store<double>(out + 12, timestamp);
  const Eigen::Vector4d q = quaternion_of(X.R);
  for (int k = 0; k < 3; ++k) store<double>(out + 20 + 8 * k, X.p[k]);
  for (int k = 0; k < 4; ++k) store<double>(out + 44 + 8 * k, q[k]);
  for (int k = 0; k < 6; ++k) store<double>(out + 76 + 8 * k, V[k]);
  for (int k = 0; k < 6; ++k) store<double>(out + 124 + 8 * k, F[k]);
  for (int k = 0; k < 3; ++k) store<double>(out + 172 + 8 * k, f_elbow[k]);
  store<std::uint32_t>(out + kCrcAt, crc32(out, kCrcAt));
}

bool LinkReceiver::consider(const std::uint8_t* p, int size) {
  // The frame, its integrity, its values, its direction, then its place in the sequence.
  int reason = -1;
  if (size != kLinkPacketSize || std::memcmp(p, kMagic, 4) != 0 || load<std::uint16_t>(p + 4) != kVersion ||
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
    const bool finite = std::isfinite(s.timestamp) && s.X.p.allFinite() && q.allFinite() && s.V.allFinite() &&
                        s.F.allFinite() && s.f_elbow.allFinite();
    if (!finite || std::abs(q.norm() - 1.0) > 1e-6) {
      reason = kLinkInvalid;
    } else if (load<std::uint16_t>(p + 6) != static_cast<std::uint16_t>(expected_)) {
      reason = kLinkWrongSide;
    } else if (has_) {
      const std::int32_t ahead = static_cast<std::int32_t>(s.seq - latest_.seq);  // RFC 1982
      if (ahead == 0) reason = kLinkDuplicate;
      else if (ahead < 0) reason = kLinkOutOfOrder;
    }
    if (reason < 0) s.X.R = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
  }
  if (reason >= 0) {
    ++rejected_[static_cast<std::size_t>(reason)];
    return false;
  }
  latest_ = s;
  has_ = true;
  ++accepted_;
  return true;
}

}  // namespace telesar
