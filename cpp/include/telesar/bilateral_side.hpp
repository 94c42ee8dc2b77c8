// One side's controller of the bilateral loop: the one implementation, which the C++ loop,
// the Python loop (telesar.bilateral.control.Side wraps it) and the real-time host run.
//
// Each period the side computes its torque from its own reading (q, qd, the raw wrist or
// handle sensor wrench_S) and the other side's last packet (a LinkSample):
// - a rendering master (unilateral, force_reflecting): gravity + friction tanh(qd / speed)
//   + J^T (the passivity damping + the reflected wrench or the wave's), clipped to the torque
//   limits; its packet's wrench the handle sensor's external wrench;
// - an impedance side (the slave; the master in impedance_bilateral): the C++
//   ImpedanceController towards the other side's pose, twist_gain .* its twist and, with
//   wrench_gain or TDPA, the target wrench wrench_gain F + the passivity damping; with TDPA a
//   following side's reference modulated by its port's budget (PassiveReference), with waves
//   the target moved by the master's waves (WaveSide).
// The controller, the ports, the reference and the wave side are the caller's (those of the
// Python Side), used in place. No allocation in torque().
#pragma once

#include "telesar/bilateral_link.hpp"
#include "telesar/impedance.hpp"
#include "telesar/passive_reference.hpp"
#include "telesar/passivity.hpp"
#include "telesar/wave.hpp"

namespace telesar {

struct BilateralSideSettings {
  bool reflects = false;                     // a rendering master reflects the other side's wrench
  double force_scale = 1.0;                  // of it
  VectorXq friction;                         // [N m] a rendering master's Coulomb compensation (dof,)
  double friction_speed = 0.05;              // [rad/s] over which it reaches full
  Vector6d twist_gain = Vector6d::Ones();    // an impedance side's V_WT0 = twist_gain .* V
  double wrench_gain = 0.0;                  // and F_WT0 = wrench_gain F (+ the damping)
  Eigen::Vector2d wave_K = Eigen::Vector2d::Zero();  // [N/m, N m/rad] the wave's local coupling
  Eigen::Vector2d wave_B = Eigen::Vector2d::Zero();  // [N s/m, N m s/rad]
};

// The delay's control of one side (each pointer null when unused).
struct BilateralMethod {
  PassivityPort* port_v = nullptr;       // TDPA: translation
  PassivityPort* port_w = nullptr;       // and rotation
  PassiveReference* reference = nullptr;  // TDPA at a side that follows the other's pose
  WaveSide* wave = nullptr;              // wave variables
};

class BilateralSide {
 public:
  // model: the side's controller model (copied); sensor: the handle's (a rendering master);
  // controller: the impedance side's (null: the side renders). Throws std::invalid_argument on
  // a dof mismatch or an incomplete method.
  BilateralSide(const ArmModel& model, const WristSensor& sensor, ImpedanceController* controller,
                const BilateralSideSettings& settings, const BilateralMethod& method);

  // tau (dof,) [N m] from this side's reading and the other side's last packet `other`
  // (`received`: false while it is the start packet); q_joint0 [rad], qd_joint0 [rad/s] the PD
  // joint's target; now [s] the tick's time.
  const VectorXq& torque(const VectorXq& q, const VectorXq& qd, const Vector6d& wrench_S, const LinkSample& other,
                         bool received, double q_joint0, double qd_joint0, double now);

  // An impedance side's target, without the controller (the real-time host's: its ControlTick
  // runs the controller): from this side's q, qd and the other side's last packet, following
  // the pose X_follow (the packet's, or the engagement blend's), blend in [0, 1] the
  // engagement's progress (the other side's twist and wrench scaled by it; the wave and the
  // passive reference act once it is 1). Then measured() with the wrench the controller measured.
  const ImpedanceTarget& target(const VectorXq& q, const VectorXq& qd, const LinkSample& other, bool received,
                                const Pose& X_follow, double blend, double q_joint0, double qd_joint0, double now);
  // The external wrench [N; N m] (world) this side's controller measured this tick (the packet's;
  // the next tick's passivity and reference work from it).
  void measured(const Vector6d& F_ext_WT) { F_measured_ = F_ext_WT; }

  // The tool's (handle's) pose and twist J qd at q, qd (the packet's, the true handle's).
  void kinematics(const VectorXq& q, const VectorXq& qd, Pose& X, Vector6d& V);

  int dof() const { return model_.dof(); }
  const Vector6d& F_measured() const { return F_measured_; }  // [N; N m] the last torque()'s
  const Pose& X() const { return X_; }        // the tool's pose at the last torque()'s reading
  const Vector6d& V() const { return V_; }    // [m/s; rad/s] its twist J qd there
  Eigen::Vector2d E_in() const;                               // [J] for the packet
  Vector6d W() const;                                         // the waves' integral, for the packet

 private:
  Vector6d damping(const Vector6d& V, const LinkSample& other);  // TDPA's extra wrench (zeros without)
  void receive_wave(const LinkSample& other, bool received, double now);
  const VectorXq& render(const VectorXq& q, const VectorXq& qd, const Vector6d& wrench_S, const LinkSample& other,
                         bool received, double now);

  ArmModel model_;
  ArmData data_;
  WristSensor sensor_;
  ImpedanceController* controller_;
  BilateralSideSettings settings_;
  BilateralMethod method_;
  bool wave_started_ = false;
  Vector6d F_measured_ = Vector6d::Zero();
  Pose X_;
  Vector6d V_ = Vector6d::Zero();
  ImpedanceTarget target_;
  VectorXq tau_;
};

}  // namespace telesar
