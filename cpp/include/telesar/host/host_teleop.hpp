// The teleoperation part of the host's tick: the master's UDP stream read (at most
// max_per_poll datagrams, checked by MasterReceiver) and the slave side of the
// teleop tick (TeleopTick: blend, feed-forward, elbow swivel estimate, yaw mapping
// with bounded IK) giving the impedance target. No allocation in step().
#pragma once

#include <cstdint>
#include <memory>

#include "telesar/impedance.hpp"
#include "telesar/master_stream.hpp"
#include "telesar/teleop.hpp"

namespace telesar::host {

class HostTeleop {
 public:
  // udp_fd: a bound non-blocking UDP socket (not owned); stale_after [s] without a
  // valid packet (after grace [s] from the start) is kMasterStale; X_world_master: the
  // master frame in the slave's world (the calibration); estimator and mapping
  // (nullptr: no yaw) are copied. Throws std::invalid_argument on bad settings.
  HostTeleop(int udp_fd, const MasterLimits& limits, double stale_after, double grace, const Pose& X_world_master,
             const TeleopSettings& settings, const SwivelEstimator& estimator, const YawMapping* mapping);

  // One tick at host time t [s], teleop time t_teleop [s] (since the start), the
  // measured joints q: updates target (when a sample exists) and returns fault bits.
  std::uint32_t step(double t, double t_teleop, const VectorXq& q, ImpedanceTarget& target, bool& has_target);

  const MasterReceiver& master() const { return master_; }
  std::int64_t poll_ns() const { return poll_ns_; }  // [ns] the last step's datagram reads
  const TeleopTick& teleop() const { return *tick_; }

 private:
  int fd_;
  MasterReceiver master_;
  double stale_after_, grace_;
  Pose X_world_master_;
  SwivelEstimator estimator_;
  std::unique_ptr<YawMapping> mapping_;
  std::unique_ptr<TeleopTick> tick_;
  std::int64_t poll_ns_ = 0;
};

}  // namespace telesar::host
