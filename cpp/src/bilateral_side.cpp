#include "telesar/bilateral_side.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "telesar/jacobian.hpp"
#include "telesar/kinematics.hpp"
#include "telesar/rnea.hpp"
#include "telesar/so3.hpp"

namespace telesar {

BilateralSide::BilateralSide(const ArmModel& model, const WristSensor& sensor, ImpedanceController* controller,
                             const BilateralSideSettings& settings, const BilateralMethod& method)
    : model_(model),
      data_(model_),
      sensor_(sensor),
      controller_(controller),
      settings_(settings),
      method_(method),
      tau_(model.dof()) {
  const int n = model_.dof();
  if (controller && controller->model().dof() != n) throw std::invalid_argument("BilateralSide: dof mismatch");
  if (!controller && settings.friction.size() != n)
    throw std::invalid_argument("BilateralSide: a rendering side needs its friction (dof,)");
  if (!method.port_v != !method.port_w) throw std::invalid_argument("BilateralSide: TDPA needs both ports");
  if (controller && method.port_v && !method.reference)
    throw std::invalid_argument("BilateralSide: TDPA at an impedance side needs its PassiveReference");
  if (method.wave && method.port_v) throw std::invalid_argument("BilateralSide: one method at a time");
  if (!controller) check_wrist_sensor(sensor_);
}

void BilateralSide::kinematics(const VectorXq& q, const VectorXq& qd, Pose& X, Vector6d& V) {
  forward_kinematics(model_, data_, q);
  tool_jacobian(model_, data_);
  X = data_.X_WT;
  V = data_.J_WT * qd;
}

Eigen::Vector2d BilateralSide::E_in() const {
  if (method_.wave) return method_.wave->sent_energy();
  if (method_.port_v) return {method_.port_v->energy_in(), method_.port_w->energy_in()};
  return Eigen::Vector2d::Zero();
}

Vector6d BilateralSide::W() const { return method_.wave ? method_.wave->sent_integral() : Vector6d::Zero(); }

Vector6d BilateralSide::damping(const Vector6d& V, const LinkSample& other) {
  // The link's output here is the work this side does on what it touches: -F . V.
  Vector6d out = Vector6d::Zero();
  if (!method_.port_v) return out;
  PassivityPort* ports[2] = {method_.port_v, method_.port_w};
  for (int k = 0; k < 2; ++k) {
    const Vector3d F = -F_measured_.segment<3>(3 * k);
    const Vector3d v = V.segment<3>(3 * k);
    ports[k]->step(F, v, other.E_in[k]);
    out.segment<3>(3 * k) = -ports[k]->alpha() * v;
  }
  return out;
}

void BilateralSide::receive_wave(const LinkSample& other, bool received, double now) {
  // This tick's playout of the other side's waves (nothing received yet: the playout alone).
  if (received) method_.wave->receive(other.timestamp, other.W, other.E_in, now);
  else method_.wave->receive(std::nan(""), Vector6d::Zero(), Eigen::Vector2d::Zero(), now);
}

const VectorXq& BilateralSide::render(const VectorXq& q, const VectorXq& qd, const Vector6d& wrench_S,
                                      const LinkSample& other, bool received, double now) {
  // Gravity and the modelled joint friction, smoothed over friction_speed.
  gravity_torques(model_, data_, q);
  const int n = model_.dof();
  for (int i = 0; i < n; ++i)
    tau_[i] = data_.tau[i] + settings_.friction[i] * std::tanh(qd[i] / settings_.friction_speed);
  // J^T of the passivity damping and of the wave's or the reflected wrench.
  kinematics(q, qd, X_, V_);
  const Vector6d& V = V_;
  Vector6d wrench = damping(V, other);
  if (method_.wave) {
    receive_wave(other, received, now);
    wrench += method_.wave->master(V);
  } else if (settings_.reflects) {
    Vector6d reflected = settings_.force_scale * other.F;
    if (method_.port_v) {  // faded as the port's budget runs out
      reflected.head<3>() = method_.port_v->scale_force(reflected.head<3>(), V.head<3>());
      reflected.tail<3>() = method_.port_w->scale_force(reflected.tail<3>(), V.tail<3>());
    }
    wrench += reflected;
  }
  if ((wrench.array() != 0.0).any()) tau_ += data_.J_WT.transpose() * wrench;
  // The operator's wrench for the packet: the handle sensor less the handle's own mass.
  F_measured_ = estimate_external_wrench(model_, sensor_, data_, qd, VectorXq::Zero(n), wrench_S);
  for (int i = 0; i < n; ++i) {
    const double limit = model_.links()[static_cast<size_t>(i)].tau_max;
    tau_[i] = std::min(std::max(tau_[i], -limit), limit);
  }
  return tau_;
}

const VectorXq& BilateralSide::torque(const VectorXq& q, const VectorXq& qd, const Vector6d& wrench_S,
                                      const LinkSample& other, bool received, double q_joint0, double qd_joint0,
                                      double now) {
  if (!controller_) return render(q, qd, wrench_S, other, received, now);
  const ImpedanceTarget& t = target(q, qd, other, received, other.X, 1.0, q_joint0, qd_joint0, now);
  const ImpedanceStep& step = controller_->step_from_sensor(q, qd, wrench_S, t);
  measured(step.F_ext_WT);
  tau_ = step.tau;
  return tau_;
}

const ImpedanceTarget& BilateralSide::target(const VectorXq& q, const VectorXq& qd, const LinkSample& other,
                                             bool received, const Pose& X_follow, double blend, double q_joint0,
                                             double qd_joint0, double now) {
  kinematics(q, qd, X_, V_);
  const Vector6d extra = damping(V_, other);
  ImpedanceTarget& target = target_;
  target = ImpedanceTarget{};
  target.X_WT0 = X_follow, target.q_joint0 = q_joint0, target.qd_joint0 = qd_joint0;
  target.V_WT0 = blend * settings_.twist_gain.cwiseProduct(other.V);
  const bool engaged = blend >= 1.0;
  if (method_.wave) {
    // Once engaged, the target moved by the master's wave, its start where the blend left it
    // (a pose that is not one is refused by start(): checked first, nothing throws in a tick).
    const bool startable = X_follow.p.allFinite() && is_rotation(X_follow.R);
    if (engaged && !wave_started_ && startable) method_.wave->start(X_follow), wave_started_ = true;
    receive_wave(other, received, now);
    if (wave_started_) {
      target.X_WT0 = method_.wave->slave(X_, V_, settings_.wave_K, settings_.wave_B, other.X);
      target.V_WT0 = method_.wave->target_twist();
      return target;  // no target wrench: the wave's force is in its target
    }
  }
  if (method_.reference && engaged) {
    // The reference moved into a contact only as far as the port's budget pays.
    PassiveReference& ref = *method_.reference;
    ref.step(X_follow.p, target.V_WT0.head<3>(), F_measured_.head<3>(), X_.p, method_.port_v->observed());
    target.X_WT0.p = ref.position();
    target.V_WT0.head<3>() = ref.velocity();
  }
  if (settings_.wrench_gain != 0.0 || method_.port_v) target.F_WT0 = blend * settings_.wrench_gain * other.F + extra;
  return target;
}

}  // namespace telesar
