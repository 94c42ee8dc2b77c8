#include "telesar/wave.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "telesar/so3.hpp"

namespace telesar {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

WavePort::WavePort(double dt, double b, bool energy_limit)
    : dt_(dt), b_(b), sqrt_2b_(std::sqrt(2.0 * b)), energy_limit_(energy_limit) {
  if (!(std::isfinite(dt) && dt > 0.0)) throw std::invalid_argument("WavePort: dt must be finite and > 0 [s]");
  if (!(std::isfinite(b) && b > 0.0)) throw std::invalid_argument("WavePort: b must be finite and > 0");
}

bool WavePort::receive(const Vector3d& W_received, double E_received, Vector3d& w) {
  if (!W_received.allFinite() || !std::isfinite(E_received)) return false;
  // The increment of the received integral over what was used: a lost wave comes later.
  w = (W_received - W_last_) / dt_;
  const double E = 0.5 * w.squaredNorm() * dt_;
  const double available = E_received - E_used_ - E_corr_;
  if (energy_limit_ && E > available) {
    // At most the energy received; the rest of the increment is dropped (a drift).
    const double scale = available > 0.0 ? std::sqrt(available / E) : 0.0;
    limited_ += E - scale * scale * E;
    w *= scale;
  }
  E_used_ += 0.5 * w.squaredNorm() * dt_;
  W_last_ = W_received;
  E_received_ = E_received;
  return true;
}

void WavePort::sync(const Vector3d& W_received, double E_received) {
  W_last_ = W_received;
  E_used_ = E_received_ = E_received;
}

void WavePort::send(const Vector3d& w) {
  W_sent_ += w * dt_;
  E_sent_ += 0.5 * w.squaredNorm() * dt_;
}

const Vector3d& WavePort::master(const Vector3d& V, const Vector3d& W_received, double E_received) {
  Vector3d v;
  if (!V.allFinite() || !receive(W_received, E_received, v)) {
    out_.setConstant(kNaN);
    return out_;
  }
  F_ = b_ * V - sqrt_2b_ * v;
  send(sqrt_2b_ * V - v);
  out_ = F_;
  return out_;
}

const Vector3d& WavePort::slave(const Vector3d& e, const Vector3d& V_s, double K, double B, const Vector3d& W_received,
                                double E_received, const Vector3d& d, double drift_gain) {
  Vector3d u;
  const bool gains =
      std::isfinite(K) && K >= 0.0 && std::isfinite(B) && B >= 0.0 && std::isfinite(drift_gain) && drift_gain >= 0.0;
  if (!e.allFinite() || !V_s.allFinite() || !d.allFinite() || !gains || !receive(W_received, E_received, u)) {
    out_.setConstant(kNaN);
    return out_;
  }
  // V_sd = (sqrt(2b) u - F_s) / b with F_s = K e + B (V_sd - V_s), solved for V_sd.
  out_ = (sqrt_2b_ * u - K * e + B * V_s) / (b_ + B);
  F_ = K * e + B * (out_ - V_s);
  send(u - (2.0 / sqrt_2b_) * F_);
  // The drift correction: the work it makes the coupling do on the slave, from the reserve.
  Vector3d c = drift_gain * d;
  const double cost = F_.dot(c) * dt_;  // [J]
  if (cost > 0.0) {
    const double reserve = std::max(E_received_ - E_used_ - E_corr_, 0.0);
    if (cost > reserve) c *= reserve / cost;
    E_corr_ += std::min(cost, reserve);
  }
  out_ += c;
  return out_;
}

WavePlayout::WavePlayout(double delay) : delay_(delay) {
  if (!(std::isfinite(delay) && delay >= 0.0))
    throw std::invalid_argument("WavePlayout: delay must be finite and >= 0 [s]");
}

void WavePlayout::push(double t_sent, const Vector6d& W, const Eigen::Vector2d& E, double now) {
  if (count_ > 0 && !(t_sent > t_[newest_])) return;
  newest_ = (newest_ + 1) % kCapacity;
  count_ = std::min(count_ + 1, kCapacity);
  t_[newest_] = t_sent, W_[newest_] = W, E_[newest_] = E;
  offset_ = std::min(offset_, now - t_sent);
}

void WavePlayout::play(double now, Vector6d& W, Eigen::Vector2d& E) const {
  if (count_ == 0) {
    W.setZero(), E.setZero();
    return;
  }
  // The newest packet sent by the playout time, and the one after it.
  const double tau = now - offset_ - delay_;
  int i = newest_, later = -1;
  for (int n = 0; n < count_ - 1 && t_[i] > tau; ++n) later = i, i = (i - 1 + kCapacity) % kCapacity;
  if (later < 0 || t_[i] > tau) {  // beyond the newest, or before the oldest kept
    W = W_[i], E = E_[i];
    return;
  }
  const double s = (tau - t_[i]) / (t_[later] - t_[i]);
  W = W_[i] + s * (W_[later] - W_[i]);
  E = E_[i] + s * (E_[later] - E_[i]);
}

WaveSide::WaveSide(double dt, double b, double b_rot, bool energy_limit, double drift_gain, double playout)
    : dt_(dt), drift_gain_(drift_gain), trans_(dt, b, energy_limit), rot_(dt, b_rot, energy_limit), playout_(playout) {
  if (!(std::isfinite(drift_gain) && drift_gain >= 0.0))
    throw std::invalid_argument("WaveSide: drift_gain must be finite and >= 0 [1/s]");
}

void WaveSide::receive(double t_sent, const Vector6d& W, const Eigen::Vector2d& E, double now) {
  if (std::isfinite(t_sent) && std::isfinite(now) && W.allFinite() && E.allFinite()) playout_.push(t_sent, W, E, now);
  if (std::isfinite(now)) playout_.play(now, W_, E_);
}

const Vector6d& WaveSide::master(const Vector6d& V_WM) {
  if (!V_WM.allFinite()) {
    wrench_.setConstant(kNaN);  // nothing accumulated on either port
    return wrench_;
  }
  // The link's wrench on the handle: against F_m.
  wrench_.head<3>() = -trans_.master(V_WM.head<3>(), W_.head<3>(), E_(0));
  wrench_.tail<3>() = -rot_.master(V_WM.tail<3>(), W_.tail<3>(), E_(1));
  return wrench_;
}

void WaveSide::start(const Pose& X_WT0) {
  if (!X_WT0.p.allFinite() || !is_rotation(X_WT0.R))
    throw std::invalid_argument("WaveSide::start: X_WT0 must be a finite pose with a rotation matrix");
  X_WT0_ = X_WT0;
  V_WT0_.setZero();
  trans_.sync(W_.head<3>(), E_(0));
  rot_.sync(W_.tail<3>(), E_(1));
}

const Pose& WaveSide::slave(const Pose& X_WT, const Vector6d& V_WT, const Eigen::Vector2d& K, const Eigen::Vector2d& B,
                            const Pose& X_WM) {
  const bool finite = X_WT.p.allFinite() && X_WT.R.allFinite() && X_WM.p.allFinite() && X_WM.R.allFinite() &&
                      V_WT.allFinite() && K.allFinite() && B.allFinite() && (K.array() >= 0.0).all() &&
                      (B.array() >= 0.0).all();
  if (!finite) {
    V_WT0_.setConstant(kNaN);  // the controller's fault path; nothing accumulated, the target kept
    return X_WT0_;
  }
  // The target's offset from the tool: e = x_sd - x_s, and the rotation from the tool to it.
  const Vector3d e = X_WT0_.p - X_WT.p;
  const Vector3d e_rot = rotation_vector(X_WT0_.R * X_WT.R.transpose());
  // Its drift from the master's pose as received.
  const Vector3d d = X_WM.p - X_WT0_.p;
  const Vector3d d_rot = rotation_vector(X_WM.R * X_WT0_.R.transpose());
  V_WT0_.head<3>() = trans_.slave(e, V_WT.head<3>(), K(0), B(0), W_.head<3>(), E_(0), d, drift_gain_);
  V_WT0_.tail<3>() = rot_.slave(e_rot, V_WT.tail<3>(), K(1), B(1), W_.tail<3>(), E_(1), d_rot, drift_gain_);
  // The target moves at its twist over the tick (the rotation in the world frame).
  X_WT0_.p += V_WT0_.head<3>() * dt_;
  const double angle = V_WT0_.tail<3>().norm() * dt_;
  if (angle > 0.0) X_WT0_.R = Eigen::AngleAxisd(angle, V_WT0_.tail<3>().normalized()).toRotationMatrix() * X_WT0_.R;
  return X_WT0_;
}

Vector6d WaveSide::sent_integral() const {
  Vector6d W;
  W << trans_.sent_integral(), rot_.sent_integral();
  return W;
}

Eigen::Vector2d WaveSide::sent_energy() const { return {trans_.sent_energy(), rot_.sent_energy()}; }

}  // namespace telesar
