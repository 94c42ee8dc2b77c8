// The teleoperation part of the host's tick: the master's UDP stream read (at most
// max_per_poll datagrams, checked by MasterReceiver) and the slave side of the
// teleop tick (TeleopTick: blend, feed-forward, elbow swivel estimate, yaw mapping
// with bounded IK) giving the impedance target. No allocation in step() or reply().
//
// Bilateral (telesar hw teleop --bilateral; docs/bilateral.md): the master's packets come
// over the bilateral link instead (telesar/bilateral_link.hpp, pose, twist, wrench and elbow
// accelerometer in the slave's world); the yaw and the pose followed are the teleop tick's
// (the engagement blend, the elbow sensor), the rest of the target the slave's BilateralSide's
// (telesar/bilateral_side.hpp, the simulation's: the packet's twist and wrench scaled by
// BilateralCoupling and by the blend, so nothing jumps at engagement, the passivity ports and
// the passive reference, or the master's waves once engaged); reply() sends this side's packet
// back each tick on the same (connected) socket.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>

#include "telesar/bilateral_link.hpp"
#include "telesar/bilateral_side.hpp"
#include "telesar/host/datagram_port.hpp"
#include "telesar/impedance.hpp"
#include "telesar/master_stream.hpp"
#include "telesar/passive_reference.hpp"
#include "telesar/passivity.hpp"
#include "telesar/teleop.hpp"
#include "telesar/wave.hpp"

namespace telesar::host {

// How the slave takes the master's packet: V_WT0 = twist_gain .* V_master, F_WT0 =
// wrench_gain * F_master. impedance_bilateral: Bc / (Bd + Bc) per part, 1; a slave that follows
// (force_reflecting, unilateral): 1, 0.
struct BilateralCoupling {
  Vector6d twist_gain = Vector6d::Ones();
  double wrench_gain = 0.0;
  // The time-domain passivity approach at this side's port (telesar/passivity.hpp, admittance
  // type: the measured wrench and twist of the last reply; the damping added to F_WT0, the
  // energy that entered sent in the reply); alpha_max: translation [N s/m], rotation [N m s/rad];
  // the observers' band [J] and reserve [J]; once engaged the target's position moved into a
  // contact only as far as the budget pays (telesar/passive_reference.hpp: the slave's Kd
  // tdpa_stiffness [N/m], reference_energy [J], reference_drift_gain [1/s]).
  bool tdpa = false;
  Eigen::Vector2d alpha_max = Eigen::Vector2d(300.0, 1.0);
  double band = 1e-4, reserve = 10e-3, tdpa_stiffness = 1500.0, reference_energy = 3e-3;
  double reference_drift_gain = 5.0;
  // Wave variables on the force-reflecting link (telesar/wave.hpp): once engaged (blend 1) the
  // target pose is moved by the master's waves (its twist the wave's, no target wrench), the
  // slave's impedance wave_K [N/m, N m/rad], wave_B [N s/m, N m s/rad] its local coupling, the
  // waves' integral and energy sent in the reply; b the wave impedances [N s/m, N m s/rad],
  // drift_gain [1/s], playout [s] the jitter margin.
  bool wave = false;
  Eigen::Vector2d wave_b = Eigen::Vector2d(60.0, 1.0);
  Eigen::Vector2d wave_K = Eigen::Vector2d(300.0, 10.0), wave_B = Eigen::Vector2d(30.0, 1.0);
  double drift_gain = 2.0, playout = 0.003;
};

class HostTeleop {
 public:
  // udp_fd: a bound non-blocking UDP socket (not owned); stale_after [s] without a
  // valid packet (after grace [s] from the start) is kMasterStale; X_world_master: the
  // master frame in the slave's world (the calibration); estimator and mapping
  // (nullptr: no yaw) are copied. Throws std::invalid_argument on bad settings.
  HostTeleop(int udp_fd, const MasterLimits& limits, double stale_after, double grace, const Pose& X_world_master,
             const TeleopSettings& settings, const SwivelEstimator& estimator, const YawMapping* mapping);
  // Bilateral: link_fd a bound, non-blocking UDP socket connected to the master's address
  // (it receives only the master's datagrams and replies to it); link limits in the slave's
  // world. Throws std::invalid_argument on bad settings or an unconnected socket.
  HostTeleop(int link_fd, const LinkLimits& limits, const BilateralCoupling& coupling, double stale_after, double grace,
             const Pose& X_world_master, const TeleopSettings& settings, const SwivelEstimator& estimator,
             const YawMapping* mapping);

