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
}

const Vector3d& PassivityPort::step(const Vector3d& F_ch, const Vector3d& V, double E_in_other) {
  alpha_ = 0.0;
  if (!F_ch.allFinite() || !V.allFinite() || !std::isfinite(E_in_other)) {
    out_.setConstant(std::numeric_limits<double>::quiet_NaN());
    return out_;
  }
  out_ = F_ch;
  const double P = F_ch.dot(V);  // [W] into this side's arm
  if (P <= 0.0) {  // this side pushes energy into the link
    E_in_ -= P * dt_;
    return out_;
  }
  if (settings_.admittance) {
    // The measured output counted; the deficit damped out of the arm's motion from now on.
    E_out_ += P * dt_;
    const double deficit = E_out_ - E_in_other, v2 = V.squaredNorm();
    if (deficit > 0.0 && v2 > settings_.v_min * settings_.v_min) {
      alpha_ = std::min(deficit / (dt_ * v2), settings_.alpha_max);
      out_ = F_ch - alpha_ * V;
      dissipated_ += alpha_ * v2 * dt_;
    }
    unbounded_ = std::max(unbounded_, deficit);  // the largest deficit seen
    return out_;
  }
  // An output: at most what the other side put in (the observer kept >= 0).
  const double excess = E_out_ + P * dt_ - std::max(E_in_other, E_out_);
  if (excess > 0.0) {
    const double v2 = V.squaredNorm();
    if (v2 > settings_.v_min * settings_.v_min) {
      alpha_ = std::min(excess / (dt_ * v2), settings_.alpha_max);
      out_ = F_ch - alpha_ * V;
    }
    const double taken = alpha_ * v2 * dt_;  // [J]
    dissipated_ += taken;
    unbounded_ += std::max(excess - taken, 0.0);
  }
  E_out_ += out_.dot(V) * dt_;
  return out_;
}

}  // namespace telesar
