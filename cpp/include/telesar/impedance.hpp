// Cartesian impedance control of the tool (the paper's section 2.1).
//
// One tick: measured q, qd, F_ext -> x = FK(q), xd = J qd -> xdd* from the
// target impedance (eq. 2) -> qdd* through a redundancy strategy -> tau from
// Newton-Euler with F_ext (eq. 1) -> torque limits. Target impedance:
//   Md (xdd - xdd0) + Bd (xd - xd0) + Kd e = F_ext,
// with e = [p_WT - p_WT0; rotation_vector(R_WT R_WT0^T)] (world frame, the
// rotation vector being the log map of SO(3)), xd = [v; omega] of the tool,
// and Md, Bd, Kd block-diagonal: 3 x 3 translation and rotation blocks.
// F_0 (the target's wrench) drives the target dynamics only: it is not on the
// tool (Newton-Euler compensates the measured F_ext alone); in bilateral control
// it is the other arm's measured force (docs/bilateral.md).
// xdd0 = 0, F_0 = 0 give the paper's law exactly. The rotational law is exact to
// first order in the orientation error.
#pragma once

#include <array>
#include <cstdint>

#include "telesar/damped_inverse.hpp"
#include "telesar/model.hpp"
#include "telesar/momentum_observer.hpp"
#include "telesar/wrist_sensor.hpp"

namespace telesar {

// Target impedance; each block 3 x 3 in world axes. Md, Bd positive
// definite, Kd positive semi-definite (Kd = 0: a free-floating hand).
struct ImpedanceGains {
  Matrix3d Md = 1.5 * Matrix3d::Identity();      // [kg]
  Matrix3d Bd = 30.0 * Matrix3d::Identity();     // [N s/m]
  Matrix3d Kd = 300.0 * Matrix3d::Identity();    // [N/m]
  Matrix3d Md_rot = 0.02 * Matrix3d::Identity(); // [kg m^2]
  Matrix3d Bd_rot = 1.0 * Matrix3d::Identity();  // [N m s/rad]
  Matrix3d Kd_rot = 10.0 * Matrix3d::Identity(); // [N m/rad]
};

// How the 7th degree of freedom is resolved.
enum class Redundancy {
  kJointPd,        // the paper's: one joint (shoulder yaw) PD-controlled, J loses its column
  kPseudoInverse,  // eq. (3): minimum-norm qdd* = J^+ (xdd* - Jdot qd)
};

// Target of one tick.
struct ImpedanceTarget {
  Pose X_WT0;                          // target tool pose (the paper's x0)
  Vector6d V_WT0 = Vector6d::Zero();   // target twist (xd0) [m/s; rad/s]
  Vector6d A_WT0 = Vector6d::Zero();   // target acceleration (xdd0) [m/s^2; rad/s^2]
  double q_joint0 = 0.0;               // [rad] target of the PD joint (kJointPd)
  double qd_joint0 = 0.0;              // [rad/s]
  Vector6d F_WT0 = Vector6d::Zero();   // target wrench F_0 [N; N m], world: in eq. (2) only, not on the tool
};

// What one tick computed. Every field has been written once step() returns.
struct ImpedanceStep {
  VectorXq tau;            // [N m] sent to the motors: finite, within +-tau_max
  VectorXq tau_request;    // [N m] before the torque limits
  VectorXq qdd_star;       // [rad/s^2]
  Vector6d xdd_star;       // [m/s^2; rad/s^2]
  Vector6d error_WT;       // e = x - x0: [p_WT - p_WT0; rotation_vector(R_WT R_WT0^T)] [m; rad]
  Vector6d V_WT;           // measured tool twist J qd [m/s; rad/s]
  Vector6d F_ext_WT;       // external wrench used [N; N m about the tool], world
  VectorXq tau_disturbance;  // [N m] observer's estimate subtracted from tau (0 when off)
  std::uint32_t saturated = 0;  // bit i set: joint i hit its torque limit
  double sigma_min = 0.0;  // smallest singular value of the J that was inverted
  double damping = 0.0;    // damped-inverse lambda used (0 away from singularities)
  bool finite = true;      // false: an input of the wrong size or a non-finite value; tau was set to 0
};

class ImpedanceController {
 public:
  // The model is copied. joint: index of the PD joint for kJointPd (ignored
  // otherwise). Singularity handling: see DampedInverse.
  ImpedanceController(const ArmModel& model, Redundancy redundancy, int joint, double singular_threshold = 0.02,
                      double max_damping = 0.05);