  // The slave's model and controller (the host's: before the first step). Bilateral: its
  // BilateralSide over them.
  void attach(const ArmModel& model, ImpedanceController& controller);

  // One tick at host time t [s], teleop time t_teleop [s] (since the start), the
  // measured joints q, qd: updates target (when a sample exists) and returns fault bits.
  std::uint32_t step(double t, double t_teleop, const VectorXq& q, const VectorXq& qd, ImpedanceTarget& target,
                     bool& has_target);
  // Bilateral: this tick's packet to the master (the tool's pose X_WT, twist V_WT [m/s; rad/s]
  // and measured external wrench F_ext_WT [N; N m], world), stamped t [s]; a non-finite one is
  // not sent (counted: the master sees the link go stale). Nothing without the link.
  void reply(double t, const Pose& X_WT, const Vector6d& V_WT, const Vector6d& F_ext_WT);

  // What the run log records of the link at this tick (no allocation): the master's hand in
  // the slave's world [m] (NaN before its first sample), the wrench the master measured [N]
  // (bilateral: the operator's hand on it; else NaN), the energy this side and the master put
  // into the link [J] (translation, rotation; NaN without the link's method) and the packets
  // accepted and rejected since the start.
  struct Channels {
    static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    Vector3d p_master = Vector3d::Constant(kNaN), F_master = Vector3d::Constant(kNaN);
    Eigen::Vector2d E_in = Eigen::Vector2d::Constant(kNaN), E_in_master = Eigen::Vector2d::Constant(kNaN);
    long accepted = 0, rejected = 0;
  };
  Channels channels() const;

  bool bilateral() const { return bilateral_; }
  const MasterReceiver& master() const { return master_; }
  const LinkReceiver& link() const { return link_; }
  long sent() const { return sent_; }
  long unsent() const { return unsent_; }        // non-finite values
  long send_failed() const { return send_failed_; }  // the socket refused (e.g. nobody listening)
  std::int64_t poll_ns() const { return poll_ns_; }  // [ns] the last step's datagram reads
  const TeleopTick& teleop() const { return *tick_; }

 private:
  std::uint32_t step_link(double t, double t_teleop, const VectorXq& q, const VectorXq& qd, ImpedanceTarget& target,
                          bool& has_target);
  bool fresh(bool stale, double t_teleop, ImpedanceTarget& target, std::uint32_t& faults);

  int fd_;
  DatagramPort port_;  // the socket's reads
  bool bilateral_ = false;
  MasterReceiver master_;
  LinkReceiver link_{LinkSide::kMasterToSlave};
  BilateralCoupling coupling_;
  // The slave's side of the link and its method's parts (the BilateralSide's, used in place).
  PassivityPort port_v_{1e-3}, port_w_{1e-3};  // translation, rotation (TDPA)
  PassiveReference reference_{1e-3};            // the target's position under TDPA
  WaveSide wave_{1e-3, 60.0, 1.0};
  std::unique_ptr<BilateralSide> side_;
  std::array<std::uint8_t, kLinkPacketSize> out_{};
  std::uint32_t seq_ = 0;
  long sent_ = 0, unsent_ = 0, send_failed_ = 0;
  double stale_after_, grace_;
  Pose X_world_master_;
  SwivelEstimator estimator_;
  std::unique_ptr<YawMapping> mapping_;
  std::unique_ptr<TeleopTick> tick_;
  std::int64_t poll_ns_ = 0;
};

}  // namespace telesar::host
