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

// run_live's state between ticks, and its steps.
class LiveLoop {
 public:
  LiveLoop(MujocoRollout& loop, ControlTick& control, LiveChannel& channel, int nbody)
      : loop_(loop),
        control_(control),
        controller_(*control.impedance()),
        channel_(channel),
        plant_(loop.plant()),
        nbody_(nbody),
        zeros_(VectorXq::Zero(loop.plant().nv)) {}

  long run() {
    for (;;) {
      if (channel_.mailbox_.take()) apply(channel_.mailbox_.front());
      if (command_.stop) break;
      if (at_gate()) continue;
      tick();
    }
    perturb(false);
    return ticks_;
  }

 private:
  // A new command: what changed is applied now, between two ticks.
  void apply(const LiveCommand& next) {
    if (first_ || next.gains_version != command_.gains_version) set_gains(next);
    if (next.redundancy != controller_.redundancy()) {
      try {
        controller_.set_redundancy(next.redundancy);
      } catch (const std::invalid_argument&) {
        ++refused_;
      }
    }
    set_observer(next);
    perturb(false);  // the old perturbation off (the new one is written before each tick)
    body_ = next.perturb_body >= 0 && next.perturb_body < nbody_ ? next.perturb_body : -1;
    if (first_ || next.pace != command_.pace) loop_.set_pace(next.pace);
    if (first_) publish_start(next);
    resync_ = resync_ || next.resync_theory;
    // A moved target moves the theory's error the other way: its tool stays where it was.
    if (!first_) theory_.reset(theory_.error() - (next.target.X_WT0.p - command_.target.X_WT0.p), theory_.rate());
    command_ = next;
    first_ = false;
  }

  void set_gains(const LiveCommand& next) {
    try {
      controller_.set_gains(next.gains);
    } catch (const std::invalid_argument&) {
      ++refused_;
    }
    const ImpedanceGains& g = controller_.gains();
    theory_.set_gains(g.Md, g.Bd, g.Kd, loop_.dt());
  }

  void set_observer(const LiveCommand& next) {
    if (next.observer_gain <= 0.0) return controller_.disable_disturbance_observer();
    const bool changed = next.observer_gain != command_.observer_gain || next.observer_delay != command_.observer_delay;
    if (first_ || !controller_.has_disturbance_observer() || changed)
      controller_.set_disturbance_observer(next.observer_gain, loop_.dt(), next.observer_delay);
  }

  // The perturbation's wrench on its body (on: the command's; off: zero).
  void perturb(bool on) {
    if (body_ < 0) return;
    for (int k = 0; k < 6; ++k) plant_.xfrc_applied[6 * body_ + k] = on ? command_.perturb_wrench[k] : 0.0;
  }

  // The plant as the run starts, before its first tick.
  void publish_start(const LiveCommand& next) {
    const RolloutSnapshot start = loop_.snapshot();
    const std::lock_guard<std::mutex> lock(channel_.state_mutex_);
    LiveState& s = channel_.state_;
    s.t = start.t, s.q = start.q, s.qd = start.qd, s.X_WT.p = start.p_WT, s.X_WT.R = start.R_WT;
    s.X_WT0 = next.target.X_WT0, s.gains = controller_.gains(), s.redundancy = controller_.redundancy();
  }

  // At the gate: wait for the next command (the pace's clock restarts on leaving it).
  bool at_gate() {
    if (loop_.time() < command_.until - 0.5 * loop_.dt()) {
      if (waiting_) loop_.set_pace(command_.pace), waiting_ = false;
      return false;
    }
    if (!waiting_ || gate_serial_ != command_.serial) {  // says so once per command
      const std::lock_guard<std::mutex> lock(channel_.state_mutex_);
      channel_.state_.waiting = waiting_ = true;
      channel_.state_.serial = gate_serial_ = command_.serial;
    }
    std::this_thread::sleep_for(kGateSleep);
    return true;
  }

