// The time-domain passivity approach for one side of the delayed bilateral link (Ryu and
// Hannaford 2002; Artigas, Ryu, Preusche, Hirzinger 2011: the time-delay power network), one
// port of three dimensions (the translation [N, m/s] or the rotation [N m, rad/s]).
//
// The power the link (the channel with its coupling) delivers to this side's arm,
// P = F_ch . V [W], split by its sign: the energy this side puts into the link,
// E_in = integral of max(-P, 0) dt, sent to the other side, and the energy it takes out,
// E_out = integral of max(P, 0) dt. The link is passive in the direction other -> this side
// while E_out <= the other side's E_in as last received (a delay old: the passivity observer
// E_obs = E_in_other - E_out >= 0). The passivity controller keeps it so: an output that
// would exceed what came in is taken out by a damping alpha on this side's velocity,
// F = F_ch - alpha V, alpha = excess / (dt |V|^2) (at most alpha_max); below v_min nothing
// can be dissipated and the excess is counted (unbounded). No allocation.
#pragma once

#include <limits>

#include "telesar/types.hpp"

namespace telesar {

struct PassivitySettings {
  double alpha_max = std::numeric_limits<double>::infinity();  // [N s/m] or [N m s/rad]
  double v_min = 1e-5;  // [m/s] or [rad/s] below which no damping is applied
  // false (impedance causality): the damping changes the port's force at once, E_out counts
  // the corrected power. true (admittance causality: the port's force is measured, the
  // damping acts through the arm's dynamics, a tick late): E_out counts the measured power and
  // the damping is the deficit E_out - E_in_other spread over the tick (at most alpha_max).
  bool admittance = false;
};

class PassivityPort {
 public:
  // dt [s] the control period; throws std::invalid_argument on dt <= 0, alpha_max <= 0 or
  // v_min < 0 (NaN included).
  explicit PassivityPort(double dt, const PassivitySettings& settings = {});
  // One tick: the force F_ch the link would apply to this side's arm, the arm's velocity V,
  // the other side's E_in [J] as last received; returns the force to apply. Non-finite input:
  // the force is returned as NaN (the controller's fault path), nothing is accumulated.
  const Vector3d& step(const Vector3d& F_ch, const Vector3d& V, double E_in_other);

  double energy_in() const { return E_in_; }     // [J] put into the link: to send
  double energy_out() const { return E_out_; }   // [J] taken out of it
  double dissipated() const { return dissipated_; }  // [J] by the passivity controller
  double unbounded() const { return unbounded_; }    // [J] of excess it could not take out
  double alpha() const { return alpha_; }            // the last tick's damping
  double observed(double E_in_other) const { return E_in_other - E_out_; }  // E_obs [J]

 private:
  double dt_;
  PassivitySettings settings_;
  double E_in_ = 0.0, E_out_ = 0.0, dissipated_ = 0.0, unbounded_ = 0.0, alpha_ = 0.0;
  Vector3d out_ = Vector3d::Zero();
};

}  // namespace telesar
