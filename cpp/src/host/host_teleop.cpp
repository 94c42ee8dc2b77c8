#include "telesar/host/host_teleop.hpp"

#include <time.h>

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>

#include "telesar/safety.hpp"

namespace telesar::host {
namespace {

std::unique_ptr<YawMapping> copy_mapping(const YawMapping* mapping) {
  if (mapping == nullptr) return nullptr;
  if (const auto* m = dynamic_cast<const SwivelMapping*>(mapping)) return std::make_unique<SwivelMapping>(*m);
  if (const auto* m = dynamic_cast<const PaperMapping*>(mapping)) return std::make_unique<PaperMapping>(*m);
  throw std::invalid_argument("HostTeleop: the mapping must be a SwivelMapping or a PaperMapping");
}

}  // namespace

HostTeleop::HostTeleop(int udp_fd, const MasterLimits& limits, double stale_after, double grace,
                       const Pose& X_world_master, const TeleopSettings& settings, const SwivelEstimator& estimator,
                       const YawMapping* mapping)
    : fd_(udp_fd),
      master_(limits),
      stale_after_(stale_after),
      grace_(grace),
      X_world_master_(X_world_master),
      estimator_(estimator),
      mapping_(copy_mapping(mapping)) {
  if (udp_fd < 0) throw std::invalid_argument("HostTeleop: udp_fd must be an open socket");
  if (!(std::isfinite(stale_after) && stale_after > 0.0) || !(std::isfinite(grace) && grace >= 0.0))
    throw std::invalid_argument("HostTeleop: stale_after must be > 0 s and grace >= 0 s");
  tick_ = std::make_unique<TeleopTick>(settings, estimator_, mapping_.get());
}

std::uint32_t HostTeleop::step(double t, double t_teleop, const VectorXq& q, ImpedanceTarget& target,
                               bool& has_target) {
  timespec a, b;
  clock_gettime(CLOCK_MONOTONIC, &a);
  master_.poll(fd_, t);
  clock_gettime(CLOCK_MONOTONIC, &b);
  poll_ns_ = (b.tv_sec - a.tv_sec) * 1000000000LL + (b.tv_nsec - a.tv_nsec);
  std::uint32_t faults = 0;
  if (t_teleop > grace_ && master_.stale(t, stale_after_)) faults |= kMasterStale;
  // The master's pose in the slave's world, then the slave side of the teleop tick.
  if (master_.has_sample() && q.allFinite()) {
    const MasterSample& s = master_.latest();
    Pose X;
    X.R = Eigen::Quaterniond(s.quaternion[0], s.quaternion[1], s.quaternion[2], s.quaternion[3]).toRotationMatrix();
    X.p = s.position;
    const TeleopCommand& c = tick_->tick(t_teleop, X_world_master_ * X, s.elbow_accel, q);
    target = c.target;
    has_target = true;
  }
  return faults;
}

}  // namespace telesar::host
