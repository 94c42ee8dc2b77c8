#include "simulated_operator.hpp"

#include <cstdio>
#include <stdexcept>
#include <string>

#include "telesar/kinematics.hpp"
#include "telesar/so3.hpp"
#include "telesar/swivel_ik.hpp"

namespace telesar::sim {

SimulatedOperator::SimulatedOperator(const SwivelGeometry& geometry, const ArmModel& site,
                                     const OperatorSettings& settings, const OperatorTables& tables,
                                     const OperatorState& state)
    : geometry_(geometry),
      swivel_data_(geometry_),
      site_(site),
      site_data_(site_),
      settings_(settings),
      tables_(tables),
      state_(state),
      q_next_(geometry.dof()) {
  if (site.dof() != geometry.dof() || state.q.size() != geometry.dof())
    throw std::invalid_argument("SimulatedOperator: dof mismatch");
  if (tables.plan < 1 || !tables.x || !tables.v || !tables.swivel)
    throw std::invalid_argument("SimulatedOperator: the plan is empty");
  if (!(settings.dt > 0.0 && settings.period > 0.0))
    throw std::invalid_argument("SimulatedOperator: dt and period must be > 0");
}

void SimulatedOperator::set_posture(const VectorXq& q) {
  if (q.size() != geometry_.dof() || !q.allFinite())
    throw std::invalid_argument("SimulatedOperator: the posture must be finite, one angle per joint");
  state_.q = q;
}

void SimulatedOperator::intended(long k, Pose& X, Vector6d& V) const {
  const long i = index(k);
  X = settings_.X0;
  X.p[0] += tables_.x[i];
  V.setZero();
  V[0] = tables_.v[i];
}

Vector6d grasp_wrench(double K, double B, double K_rot, double B_rot, const Pose& X_i, const Vector6d& V_i,
                      const Pose& X_h, const Vector6d& V_h) {
  Vector6d out;
  out.head<3>() = K * (X_i.p - X_h.p) + B * (V_i.head<3>() - V_h.head<3>());
  const Matrix3d R_error = X_i.R * X_h.R.transpose();  // rotates the handle onto the intent
  out.tail<3>() = K_rot * rotation_vector(R_error) + B_rot * (V_i.tail<3>() - V_h.tail<3>());
  return out;
}

Vector6d SimulatedOperator::wrench(long k, const Pose& X_handle, const Vector6d& V_handle) const {
  // The grasp's spring and damper toward the intended pose, less the hand's weight.
  Pose Xi;
  Vector6d Vi;
  intended(k, Xi, Vi);
  const OperatorSettings& s = settings_;
  Vector6d out = grasp_wrench(s.K, s.B, s.K_rot, s.B_rot, Xi, Vi, X_handle, V_handle);
  out.head<3>() -= s.hand_weight;
  return out;
}

SimulatedOperator SimulatedOperator::with_tables(const OperatorTables& tables) const {
  if (tables.plan != tables_.plan) throw std::invalid_argument("SimulatedOperator: another plan's tables");
  SimulatedOperator copy = *this;
  copy.tables_ = tables;
  copy.state_.samples_used = 0;
  return copy;
}

const Vector3d& SimulatedOperator::observe(long k, const Pose& X_handle) {
  Vector3d noise = Vector3d::Zero();
  if (sample_due(k) && k == state_.tick + 1) {
    if (state_.samples_used >= tables_.samples) throw std::runtime_error("the accelerometer's noise table is used up");
    const double* row = tables_.noise + 3 * state_.samples_used++;
    noise = Vector3d(row[0], row[1], row[2]);
  }
  return observe(k, X_handle, noise);
}

const Vector3d& SimulatedOperator::observe(long k, const Pose& X_handle, const Vector3d& noise) {
  if (k != state_.tick + 1)
    throw std::invalid_argument("ticks are observed in order: " + std::to_string(state_.tick + 1) + " next, got " +
                                std::to_string(k));
  // The hand at the handle (operator frame), the elbow at the intended swivel.
  const Pose X_hand = settings_.X_operator_world * X_handle;
  if (!solve_swivel_ik(geometry_, swivel_data_, X_hand, swivel(k), state_.q, q_next_)) {
    char message[240];
    std::snprintf(message, sizeof message,
                  "the operator's arm cannot hold the handle at [%.4f %.4f %.4f] m (operator frame) with swivel "
                  "%.1f deg at t = %.3f s",
                  X_hand.p[0], X_hand.p[1], X_hand.p[2], swivel(k) * 57.29577951308232, k * settings_.dt);
    throw std::runtime_error(message);
  }
  const bool due = sample_due(k);
  state_.q = q_next_, state_.tick = k;
  // The site's poses, newest first; at rest before the first tick.
  forward_kinematics(site_, site_data_, state_.q);
  if (k == 0) state_.X_site = {site_data_.X_WT, site_data_.X_WT, site_data_.X_WT};
  else state_.X_site[2] = state_.X_site[1], state_.X_site[1] = state_.X_site[0], state_.X_site[0] = site_data_.X_WT;
  if (due) {
    // The specific force at the middle tick (k - 1), where the difference is central.
    const Vector3d& p0 = state_.X_site[0].p;
    const Vector3d& p1 = state_.X_site[1].p;
    const Vector3d& p2 = state_.X_site[2].p;
    const double dt2 = settings_.dt * settings_.dt;
    const Vector3d accel = (p0 - 2.0 * p1 + p2) / dt2;
    const Vector3d f_S = state_.X_site[1].R.transpose() * (accel - settings_.gravity);
    state_.sampled_at = k * settings_.dt;
    state_.reading = f_S + settings_.bias + noise;
  }
  return state_.reading;
}

}  // namespace telesar::sim
