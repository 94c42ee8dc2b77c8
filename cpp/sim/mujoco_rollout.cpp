#include "mujoco_rollout.hpp"

#include <time.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace telesar::sim {

namespace {

constexpr double kMaxValue = 1e10;  // mjMAXVAL: MuJoCo's bound of a sane state
constexpr std::int64_t kMaxBehind = 100'000'000;  // [ns] a paced run this late starts its clock over

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// Throws MuJoCo's warning (mju_warningText) if an entry of x (n,) is NaN or beyond mjMAXVAL, as
// mj_checkPos / mj_checkVel / mj_checkAcc find it; t [s]: the time of the state.
void check_state(const double* x, int n, const char* what, double t) {
  for (int i = 0; i < n; ++i) {
    if (!(std::abs(x[i]) <= kMaxValue)) {
      char message[200];
      std::snprintf(message, sizeof message,
                    "the simulation diverged at t = %.6f s: MuJoCo warning: Nan, Inf or huge value in %s at "
                    "DOF %d. The simulation is unstable.",
                    t, what, i);
      throw std::runtime_error(message);
    }
  }
}

// std::invalid_argument unless the functions, then the plant's buffers, are all there.
void check(const MujocoFunctions& mj) {
  if (!mj.forward || !mj.jac_site || !mj.forward_skip || !(mj.integrate || mj.runge_kutta))
    throw std::invalid_argument("MuJoCo functions missing");
}

void check(const MujocoPlant& plant) {
  if (!plant.model || !plant.data || plant.nv < 1 || plant.nv > kMaxDof || plant.substeps < 1 ||
      !(plant.timestep > 0.0))
    throw std::invalid_argument("invalid MuJoCo plant");
  if (!plant.dof_frictionloss || !plant.dof_solref || !plant.dof_solimp ||
      plant.brakes_engaged.size() != static_cast<size_t>(MujocoPlant::kBrakeRow * plant.nv))
    throw std::invalid_argument("the MuJoCo plant's brakes are missing");
}

}  // namespace

MujocoRollout::Running::Running(MujocoRollout& rollout, const char* what) : rollout_(rollout) {
  const char* idle = nullptr;
  if (!rollout.running_.compare_exchange_strong(idle, what))
    throw std::runtime_error(std::string("the C++ loop is already running ") + idle + " on this rollout");
  rollout.restart_clock();
}

void MujocoRollout::set_pace(double factor) {
  if (!(std::isfinite(factor) && factor >= 0.0))
    throw std::invalid_argument("pace must be a finite factor >= 0 (0: as fast as possible), got " +
                                std::to_string(factor));
  pace_ = factor;
  restart_clock();
}

void MujocoRollout::restart_clock() { clock_ns_ = monotonic_ns(), clock_t_ = time_; }

