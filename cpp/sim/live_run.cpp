#include "live_run.hpp"

#include <chrono>
#include <stdexcept>
#include <thread>

namespace telesar::sim {

namespace {

constexpr std::chrono::microseconds kGateSleep{200};  // the poll of the mailbox at the gate

template <std::size_t N>
void copy(std::array<double, N>& out, const double* in, int n) {
  for (int i = 0; i < n; ++i) out[static_cast<size_t>(i)] = in[i];
}

}  // namespace

LiveChannel::LiveChannel(const LiveCommand& first, int dof, int ring_capacity) : staged_(first), ring_(ring_capacity) {
  state_.q = VectorXq::Zero(dof), state_.qd = VectorXq::Zero(dof), state_.tau = VectorXq::Zero(dof);
  state_.X_WT0 = state_.X_WT = first.target.X_WT0;  // until the loop publishes the plant's
  state_.p_theory = first.target.X_WT0.p;             // at rest on the target: the theory's too
  post();
}

void LiveChannel::post() {
  ++staged_.serial;
  mailbox_.back() = staged_;
  mailbox_.publish();
}

LiveState LiveChannel::state() const {
  const std::lock_guard<std::mutex> lock(state_mutex_);
  return state_;
}

long run_live(MujocoRollout& loop, ControlTick& control, LiveChannel& channel, int nbody) {
  if (!control.impedance()) throw std::invalid_argument("run_live: the tick needs an impedance controller");
  ImpedanceController& controller = *control.impedance();
  const MujocoRollout::Running running(loop, "live");
  loop.set_noise_wrap(true);
  const MujocoPlant& plant = loop.plant();
  const int n = plant.nv;
  const VectorXq zeros = VectorXq::Zero(n);  // the torque of a braked tick
  LiveCommand command;  // in force
  TargetImpedance theory;
  std::uint64_t refused = 0;
  long ticks = 0;
  int body = -1;
  bool first = true, resync = true, waiting = false;
  std::uint64_t gate_serial = 0;  // the command the state last said the loop waits under
  for (;;) {
    // A new command: what changed is applied now, between two ticks.
    if (channel.mailbox_.take()) {
      const LiveCommand& next = channel.mailbox_.front();
      if (first || next.gains_version != command.gains_version) {
        try {
          controller.set_gains(next.gains);
        } catch (const std::invalid_argument&) {
          ++refused;
        }
        const ImpedanceGains& g = controller.gains();
        theory.set_gains(g.Md, g.Bd, g.Kd, loop.dt());
      }
      if (next.redundancy != controller.redundancy()) {
        try {
          controller.set_redundancy(next.redundancy);
        } catch (const std::invalid_argument&) {
          ++refused;
        }
      }
      const bool observer = next.observer_gain > 0.0;
      if (observer && (first || !controller.has_disturbance_observer() || next.observer_gain != command.observer_gain ||
                       next.observer_delay != command.observer_delay)) {
        controller.set_disturbance_observer(next.observer_gain, loop.dt(), next.observer_delay);
      } else if (!observer) {
        controller.disable_disturbance_observer();
      }
      if (body >= 0) {  // the old perturbation off (the new one is written before each tick)
        for (int k = 0; k < 6; ++k) plant.xfrc_applied[6 * body + k] = 0.0;
      }
      body = next.perturb_body >= 0 && next.perturb_body < nbody ? next.perturb_body : -1;
      if (first || next.pace != command.pace) loop.set_pace(next.pace);
      if (first) {  // the plant as the run starts, before its first tick
        const RolloutSnapshot start = loop.snapshot();
        const std::lock_guard<std::mutex> lock(channel.state_mutex_);
        LiveState& s = channel.state_;
        s.t = start.t, s.q = start.q, s.qd = start.qd, s.X_WT.p = start.p_WT, s.X_WT.R = start.R_WT;
        s.X_WT0 = next.target.X_WT0, s.gains = controller.gains(), s.redundancy = controller.redundancy();
      }
      resync = resync || next.resync_theory;
      // A moved target moves the theory's error the other way: its tool stays where it was.
      if (!first) theory.reset(theory.error() - (next.target.X_WT0.p - command.target.X_WT0.p), theory.rate());
      command = next;
      first = false;
    }
    if (command.stop) break;

    // At the gate: wait for the next command (the pace's clock restarts on leaving it).
    if (loop.time() >= command.until - 0.5 * loop.dt()) {
      if (!waiting || gate_serial != command.serial) {  // says so once per command
        const std::lock_guard<std::mutex> lock(channel.state_mutex_);
        channel.state_.waiting = waiting = true;
        channel.state_.serial = gate_serial = command.serial;
      }
      std::this_thread::sleep_for(kGateSleep);
      continue;
    }
    if (waiting) loop.set_pace(command.pace), waiting = false;

    // One tick with the perturbation applied over it.
    if (body >= 0) {
      for (int k = 0; k < 6; ++k) plant.xfrc_applied[6 * body + k] = command.perturb_wrench[k];
    }
    const TickResult& result = loop.tick(control, command.target);
    const ImpedanceStep& step = controller.last();
    const VectorXq& sent = result.brake ? zeros : result.tau;
    const SafetySupervisor& supervisor = control.supervisor();
    const RolloutSnapshot read = loop.snapshot();  // the true state the tick read
    ++ticks;

    // The theory at the reading (restarted from the measured error when asked), then one period on.
    const Vector3d& p_WT0 = command.target.X_WT0.p;
    if (resync) theory.reset(step.error_WT.head<3>(), step.V_WT.head<3>() - command.target.V_WT0.head<3>());
    resync = false;
    const Vector3d p_theory = p_WT0 + theory.error();
    theory.step(step.F_ext_WT.head<3>());

    // The record of the tick and the state for other threads.
    if (LiveRecord* r = channel.ring_.claim()) {
      r->t = read.t, r->serial = command.serial;
      copy(r->p_WT, read.p_WT.data(), 3), copy(r->p_WT0, p_WT0.data(), 3), copy(r->p_theory, p_theory.data(), 3);
      copy(r->v_WT, step.V_WT.data(), 3), copy(r->F_ext_WT, step.F_ext_WT.data(), 6);
      const ImpedanceGains& g = controller.gains();
      for (int k = 0; k < 3; ++k) r->Md[k] = g.Md(k, k), r->Bd[k] = g.Bd(k, k), r->Kd[k] = g.Kd(k, k);
      copy(r->q, read.q.data(), n), copy(r->qd, read.qd.data(), n), copy(r->tau, sent.data(), n);
      r->redundancy = static_cast<std::int32_t>(controller.redundancy());
      r->observer = controller.has_disturbance_observer();
      r->saturated = step.saturated;
      r->state = static_cast<std::int32_t>(supervisor.state());
      r->active = supervisor.active(), r->latched = supervisor.latched();
      channel.ring_.commit();
    }
    const std::lock_guard<std::mutex> lock(channel.state_mutex_);
    LiveState& s = channel.state_;
    s.t = read.t, s.ticks = ticks, s.waiting = false, s.serial = command.serial, s.gains_refused = refused;
    s.q = read.q, s.qd = read.qd, s.tau = sent;
    s.state = static_cast<std::int32_t>(supervisor.state());
    s.active = supervisor.active(), s.latched = supervisor.latched();
    s.X_WT.p = read.p_WT, s.X_WT.R = read.R_WT, s.X_WT0 = command.target.X_WT0;
    s.F_ext_WT = step.F_ext_WT, s.error_WT = step.error_WT, s.p_theory = p_theory;
    s.gains = controller.gains(), s.redundancy = controller.redundancy();
    s.observer = controller.has_disturbance_observer(), s.saturated = step.saturated;
  }
  if (body >= 0) {
    for (int k = 0; k < 6; ++k) plant.xfrc_applied[6 * body + k] = 0.0;
  }
  return ticks;
}

}  // namespace telesar::sim
