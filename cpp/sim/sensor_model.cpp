#include "sensor_model.hpp"

#include <cmath>
#include <stdexcept>

namespace telesar::sim {

SensorModel::SensorModel(const SensorSettings& s) : settings_(s) {
  if (s.dof < 1 || s.dof > kMaxDof) throw std::invalid_argument("sensor model: dof out of range");
  if (s.encoder_counts_per_rev < 0) throw std::invalid_argument("encoder_counts_per_rev must be >= 0");
  if (!(s.velocity_alpha > 0.0 && s.velocity_alpha <= 1.0))
    throw std::invalid_argument("velocity_alpha must be in (0, 1]");
  if (s.delay_ticks < 0 || s.delay_ticks > kMaxDelay)
    throw std::invalid_argument("delay_ticks must be in [0, " + std::to_string(kMaxDelay) + "]");
  if (!(std::isfinite(s.dt) && s.dt > 0.0)) throw std::invalid_argument("dt must be finite and > 0");
  for (SensorReading& r : buffer_) {
    r.q = r.qd = r.tau = VectorXq::Zero(s.dof);
    r.wrench_S.setZero();
  }
  reset(VectorXq::Zero(s.dof), VectorXq::Zero(s.dof));
}

VectorXq SensorModel::encoder(const VectorXq& q) const {
  const int counts = settings_.encoder_counts_per_rev;
  if (counts == 0) return q;
  // Round half to even, as numpy.
  VectorXq out(q.size());
  for (Eigen::Index i = 0; i < q.size(); ++i)
    out[i] = std::nearbyint(q[i] * counts / (2.0 * M_PI)) * (2.0 * M_PI / counts);
  return out;
}

void SensorModel::reset(const VectorXq& q, const VectorXq& qd) {
  counts_prev_ = encoder(q);
  qd_filtered_ = qd;
  taken_ = 0;
}

const SensorReading& SensorModel::sense(double t, const VectorXq& q_true, const VectorXq& qd_true,
                                        const Vector6d& wrench_S, const Vector6d& noise, const VectorXq& tau) {
  const int slots = settings_.delay_ticks + 1;
  SensorReading& r = buffer_[static_cast<size_t>(taken_ % slots)];
  r.t = t;
  r.q = encoder(q_true);
  if (settings_.velocity_from_encoders) {
    for (Eigen::Index i = 0; i < r.q.size(); ++i) {
      const double raw = (r.q[i] - counts_prev_[i]) / settings_.dt;
      qd_filtered_[i] += settings_.velocity_alpha * (raw - qd_filtered_[i]);
    }
    r.qd = qd_filtered_;
  } else {
    r.qd = qd_true;
  }
  counts_prev_ = r.q;
  r.wrench_S = wrench_S + noise;
  r.tau = tau;
  ++taken_;
  // The oldest of the last `slots` readings.
  const int oldest = taken_ < slots ? 0 : taken_ - slots;
  return buffer_[static_cast<size_t>(oldest % slots)];
}

}  // namespace telesar::sim