void MujocoRollout::wait_for_pace() {
  const auto due = clock_ns_ + static_cast<std::int64_t>(std::llround((time_ - clock_t_) / pace_ * 1e9));
  const std::int64_t now = monotonic_ns();
  if (now - due > kMaxBehind) return restart_clock();
  if (due <= now) return;
  const timespec ts{static_cast<time_t>(due / 1'000'000'000), static_cast<long>(due % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

MujocoRollout::MujocoRollout(const MujocoFunctions& mj, const MujocoPlant& plant, SensorModel& sensors, double time)
    : mj_(mj),
      plant_(plant),
      sensors_(sensors),
      time_(time),
      q_(plant.nv),
      qd_(plant.nv),
      tau_(plant.nv),
      zeros_(VectorXq::Zero(plant.nv)),
      jacp_(static_cast<size_t>(3 * plant.nv)) {
  check(mj);
  check(plant);
  if (sensors.settings().dof != plant.nv) throw std::invalid_argument("the sensor model has another dof");
  snapshot_.q.resize(plant.nv), snapshot_.qd.resize(plant.nv);
  publish();
}

void MujocoRollout::publish() {
  const double* p = plant_.site_xpos + 3 * plant_.tool_site;
  const double* R = plant_.site_xmat + 9 * plant_.tool_site;
  const std::lock_guard<std::mutex> lock(snapshot_mutex_);
  snapshot_.t = time_;
  snapshot_.ticks = noise_used_;
  for (int i = 0; i < plant_.nv; ++i) snapshot_.q[i] = plant_.qpos[i], snapshot_.qd[i] = plant_.qvel[i];
  for (int r = 0; r < 3; ++r) {
    snapshot_.p_WT[r] = p[r];
    for (int c = 0; c < 3; ++c) snapshot_.R_WT(r, c) = R[3 * r + c];
  }
}

RolloutSnapshot MujocoRollout::snapshot() const {
  const std::lock_guard<std::mutex> lock(snapshot_mutex_);
  return snapshot_;
}

void MujocoRollout::physics_step(bool first) {
  // mj_step's order: the checks of qpos and qvel, the forward dynamics, the check of qacc, the integrator.
  check_state(plant_.qpos, plant_.nv, "QPOS", time_);
  check_state(plant_.qvel, plant_.nv, "QVEL", time_);
  mj_.forward_skip(plant_.model, plant_.data, first ? mj_.stage_vel : 0, 1);
  check_state(plant_.qacc, plant_.nv, "QACC", time_);
  if (mj_.integrate) mj_.integrate(plant_.model, plant_.data);
  else mj_.runge_kutta(plant_.model, plant_.data, 4);
  time_ += plant_.timestep;
}

const SensorReading& MujocoRollout::read() {
  // Read the sensors now (the last torque still applied).
  if (noise_used_ >= plant_.noise_rows && !wrap_noise_) throw std::runtime_error("the noise table is used up");
  mj_.forward(plant_.model, plant_.data);
  publish();
  Vector6d wrench_S, noise;
  for (int i = 0; i < plant_.nv; ++i)
    q_[i] = plant_.qpos[i], qd_[i] = plant_.qvel[i], tau_[i] = plant_.actuator_force[i];
  for (int k = 0; k < 3; ++k) {
    wrench_S[k] = plant_.sensordata[plant_.force_adr + k];
    wrench_S[3 + k] = plant_.sensordata[plant_.torque_adr + k];
  }
  const long row = noise_used_ % plant_.noise_rows;
  for (int k = 0; k < 6; ++k) noise[k] = plant_.noise[6 * row + k];
  ++noise_used_;
  reading_ = &sensors_.sense(time_, q_, qd_, wrench_S, noise, tau_);
  return *reading_;
}

void MujocoRollout::step(const VectorXq& tau) { hold(tau, true); }

void MujocoRollout::hold(const VectorXq& tau, bool reuse_forward) {
  // Hold the torque over the control period.
  for (int i = 0; i < plant_.nv; ++i) plant_.ctrl[i] = tau[i];
  for (int s = 0; s < plant_.substeps; ++s) physics_step(reuse_forward && s == 0);
  if (pace_ > 0.0) wait_for_pace();
}

void MujocoRollout::brake() {
  // The brakes engaged (they stay until Python's MujocoArm.enable()), then a period of zero torque.
  {
    const int row = MujocoPlant::kBrakeRow;
    for (int i = 0; i < plant_.nv; ++i) {
      const double* engaged = plant_.brakes_engaged.data() + static_cast<size_t>(row * i);
      plant_.dof_frictionloss[i] = engaged[0];
      for (int k = 0; k < MujocoPlant::kSolref; ++k) plant_.dof_solref[MujocoPlant::kSolref * i + k] = engaged[1 + k];
      for (int k = 0; k < MujocoPlant::kSolimp; ++k)
        plant_.dof_solimp[MujocoPlant::kSolimp * i + k] = engaged[1 + MujocoPlant::kSolref + k];
    }
    braked_ = true;
  }
  // The brakes' constraints differ from those of the read's mj_forward: every stage recomputed.
  hold(zeros_, false);
}

const TickResult& MujocoRollout::tick(ControlTick& control, const ImpedanceTarget& target) {
  const SensorReading& reading = read();
  // The simulated arm reports no bus faults, and its readings are fresh (ages 0).
  const TickResult& out = control.step(reading.q, reading.qd, reading.wrench_S, target, 0u, 0, 0);
  saturated_ += out.saturated != 0;
  if (out.brake) brake();
  else step(out.tau);
  return out;
}

long MujocoRollout::run_until(ControlTick& control, const ImpedanceTarget& target, double t_end) {
  const Running running(*this, "run_until");
  long ticks = 0;
  while (time_ < t_end - 0.5 * dt()) {
    tick(control, target);
    ++ticks;
  }
  return ticks;
}

PushRecord MujocoRollout::push(ControlTick& control, const ImpedanceTarget& target, PushingHand& hand,
                               double record, double timeout) {
  const Running running(*this, "push");
  PushRecord out;
  const double* xpos = plant_.site_xpos + 3 * plant_.tool_site;
  const double* com = plant_.xipos + 3 * plant_.hand_body;
  double* xfrc = plant_.xfrc_applied + 6 * plant_.hand_body;
  while (!hand.released() || time_ < hand.release_time() + record + 0.5 * dt()) {
    if (time_ > timeout) {
      out.timed_out = true;
      break;
    }
    // The true tool state (MuJoCo's last kinematics) and the hand's force on it.
    const Vector3d p(xpos[0], xpos[1], xpos[2]);
    mj_.jac_site(plant_.model, plant_.data, jacp_.data(), nullptr, plant_.tool_site);
    Vector3d v = Vector3d::Zero();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < plant_.nv; ++c) v[r] += jacp_[static_cast<size_t>(r * plant_.nv + c)] * plant_.qvel[c];
    const Vector3d f = hand.force(time_, p, v);
    const Vector3d r = p - Vector3d(com[0], com[1], com[2]);
    const Vector3d torque = r.cross(f);
    for (int k = 0; k < 3; ++k) xfrc[k] = f[k], xfrc[3 + k] = torque[k];
    // Record from the release on.
    if (hand.released()) {
      if (out.t.empty()) out.v0 = hand.axis().dot(v);
      out.t.push_back(time_ - hand.release_time());
      out.p_WT.push_back(p);
    }
    tick(control, target);
    ++out.ticks;
  }
  out.saturated_ticks = saturated_;
  return out;
}

}  // namespace telesar::sim
