// The operator holding the master's handle (telesar.bilateral.operator.SimulatedOperator) in
// C++: the grasp's wrench on the handle (telesar.bilateral.grasp), the arm's posture by the
// swivel IK with the hand at the handle and the elbow at the intended swivel, and the elbow
// accelerometer from the backward second difference of its site's positions.
//
// The one implementation: telesar.bilateral.operator.SimulatedOperator wraps it (its noise
// drawn sample by sample from numpy's generator); the C++ loop runs a copy of it with the rest
// of that stream as a table (one (3,) row per sample). The plan (the intended x offset [m]
// along the world's x, its rate [m/s] and the swivel [rad] per tick, the last held after its
// end) comes precomputed. No allocation in wrench() or observe().
#pragma once

#include <array>

#include "telesar/swivel.hpp"

namespace telesar::sim {

struct OperatorSettings {
  double dt = 1e-3;                          // [s] the control period
  double K = 0.0, B = 0.0;                   // [N/m], [N s/m] the grasp (isotropic)
  double K_rot = 0.0, B_rot = 0.0;           // [N m/rad], [N m s/rad]
  Vector3d hand_weight = Vector3d::Zero();   // [N] m_hand g, carried by the operator
  Vector3d gravity = Vector3d::Zero();       // [m/s^2] the operator's world's
  double period = 0.01;                      // [s] of the accelerometer
  Vector3d bias = Vector3d::Zero();          // [m/s^2]
  Pose X0;                                   // the intended start pose of the handle, world
  Pose X_operator_world;                     // the master calibration's inverse
};

// The grasp's wrench on the handle (telesar.bilateral.grasp.HandGrasp.wrench wraps it): a
// spring K [N/m] and damper B [N s/m] toward the intended pose X_i and twist V_i, K_rot
// [N m/rad], B_rot [N m s/rad] in rotation (the rotation vector of R_i R_h^T), from the
// handle's X_h, V_h; [N; N m about the handle point], world.
Vector6d grasp_wrench(double K, double B, double K_rot, double B_rot, const Pose& X_i, const Vector6d& V_i,
                      const Pose& X_h, const Vector6d& V_h);

// Row-major tables of the caller's.
struct OperatorTables {
  const double* x = nullptr;       // (plan,) [m]
  const double* v = nullptr;       // (plan,) [m/s]
  const double* swivel = nullptr;  // (plan,) [rad]
  long plan = 0;
  const double* noise = nullptr;   // (samples, 3) [m/s^2]
  long samples = 0;
};

// The operator's state after observe(0) (or any tick): its posture, the site's poses at
// ticks k, k-1, k-2, the last sample's time and the held reading.
struct OperatorState {
  long tick = -1;                        // the last tick observed (-1: none yet)
  VectorXq q;
  std::array<Pose, 3> X_site;
  double sampled_at = -1e300;            // [s] (none yet)
  Vector3d reading = Vector3d::Zero();   // [m/s^2]
  long samples_used = 0;                 // noise rows used
};

class SimulatedOperator {
 public:
  // geometry: the operator's arm (swivel IK); site: its model with the tool at the elbow
  // sensor. Throws std::invalid_argument on a dof mismatch or empty tables.
  SimulatedOperator(const SwivelGeometry& geometry, const ArmModel& site, const OperatorSettings& settings,
                    const OperatorTables& tables, const OperatorState& state);

  // The intended handle pose and twist at tick k, world.
  void intended(long k, Pose& X, Vector6d& V) const;
  double swivel(long k) const { return tables_.swivel[index(k)]; }  // [rad]
  // (6,) [N; N m about the handle point] the hand's wrench on the handle at tick k from the
  // handle's true pose and twist: the grasp's, less the hand's weight.
  Vector6d wrench(long k, const Pose& X_handle, const Vector6d& V_handle) const;
  // The arm at tick k (the next one) with its hand at the handle's true pose; the reading
  // (new at the sensor's rate, with the noise sample given, else held). Throws
  // std::runtime_error if the IK fails, std::invalid_argument out of order.
  const Vector3d& observe(long k, const Pose& X_handle, const Vector3d& noise);
  // The same with the noise table's next row (std::runtime_error once it is used up).
  const Vector3d& observe(long k, const Pose& X_handle);
  // A new sample is taken at tick k.
  bool sample_due(long k) const { return k * settings_.dt >= state_.sampled_at + settings_.period - 1e-9; }
  // A copy on other tables (the same plan, copied; the noise read from its first row on).
  SimulatedOperator with_tables(const OperatorTables& tables) const;
  const OperatorState& state() const { return state_; }
  // The posture the next IK starts from (dof,) [rad] (std::invalid_argument if not finite).
  void set_posture(const VectorXq& q);
  const Vector3d& reading() const { return state_.reading; }
  const OperatorSettings& settings() const { return settings_; }
  int dof() const { return geometry_.dof(); }

 private:
  long index(long k) const { return k < tables_.plan ? k : tables_.plan - 1; }

  SwivelGeometry geometry_;
  SwivelData swivel_data_;
  ArmModel site_;
  ArmData site_data_;
  OperatorSettings settings_;
  OperatorTables tables_;
  OperatorState state_;
  VectorXq q_next_;
};

}  // namespace telesar::sim
