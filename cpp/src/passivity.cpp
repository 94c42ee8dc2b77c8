#include "telesar/passivity.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace telesar {

PassivityPort::PassivityPort(double dt, const PassivitySettings& settings) : dt_(dt), settings_(settings) {
  if (!(std::isfinite(dt) && dt > 0.0)) throw std::invalid_argument("PassivityPort: dt must be finite and > 0 [s]");
  if (!(settings.alpha_max > 0.0)) throw std::invalid_argument("PassivityPort: alpha_max must be > 0");
  if (!(std::isfinite(settings.v_min) && settings.v_min >= 0.0))
    throw std::invalid_argument("PassivityPort: v_min must be finite and >= 0");
  if (!(std::isfinite(settings.band) && settings.band >= 0.0))
    throw std::invalid_argument("PassivityPort: band must be finite and >= 0 [J]");
  if (!(settings.reserve >= 0.0)) throw std::invalid_argument("PassivityPort: reserve must be >= 0 [J]");
  if (!(std::isfinite(settings.scale_energy) && settings.scale_energy > 0.0))
    throw std::invalid_argument("PassivityPort: scale_energy must be finite and > 0 [J]");
  if (!(std::isfinite(settings.scale_tau) && settings.scale_tau >= 0.0))
    throw std::invalid_argument("PassivityPort: scale_tau must be finite and >= 0 [s]");
}

void PassivityPort::account(double P) {
  // The net moves by -P dt; beyond the band's half width it drags the band and counts.
  net_ -= P * dt_;
  const double half = 0.5 * settings_.band;
  if (net_ > anchor_ + half) {
    // What enters pays this side's deficit first (kept), the rest is sent.
    const double entered = net_ - half - anchor_;
    const double paid = std::clamp(E_out_ - E_other_ - credit_, 0.0, entered);
    credit_ += paid;
    E_in_ += entered - paid;
    anchor_ = net_ - half;
  } else if (net_ < anchor_ - half) {
    E_out_ += anchor_ - half - net_;
    anchor_ = net_ + half;
  }
}

const Vector3d& PassivityPort::step(const Vector3d& F_ch, const Vector3d& V, double E_in_other) {
  alpha_ = 0.0;
  if (!F_ch.allFinite() || !V.allFinite() || !std::isfinite(E_in_other)) {
    out_.setConstant(std::numeric_limits<double>::quiet_NaN());
    return out_;
  }
  E_other_ = std::max(E_other_, E_in_other);
  out_ = F_ch;
  const double P = F_ch.dot(V);  // [W] into this side's arm
  const double v2 = V.squaredNorm();
  const bool moving = v2 > settings_.v_min * settings_.v_min;
  if (settings_.admittance || P <= 0.0) {
    // The measured output counted; a deficit damped out of the arm's motion from now on.
    account(P);
    const double deficit = -observed();
    if (settings_.admittance && P > 0.0 && deficit > 0.0 && moving) {
      alpha_ = std::min(deficit / (dt_ * v2), settings_.alpha_max);
      out_ = F_ch - alpha_ * V;
      dissipated_ += alpha_ * v2 * dt_;
    }
    if (settings_.admittance) unbounded_ = std::max(unbounded_, deficit);  // the largest deficit seen
  } else {
    // Impedance causality: an output at most what the other side put in, taken out at once.
    const double excess = E_out_ + P * dt_ - std::max(E_other_ + credit_, E_out_);
    if (excess > 0.0 && moving) {
      alpha_ = std::min(excess / (dt_ * v2), settings_.alpha_max);
      out_ = F_ch - alpha_ * V;
    }
    const double taken = alpha_ * v2 * dt_;  // [J]
    dissipated_ += taken;
    unbounded_ += std::max(excess - taken, 0.0);
    account(out_.dot(V));
  }
  // A surplus beyond the reserve handed back to the other side.
  const double surplus = observed() - settings_.reserve;
  if (surplus > 0.0) E_out_ += surplus, E_in_ += surplus, returned_ += surplus;
  return out_;
}

const Vector3d& PassivityPort::scale_force(const Vector3d& F, const Vector3d& V) {
  if (!F.allFinite() || !V.allFinite()) {
    scaled_.setConstant(std::numeric_limits<double>::quiet_NaN());
    return scaled_;
  }
  // The force's work judged on the low-passed velocity; scaled as the budget runs out.
  V_low_ += (dt_ / (settings_.scale_tau + dt_)) * (V - V_low_);
  scale_ = F.dot(V_low_) > 0.0 ? std::clamp(observed() / settings_.scale_energy, 0.0, 1.0) : 1.0;
  scaled_ = scale_ * F;
  return scaled_;
}

}  // namespace telesar
