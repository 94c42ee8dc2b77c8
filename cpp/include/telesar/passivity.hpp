// The time-domain passivity approach for one side of the delayed bilateral link (Ryu and
// Hannaford 2002; Artigas, Ryu, Preusche, Hirzinger 2011: the time-delay power network), one
// port of three dimensions (the translation [N, m/s] or the rotation [N m, rad/s]).
//
// The power the link (the channel with its coupling) delivers to this side's arm,
// P = F_ch . V [W], is integrated into the port's net energy (into the link positive) and split
// into the energy this side has put into the link, E_in (sent to the other side), and the
// energy it has taken out, E_out: each increment of the net by its sign (band 0), or the net's
// moves beyond a dead band of width `band` [J] (a backlash: a sensor's noise, which moves the
// net back and forth, is not counted as flow both ways; the observers then err by at most
// band / 2 each). The link is passive in the direction other -> this side while
// E_out <= the other side's E_in as last received (a delay old: the passivity observer
// E_obs = E_in_other - E_out >= 0): E_in and E_out never decrease, so E_out <= E_in_other
// on both sides bounds what the two-port gives out by what it took in. The passivity
// controller keeps it so: an output that would exceed what came in is taken out by a damping
// alpha on this side's velocity, F = F_ch - alpha V, alpha = excess / (dt |V|^2) (at most
// alpha_max); below v_min nothing can be dissipated and the excess is counted (unbounded).
// Beyond `reserve` [J] of unspent budget the surplus is handed back: counted out here and in
// for the other side (it stays the energy the operator or the environment put in, now the
// other side's to spend). Energy that enters at this port while its output exceeds what it
// may spend (a deficit the controller could not take out) first pays that deficit back: it is
// credited to this side's own budget instead of sent (the total out stays bounded by the total
// in: each joule that entered is either sent or credited here, never both). No allocation.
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
  double band = 0.0;  // [J] the observers' dead band on the net energy (0: the classic split)
  double reserve = std::numeric_limits<double>::infinity();  // [J] budget kept; beyond: handed back
  double scale_energy = 1e-3;  // [J] the budget below which scale_force() scales down
  double scale_tau = 5e-3;     // [s] the low-pass on the velocity that says a force works along it
};

class PassivityPort {
 public:
  // dt [s] the control period; throws std::invalid_argument on dt <= 0, alpha_max <= 0,
  // v_min < 0, band < 0, reserve < 0, scale_energy <= 0 or scale_tau < 0 (NaN included).
  explicit PassivityPort(double dt, const PassivitySettings& settings = {});
  // One tick: the force F_ch the link would apply to this side's arm, the arm's velocity V,
  // the other side's E_in [J] as last received (the largest so far is used: a stale or
  // reordered value cannot lower it); returns the force to apply. Non-finite input: the force
  // is returned as NaN (the controller's fault path), nothing is accumulated.
  const Vector3d& step(const Vector3d& F_ch, const Vector3d& V, double E_in_other);
  // A force F this side renders (an impedance-type passivity controller on it), the arm's
  // velocity V: where F works along V (low-passed over scale_tau, so that a still arm's noise
  // does not toggle it) it is scaled by clamp(E_obs / scale_energy, 0, 1), the budget after
  // the last step; as it is elsewhere. Call once per tick; non-finite input: NaN out.
  const Vector3d& scale_force(const Vector3d& F, const Vector3d& V);

  double energy_in() const { return E_in_; }     // [J] put into the link: to send
  double energy_out() const { return E_out_; }   // [J] taken out of it
  double dissipated() const { return dissipated_; }  // [J] by the passivity controller
  double unbounded() const { return unbounded_; }    // [J] of excess it could not take out
  double returned() const { return returned_; }      // [J] of surplus handed back
  double alpha() const { return alpha_; }            // the last tick's damping
  double scale() const { return scale_; }            // scale_force()'s last factor
  double credited() const { return credit_; }        // [J] entered here, paying a deficit back
  double observed() const { return E_other_ + credit_ - E_out_; }  // E_obs [J] after the last step
  double observed(double E_in_other) const { return E_in_other + credit_ - E_out_; }  // E_obs [J]

 private:
  void account(double P);  // the net energy's move by -P dt split into E_in, E_out

  double dt_;
  PassivitySettings settings_;
  double E_in_ = 0.0, E_out_ = 0.0, dissipated_ = 0.0, unbounded_ = 0.0, alpha_ = 0.0, returned_ = 0.0;
  double net_ = 0.0, anchor_ = 0.0;  // [J] the net energy, the band's centre
  double E_other_ = 0.0;             // [J] the largest E_in_other received
  double credit_ = 0.0;              // [J] entered here while in deficit, kept (not sent)
  Vector3d out_ = Vector3d::Zero(), scaled_ = Vector3d::Zero(), V_low_ = Vector3d::Zero();
  double scale_ = 1.0;
};

}  // namespace telesar