  // Validated: throws std::invalid_argument naming the block; unchanged on error.
  // Beyond the definiteness above: every entry |x| <= 1e9, and Md, Md_rot (inverted
  // each tick) with eigenvalues >= 1e-6 and condition number <= 1e8.
  void set_gains(const ImpedanceGains& gains);
  // PD of the redundant joint as an acceleration law: qdd_j* = kp e + kd ed
  // [1/s^2, 1/s]; both finite and > 0.
  void set_joint_pd(double kp, double kd);
  // Switches the redundancy resolution while running (the PD joint stays the constructor's):
  // std::invalid_argument, unchanged, for kJointPd without a PD joint in range.
  void set_redundancy(Redundancy redundancy);

  // Compensates friction and model errors with a momentum observer of bandwidth
  // gain [1/s]; dt [s] is the control period; the readings reach the
  // controller torque_delay ticks late. The compensation of joint i is bounded
  // by limit[i] [N m] (default: max(3 friction_loss_i, 0.5 N m)), so that a
  // contact away from the hand is not pushed through.
  void set_disturbance_observer(double gain, double dt, int torque_delay = 0);
  void set_disturbance_limits(const VectorXq& limit);
  void disable_disturbance_observer() { observer_on_ = false; }
  bool has_disturbance_observer() const { return observer_on_; }
  const VectorXq& disturbance_limits() const { return disturbance_limit_; }

  // Gives the controller a wrist force/torque sensor (validated).
  void set_wrist_sensor(const WristSensor& sensor);
  bool has_wrist_sensor() const { return has_sensor_; }

  // One control tick; q, qd: size dof [rad, rad/s]; F_ext_WT: measured wrench
  // on the tool [N; N m about the tool], world frame. Inputs must be finite
  // and of size dof (checked always, never throws: otherwise tau = 0 and
  // finite = false; see telesar/assert.hpp).
  const ImpedanceStep& step(const VectorXq& q, const VectorXq& qd, const Vector6d& F_ext_WT,
                            const ImpedanceTarget& target);

  // The same tick from the raw wrist sensor reading wrench_S [f_S; t_S] (S
  // axes, see WristSensor): the hand's weight and inertia are compensated with
  // the previous tick's qdd*. Without a sensor: tau = 0 and finite = false.
  const ImpedanceStep& step_from_sensor(const VectorXq& q, const VectorXq& qd, const Vector6d& wrench_S,
                                        const ImpedanceTarget& target);

  const ArmModel& model() const { return model_; }
  const ImpedanceGains& gains() const { return gains_; }
  Redundancy redundancy() const { return redundancy_; }
  int joint() const { return joint_; }
  double kp() const { return kp_; }
  double kd() const { return kd_; }
  const DampedInverse& inverse() const { return inverse_; }
  const ImpedanceStep& last() const { return out_; }
  const Pose& X_WT() const { return data_.X_WT; }  // the tool's pose at the last step's q

 private:
  bool begin(const VectorXq& q, const VectorXq& qd, const ImpedanceTarget& target);
  const ImpedanceStep& finish(const VectorXq& q, const VectorXq& qd, const ImpedanceTarget& target);
  const ImpedanceStep& fail_safe();

  ArmModel model_;
  ArmData data_;
  Redundancy redundancy_;
  int joint_;
  ImpedanceGains gains_;
  Matrix3d Md_inv_, Md_rot_inv_;
  double kp_ = 400.0, kd_ = 40.0;  // [1/s^2, 1/s]: 20 rad/s, critically damped
  DampedInverse inverse_;
  WristSensor sensor_;
  bool has_sensor_ = false;
  MomentumObserver observer_;
  bool observer_on_ = false;
  double observer_dt_ = 1e-3;
  int torque_delay_ = 0;
  VectorXq disturbance_limit_;
  static constexpr int kHistory = 8;
  std::array<VectorXq, kHistory> tau_history_;  // sent torques, newest at history_head_
  int history_head_ = 0;
  Matrix6Xq J_task_;
  ImpedanceStep out_;
};

}  // namespace telesar
