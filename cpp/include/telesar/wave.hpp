// Wave variables for the delayed bilateral link (Niemeyer and Slotine 1991, 2004), one side,
// translation and rotation each a 3-D port with its wave impedance b [N s/m] or [N m s/rad].
//
// At the master (velocity in, force out) the link's force against the handle's motion
// F_m = b V_m - sqrt(2b) v_m and the wave sent u_m = sqrt(2b) V_m - v_m; at the slave (force
// in, velocity out) the target point moves at V_sd = (sqrt(2b) u_s - F_s) / b and the wave sent
// back is v_s = u_s - sqrt(2/b) F_s, where F_s is the force of the slave's local coupling (its
// impedance spring K and damper B between the target and the tool, solved with V_sd:
// F_s = K (x_sd - x_s) + B (V_sd - V_s)). The power into the link at a side is
// (|out|^2 - |in|^2) / 2: for a constant delay the channel only stores energy.
//
// Loss and drift: each packet carries the integral of the waves sent, W = int w dt, and their
// energy E = int |w|^2 / 2 dt. The receiver rebuilds this tick's wave from the increment of W
// since the last packet (a lost packet's wave comes with the next one), bounded so that the
// energy used never exceeds the energy received (jitter and loss cannot make the channel
// active; Niemeyer and Slotine 2004); what the bound held back is dropped (carried over it
// would never drain: a steady wave brings just the energy it needs) and leaves a position
// drift. The slave takes the drift out by moving its target toward the master's pose as
// received at drift_gain [1/s], paid from the energy held back (the channel's reserve, the
// received energy not used): a correction that would do work on the slave beyond the reserve
// is scaled down, one that relaxes the coupling is free. For a constant delay there is no
// reserve and the channel is a spring of b / T in contact: the master leads the slave by
// T F / b (T the one-way delay). Jitter: the receiver plays the other side's integral out at a
// constant delay (WavePlayout: the fastest packet's latency plus a playout margin, W and E
// interpolated on the sender's timestamps between the packets it accepted), so the rebuilt
// waves are as even as the ones sent; a packet later than the margin comes as a lump. No
// allocation.
#pragma once

#include <Eigen/Core>
#include <array>
#include <limits>

#include "telesar/types.hpp"

namespace telesar {

// One 3-D port's wave transforms.
class WavePort {
 public:
  // dt [s] the control period, b the wave impedance; std::invalid_argument unless both are
  // finite and > 0.
  WavePort(double dt, double b, bool energy_limit = true);

  // Master side: the handle's velocity V (3,), the other side's W and E as last received;
  // returns F_m (3,), the link's force against the handle (the operator feels -F_m).
  const Vector3d& master(const Vector3d& V, const Vector3d& W_received, double E_received);
  // Slave side: the target's offset from the tool e = x_sd - x_s (3,), the tool's velocity
  // V_s (3,), the local coupling K >= 0, B >= 0, the master's W and E as last received and the
  // target's drift from the master's pose as received, d = x_m - x_sd (3,), corrected at
  // drift_gain [1/s] >= 0 within the reserve; returns the target's velocity V_sd (3,); the
  // coupling's force F_s in force().
  const Vector3d& slave(const Vector3d& e, const Vector3d& V_s, double K, double B, const Vector3d& W_received,
                        double E_received, const Vector3d& d = Vector3d::Zero(), double drift_gain = 0.0);

  // Takes the other side's W and E so far as used (a start after waves have come).
  void sync(const Vector3d& W_received, double E_received);

  const Vector3d& sent_integral() const { return W_sent_; }  // W of the waves sent
  double sent_energy() const { return E_sent_; }             // [J] E of the waves sent
  double used_energy() const { return E_used_; }             // [J] of the received waves used
  double limited() const { return limited_; }  // [J] the received waves' energy held back so far
  double corrected() const { return E_corr_; }  // [J] of the reserve spent on drift correction
  const Vector3d& force() const { return F_; }  // this tick's F_m or F_s
  double b() const { return b_; }

