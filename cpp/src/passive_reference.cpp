#include "telesar/passive_reference.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace telesar {

PassiveReference::PassiveReference(double dt, const PassiveReferenceSettings& settings) : dt_(dt), settings_(settings) {
  if (!(std::isfinite(dt) && dt > 0.0)) throw std::invalid_argument("PassiveReference: dt must be finite and > 0 [s]");
  if (!(std::isfinite(settings.stiffness) && settings.stiffness > 0.0))
    throw std::invalid_argument("PassiveReference: stiffness must be finite and > 0 [N/m]");
  if (!(std::isfinite(settings.energy_ref) && settings.energy_ref > 0.0))
    throw std::invalid_argument("PassiveReference: energy_ref must be finite and > 0 [J]");
  if (!(std::isfinite(settings.drift_gain) && settings.drift_gain >= 0.0))
    throw std::invalid_argument("PassiveReference: drift_gain must be finite and >= 0 [1/s]");
}

void PassiveReference::step(const Vector3d& p_m, const Vector3d& v_m, const Vector3d& F, const Vector3d& p_s,
                            double E_obs) {
  if (!(p_m.allFinite() && v_m.allFinite() && F.allFinite() && p_s.allFinite() && std::isfinite(E_obs))) {
    p_sd_.setConstant(std::numeric_limits<double>::quiet_NaN());
    v_sd_ = p_sd_;
    started_ = false;  // restarted at the master's position once the input is finite again
    return;
  }
  if (!started_) p_sd_ = p_prev_ = p_m, started_ = true;
  // The master's move this tick and a part of the drift given back.
  const double give = std::min(1.0, settings_.drift_gain * dt_);
  Vector3d step = (p_m - p_prev_) + give * (p_prev_ - p_sd_);
  v_sd_ = v_m;
  s_ = 1.0;
  const double f = F.norm();
  if (f > 0.0) {
    const Vector3d n = F / f;  // out of the contact
    // The budget left once the work already committed is paid: the push scaled by it.
    const double e = std::max(0.0, n.dot(p_s - p_sd_));
    const double committed = e * std::max(0.0, settings_.stiffness * e - f);
    s_ = std::clamp((E_obs - committed) / settings_.energy_ref, 0.0, 1.0);
    const double push = n.dot(step), push_v = n.dot(v_m);
    if (push < 0.0) step -= (1.0 - s_) * push * n;
    if (push_v < 0.0) v_sd_ -= (1.0 - s_) * push_v * n;
    // In deficit: backed out toward the tool by what would pay it.
    if (E_obs < 0.0) step += std::min(give * -E_obs / f, e) * n;
  }
  p_sd_ += step;
  p_prev_ = p_m;
}

}  // namespace telesar