  // One tick with the perturbation applied over it, the theory one period on, the record.
  void tick() {
    perturb(true);
    const TickResult& result = loop_.tick(control_, command_.target);
    const ImpedanceStep& step = controller_.last();
    const RolloutSnapshot read = loop_.snapshot();  // the true state the tick read
    ++ticks_;
    // The theory at the reading (restarted from the measured error when asked), then one period on.
    if (resync_) theory_.reset(step.error_WT.head<3>(), step.V_WT.head<3>() - command_.target.V_WT0.head<3>());
    resync_ = false;
    const Vector3d p_theory = command_.target.X_WT0.p + theory_.error();
    theory_.step(step.F_ext_WT.head<3>());
    const VectorXq& sent = result.brake ? zeros_ : result.tau;
    record(read, step, sent, p_theory);
    publish(read, step, sent, p_theory);
  }

  void record(const RolloutSnapshot& read, const ImpedanceStep& step, const VectorXq& sent, const Vector3d& p_theory) {
    LiveRecord* r = channel_.ring_.claim();
    if (!r) return;
    const int n = plant_.nv;
    const Vector3d& p_WT0 = command_.target.X_WT0.p;
    const SafetySupervisor& supervisor = control_.supervisor();
    r->t = read.t, r->serial = command_.serial;
    copy(r->p_WT, read.p_WT.data(), 3), copy(r->p_WT0, p_WT0.data(), 3), copy(r->p_theory, p_theory.data(), 3);
    copy(r->v_WT, step.V_WT.data(), 3), copy(r->F_ext_WT, step.F_ext_WT.data(), 6);
    const ImpedanceGains& g = controller_.gains();
    for (int k = 0; k < 3; ++k) r->Md[k] = g.Md(k, k), r->Bd[k] = g.Bd(k, k), r->Kd[k] = g.Kd(k, k);
    copy(r->q, read.q.data(), n), copy(r->qd, read.qd.data(), n), copy(r->tau, sent.data(), n);
    r->redundancy = static_cast<std::int32_t>(controller_.redundancy());
    r->observer = controller_.has_disturbance_observer();
    r->saturated = step.saturated;
    r->state = static_cast<std::int32_t>(supervisor.state());
    r->active = supervisor.active(), r->latched = supervisor.latched();
    channel_.ring_.commit();
  }

  // The state for other threads.
  void publish(const RolloutSnapshot& read, const ImpedanceStep& step, const VectorXq& sent, const Vector3d& p_theory) {
    const SafetySupervisor& supervisor = control_.supervisor();
    const std::lock_guard<std::mutex> lock(channel_.state_mutex_);
    LiveState& s = channel_.state_;
    s.t = read.t, s.ticks = ticks_, s.waiting = false, s.serial = command_.serial, s.gains_refused = refused_;
    s.q = read.q, s.qd = read.qd, s.tau = sent;
    s.state = static_cast<std::int32_t>(supervisor.state());
    s.active = supervisor.active(), s.latched = supervisor.latched();
    s.X_WT.p = read.p_WT, s.X_WT.R = read.R_WT, s.X_WT0 = command_.target.X_WT0;
    s.F_ext_WT = step.F_ext_WT, s.error_WT = step.error_WT, s.p_theory = p_theory;
    s.gains = controller_.gains(), s.redundancy = controller_.redundancy();
    s.observer = controller_.has_disturbance_observer(), s.saturated = step.saturated;
  }

  MujocoRollout& loop_;
  ControlTick& control_;
  ImpedanceController& controller_;
  LiveChannel& channel_;
  const MujocoPlant& plant_;
  int nbody_;
  VectorXq zeros_;    // the torque of a braked tick
  LiveCommand command_;  // in force
  TargetImpedance theory_;
  std::uint64_t refused_ = 0, gate_serial_ = 0;  // gate_serial_: the command the state last waited under
  long ticks_ = 0;
  int body_ = -1;
  bool first_ = true, resync_ = true, waiting_ = false;
};

long run_live(MujocoRollout& loop, ControlTick& control, LiveChannel& channel, int nbody) {
  if (!control.impedance()) throw std::invalid_argument("run_live: the tick needs an impedance controller");
  const MujocoRollout::Running running(loop, "live");
  loop.set_noise_wrap(true);
  return LiveLoop(loop, control, channel, nbody).run();
}

}  // namespace telesar::sim
