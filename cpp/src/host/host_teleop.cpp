#include "telesar/host/host_teleop.hpp"

#include <sys/socket.h>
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

HostTeleop::HostTeleop(int link_fd, const LinkLimits& limits, const BilateralCoupling& coupling, double stale_after,
                       double grace, const Pose& X_world_master, const TeleopSettings& settings,
                       const SwivelEstimator& estimator, const YawMapping* mapping)
    : HostTeleop(link_fd, MasterLimits{}, stale_after, grace, X_world_master, settings, estimator, mapping) {
  sockaddr_storage peer{};
  socklen_t size = sizeof peer;
  if (getpeername(link_fd, reinterpret_cast<sockaddr*>(&peer), &size) != 0)
    throw std::invalid_argument("HostTeleop: the bilateral link's socket must be connected to the master's address");
  if (!coupling.twist_gain.allFinite() || !std::isfinite(coupling.wrench_gain))
    throw std::invalid_argument("HostTeleop: the bilateral coupling's gains must be finite");
  bilateral_ = true;
  link_ = LinkReceiver(LinkSide::kMasterToSlave, limits);
  coupling_ = coupling;
  if (coupling.tdpa && coupling.wave) throw std::invalid_argument("HostTeleop: tdpa or wave, not both");
  if (coupling.wave) {
    const bool gains = coupling.wave_K.allFinite() && coupling.wave_B.allFinite() &&
                       (coupling.wave_K.array() >= 0.0).all() && (coupling.wave_B.array() >= 0.0).all();
    if (!gains) throw std::invalid_argument("HostTeleop: the wave's K and B must be finite and >= 0");
    wave_ = WaveSide(settings.dt, coupling.wave_b[0], coupling.wave_b[1], true, coupling.drift_gain, coupling.playout);
  }
  if (coupling.tdpa) {
    PassivitySettings v, w;
    v.admittance = w.admittance = true;
    v.alpha_max = coupling.alpha_max[0], w.alpha_max = coupling.alpha_max[1];
    v.band = w.band = coupling.band, v.reserve = w.reserve = coupling.reserve;
    port_v_ = PassivityPort(settings.dt, v), port_w_ = PassivityPort(settings.dt, w);
    PassiveReferenceSettings r;
    r.stiffness = coupling.tdpa_stiffness, r.energy_ref = coupling.reference_energy;
    r.drift_gain = coupling.reference_drift_gain;
    reference_ = PassiveReference(settings.dt, r);
  }
}

namespace {

std::int64_t since_ns(const timespec& a) {
  timespec b;
  clock_gettime(CLOCK_MONOTONIC, &b);
  return (b.tv_sec - a.tv_sec) * 1000000000LL + (b.tv_nsec - a.tv_nsec);
}

}  // namespace

// No fresh master (none yet, or lost): master_stale once the grace period is over; meanwhile the
// target holds its pose, with no feed-forward and no reflected wrench, and the next fresh sample
// engages again from there.
bool HostTeleop::fresh(bool stale, double t_teleop, ImpedanceTarget& target, std::uint32_t& faults) {
  if (!stale) return true;
  if (t_teleop > grace_) faults |= kMasterStale;
  tick_->disengage();
  target.V_WT0.setZero();
  target.A_WT0.setZero();
  target.F_WT0.setZero();
  target.qd_joint0 = 0.0;
  return false;
}

void HostTeleop::attach(const ArmModel& model, ImpedanceController& controller) {
  if (!bilateral_) return;
  BilateralSideSettings s;
  s.twist_gain = coupling_.twist_gain, s.wrench_gain = coupling_.wrench_gain;
  s.wave_K = coupling_.wave_K, s.wave_B = coupling_.wave_B;
  BilateralMethod m;
  if (coupling_.tdpa) m.port_v = &port_v_, m.port_w = &port_w_, m.reference = &reference_;
  if (coupling_.wave) m.wave = &wave_;
  side_ = std::make_unique<BilateralSide>(model, WristSensor{}, &controller, s, m);
}

std::uint32_t HostTeleop::step(double t, double t_teleop, const VectorXq& q, const VectorXq& qd,
                               ImpedanceTarget& target, bool& has_target) {
  if (bilateral_) return step_link(t, t_teleop, q, qd, target, has_target);
  timespec a;
  clock_gettime(CLOCK_MONOTONIC, &a);
  port_.poll(fd_, master_, t);
  poll_ns_ = since_ns(a);
  std::uint32_t faults = 0;
  if (!fresh(master_.stale(t, stale_after_), t_teleop, target, faults)) return faults;
  // The master's pose in the slave's world, then the slave side of the teleop tick.
  if (q.allFinite()) {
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

std::uint32_t HostTeleop::step_link(double t, double t_teleop, const VectorXq& q, const VectorXq& qd,
                                    ImpedanceTarget& target, bool& has_target) {
  timespec a;
  clock_gettime(CLOCK_MONOTONIC, &a);
  port_.poll(fd_, link_, t);
  poll_ns_ = since_ns(a);
  std::uint32_t faults = 0;
  if (!fresh(link_.stale(t, stale_after_), t_teleop, target, faults)) return faults;
  // The teleop tick on the master's pose (already in the slave's world) and elbow reading: the
  // blend's pose and the yaw; the rest of the target the slave's side's (as in simulation).
  if (side_ && q.allFinite() && qd.allFinite()) {
    const LinkSample& s = link_.latest();
    const TeleopCommand& c = tick_->tick(t_teleop, s.X, s.f_elbow, q);
    target = side_->target(q, qd, s, true, c.target.X_WT0, c.blend, c.target.q_joint0, c.target.qd_joint0, t);
    has_target = true;
  }
  return faults;
}

HostTeleop::Channels HostTeleop::channels() const {
  Channels c;
  if (bilateral_) {
    c.accepted = link_.accepted();
    for (long n : link_.rejected()) c.rejected += n;
    if (side_) c.E_in = side_->E_in();
    if (!link_.has_sample()) return c;
    const LinkSample& s = link_.latest();  // already in the slave's world
    c.p_master = s.X.p, c.F_master = s.F.head<3>(), c.E_in_master = s.E_in;
    return c;
  }
  c.accepted = master_.accepted();
  for (long n : master_.rejected()) c.rejected += n;
  if (master_.has_sample()) c.p_master = X_world_master_.R * master_.latest().position + X_world_master_.p;
  return c;
}

void HostTeleop::reply(double t, const Pose& X_WT, const Vector6d& V_WT, const Vector6d& F_ext_WT) {
  if (!bilateral_ || !side_) return;
  if (!(std::isfinite(t) && X_WT.p.allFinite() && X_WT.R.allFinite() && V_WT.allFinite() && F_ext_WT.allFinite())) {
    ++unsent_;
    return;
  }
  side_->measured(F_ext_WT);
  // The energy put into the link (TDPA) or the waves' (wave); zeros without either.
  encode_link_packet(LinkSide::kSlaveToMaster, ++seq_, t, X_WT, V_WT, F_ext_WT, Vector3d::Zero(), side_->E_in(),
                     side_->W(), out_.data());
  if (send(fd_, out_.data(), out_.size(), MSG_DONTWAIT) == static_cast<ssize_t>(out_.size())) ++sent_;
  else ++send_failed_;
}

}  // namespace telesar::host
