// The slave's position-modulating passivity controller (TDPA with a position-forward link:
// Artigas, Ryu, Preusche 2010, position drift compensation): the slave's impedance reference
// p_sd follows the master's position p_m as received, but the part of a tick's move that
// pushes against the measured contact force F (F . step < 0) is scaled by
//   s = clamp((E_obs - W_c) / energy_ref, 0, 1),
// E_obs the slave port's passivity observer (telesar/passivity.hpp) and W_c the work the
// reference has already committed: the tool e [m] behind it along the push,
// W_c = e (K e - |F|) (the most a spring K stretched by e does while its force rises from |F|
// to K e). The lag p_m - p_sd (the position drift) is given back at drift_gain [1/s] by the
// same rule: freely where it pushes nothing (free space, moving off a contact), from the
// budget where it pushes. A port in deficit (E_obs < 0: the arm's settling did more work than
// the estimate) backs the reference out of the contact at drift_gain by the distance that
// would pay it, -E_obs / |F| (at most back to the tool): the environment then returns the
// energy, which the port keeps for its deficit (telesar/passivity.hpp). A stiff position follower thus cannot do work
// on its environment that the master's side has not put in, at a position error instead of a damping (which at a slow
// press cannot take the energy out). All 3-vectors world frame. No allocation.
#pragma once

#include "telesar/types.hpp"

namespace telesar {

struct PassiveReferenceSettings {
  double stiffness = 1500.0;   // [N/m] the slave's impedance Kd (for the committed work)
  double energy_ref = 3e-3;    // [J] the budget over which the push is scaled down
  double drift_gain = 5.0;     // [1/s] the drift's give-back rate
};

class PassiveReference {
 public:
  // dt [s]; throws std::invalid_argument on dt, stiffness or energy_ref <= 0, drift_gain < 0
  // or non-finite.
  PassiveReference(double dt, const PassiveReferenceSettings& settings = {});
  // One tick: the master's position p_m [m] and velocity v_m [m/s] as received, the contact
  // force F [N] on the tool as measured (the environment's on it), the tool's position p_s [m],
  // the port's E_obs [J]. Writes position() and velocity(); the first call starts the
  // reference at p_m. Non-finite input: both NaN (the controller's fault path), no state change.
  void step(const Vector3d& p_m, const Vector3d& v_m, const Vector3d& F, const Vector3d& p_s, double E_obs);
  void reset() { started_ = false; }

  const Vector3d& position() const { return p_sd_; }  // [m] the modulated reference
  const Vector3d& velocity() const { return v_sd_; }  // [m/s] its twist's translation
  Vector3d drift() const { return p_prev_ - p_sd_; }  // [m] the master's received position less it
  double scale() const { return s_; }                 // the last tick's push factor s

 private:
  double dt_;
  PassiveReferenceSettings settings_;
  bool started_ = false;
  Vector3d p_sd_ = Vector3d::Zero(), v_sd_ = Vector3d::Zero(), p_prev_ = Vector3d::Zero();
  double s_ = 1.0;
};

}  // namespace telesar