 private:
  // This tick's received wave from W and E (NaN in: NaN out); false on non-finite input.
  bool receive(const Vector3d& W_received, double E_received, Vector3d& w);
  void send(const Vector3d& w);

  double dt_, b_, sqrt_2b_;
  bool energy_limit_;
  Vector3d W_sent_ = Vector3d::Zero(), W_last_ = Vector3d::Zero(), F_ = Vector3d::Zero();
  Vector3d out_ = Vector3d::Zero();
  double E_sent_ = 0.0, E_used_ = 0.0, limited_ = 0.0, E_corr_ = 0.0, E_received_ = 0.0;
};

// The other side's W (6,), E (2,) played out at a constant delay: the least latency seen
// (now - t_sent, which also absorbs the clocks' offset) plus `delay` [s] >= 0.
class WavePlayout {
 public:
  static constexpr int kCapacity = 512;  // packets kept (0.5 s at 1 kHz)
  explicit WavePlayout(double delay);
  // A packet accepted at the receiver's clock now [s], sent at t_sent [s] (the sender's
  // clock); one not newer than the last is ignored.
  void push(double t_sent, const Vector6d& W, const Eigen::Vector2d& E, double now);
  // W and E at the playout time for now [s]: interpolated between the packets around it, the
  // newest beyond it, zeros before the first packet.
  void play(double now, Vector6d& W, Eigen::Vector2d& E) const;
  double delay() const { return delay_; }

 private:
  std::array<double, kCapacity> t_{};
  std::array<Vector6d, kCapacity> W_{};
  std::array<Eigen::Vector2d, kCapacity> E_{};
  int newest_ = -1, count_ = 0;
  double delay_, offset_ = std::numeric_limits<double>::infinity();
};

// One side's two ports and, at the slave, the target pose they drive.
class WaveSide {
 public:
  // b, b_rot: the wave impedances [N s/m], [N m s/rad]; drift_gain [1/s] >= 0 the slave's
  // drift correction; playout [s] >= 0 the jitter margin (std::invalid_argument otherwise).
  WaveSide(double dt, double b, double b_rot, bool energy_limit = true, double drift_gain = 2.0, double playout = 0.0);

  // Each tick before master() or slave(): the other side's newest packet (sent at t_sent [s],
  // its W (6,) and E (2,) [J]) at the receiver's clock now [s]; the tick then uses what the
  // playout gives for now.
  void receive(double t_sent, const Vector6d& W, const Eigen::Vector2d& E, double now);
  // Master: the handle's twist V_WM (6,) [m/s; rad/s]; returns the wrench (6,) [N; N m] the
  // link applies to the handle, world frame.
  const Vector6d& master(const Vector6d& V_WM);

  // Slave: the target pose's start (the first target of the follower); the waves played out
  // so far are taken as used (only what comes after moves the target).
  void start(const Pose& X_WT0);
  // The tool's pose X_WT and twist V_WT (6,), the local coupling's stiffness and damping
  // (translation, rotation: K (2,) [N/m, N m/rad], B (2,) [N s/m, N m s/rad]) and the master's
  // pose X_WM as received; moves and returns the target pose X_WT0 (its twist:
  // target_twist()).
  const Pose& slave(const Pose& X_WT, const Vector6d& V_WT, const Eigen::Vector2d& K, const Eigen::Vector2d& B,
                    const Pose& X_WM);
  const Pose& target() const { return X_WT0_; }
  const Vector6d& target_twist() const { return V_WT0_; }

  Vector6d sent_integral() const;        // W (6,) to send
  Eigen::Vector2d sent_energy() const;   // E (2,) [J] to send
  const WavePort& port(int k) const { return k == 0 ? trans_ : rot_; }

 private:
  double dt_, drift_gain_;
  WavePort trans_, rot_;
  WavePlayout playout_;
  Vector6d W_ = Vector6d::Zero();              // this tick's played-out W
  Eigen::Vector2d E_ = Eigen::Vector2d::Zero();  // and E
  Pose X_WT0_;
  Vector6d V_WT0_ = Vector6d::Zero(), wrench_ = Vector6d::Zero();
};

}  // namespace telesar
