// The C++ CAN host: its set-up and its tick (the frames' decoding and encoding in
// can_host_frames.cpp, the thread in can_host_thread.cpp).
#include "telesar/host/can_host.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "can_host_detail.hpp"
#include "telesar/kinematics.hpp"

namespace telesar::host {

using namespace detail;

namespace {

const HostConfig& checked(const HostConfig& c, const ArmModel& model) {
  validate_host_config(c, model.dof());
  return c;
}

void atomic_max(std::atomic<double>& a, double v) {
  double old = a.load(std::memory_order_relaxed);
  while (v > old && !a.compare_exchange_weak(old, v, std::memory_order_relaxed)) {
  }
}

}  // namespace

CanHost::CanHost(const HostConfig& config, const ArmModel& model, const SafetyLimits& limits)
    : config_(checked(config, model)),
      dof_(model.dof()),
      model_(model),
      data_(model_),
      supervisor_(model_, limits, config.dt),
      ring_(config.ring_capacity) {
  for (const PortConfig& p : config_.ports) ports_.emplace_back(p.fd, p.fd_frames);
  lookup_.assign(ports_.size(), {});
  for (auto& table : lookup_) table.fill(kNone);
  unsynced_port_.assign(ports_.size(), 0);
  // Each joint's drive, and the ids it answers on routed to it.
  for (int i = 0; i < dof_; ++i) {
    const DriveConfig& d = config_.drives[i];
    drives_.push_back(make_drive(d));
    const DriveProtocol& drive = *drives_.back();
    DriveRoute routes[DriveProtocol::kMaxRoutes];
    const int n = drive.routes(routes);
    for (int k = 0; k < n; ++k) lookup_[static_cast<size_t>(d.port)][routes[k].id] = (kDriveOf + routes[k].what) << 8 | i;
    if (!drive.synced()) unsynced_port_[static_cast<size_t>(d.port)] = 1;
    brakeless_ = brakeless_ || !drive.brakes();
  }
  if (config_.ft.port >= 0) {
    lookup_[static_cast<size_t>(config_.ft.port)][config_.ft.force_id] = kFtForce << 8;
    lookup_[static_cast<size_t>(config_.ft.port)][config_.ft.torque_id] = kFtTorque << 8;
  }
  q_ = qd_ = tau_measured_ = tau_sent_ = out_ = q_hold_ = VectorXq::Zero(dof_);  // (fb_: every drive
  // operational, as CanArm.enable() left it)
  cycle_ = enabled_at_ = config_.first_cycle;
  sensor_age_ = config_.ft.port >= 0 ? 0 : -1;
}

CanHost::CanHost(const HostConfig& config, const ArmModel& model, const WristSensor& sensor, double damping,
                 const SafetyLimits& limits)
    : CanHost(config, model, limits) {
  gravity_ = std::make_unique<GravityCompensation>(model_, damping);
  gravity_->set_wrist_sensor(sensor);
  tick_ = std::make_unique<ControlTick>(*gravity_, supervisor_);
}

CanHost::CanHost(const HostConfig& config, const ImpedanceController& controller, const SafetyLimits& limits)
    : CanHost(config, controller.model(), limits) {
  if (!controller.has_wrist_sensor())
    throw std::invalid_argument("the impedance controller has no wrist sensor: call set_wrist_sensor first");
  controller_ = std::make_unique<ImpedanceController>(controller);
  tick_ = std::make_unique<ControlTick>(*controller_, supervisor_);
  impedance_ = true;
  staged_.gains = controller.gains();
}

CanHost::~CanHost() { stop(); }

void CanHost::set_reference(const VectorXq& tau) {
  if (running()) throw std::runtime_error("CanHost.set_reference: the loop thread is running; stop() it first");
  if (tau.size() != dof_) throw std::invalid_argument("set_reference: tau must have dof entries");
  supervisor_.set_reference(tau);
}

void CanHost::seed(const VectorXq& q, const VectorXq& qd) {
  if (running()) throw std::runtime_error("CanHost.seed: the loop thread is running; stop() it first");
  if (q.size() != dof_ || qd.size() != dof_ || !q.allFinite() || !qd.allFinite())
    throw std::invalid_argument("seed: q and qd must be finite with dof entries");
  q_ = q;
  qd_ = qd;
  for (int i = 0; i < dof_; ++i) fb_[i].q = q[i], fb_[i].qd = qd[i];
}

void CanHost::enable_teleop(std::unique_ptr<HostTeleop> teleop) {
  if (running()) throw std::runtime_error("CanHost.enable_teleop: the loop thread is running; stop() it first");
  if (!impedance_) throw std::invalid_argument("CanHost.enable_teleop: teleoperation needs impedance control");
  teleop_ = std::move(teleop);
  teleop_->attach(model_, *controller_);
  teleop_ticks_ = 0;
}

void CanHost::monitor_only() {
  if (running()) throw std::runtime_error("CanHost.monitor_only: the loop thread is running; stop() it first");
  monitor_ = true;
  enabled_ = false, braked_ = true;  // "switched on" is then the expected state, not a fault
}

void CanHost::post() {
  mailbox_.back() = staged_;
  mailbox_.publish();
}

// --- The tick ---------------------------------------------------------------

void CanHost::tick() {
  if (running()) throw std::runtime_error("CanHost.tick: the loop thread is running; stop() it first");
  step(static_cast<double>(ticks_) * config_.dt, 0.0, 0u);
}

void CanHost::step(double t, double lateness, std::uint32_t loop_faults) {
  const std::int64_t t0 = now_ns();
  take_commands();
  drain();
  std::int64_t io_ns = now_ns() - t0;  // the mailbox's few ns included
  update_ages();
  if (lateness > supervisor_.limits().overrun_time) ++overruns_;
  // Teleoperation: the master's stream sets the target.
  std::uint32_t teleop_faults = 0;
  if (teleop_) {
    teleop_faults = teleop_->step(t, static_cast<double>(teleop_ticks_++) * config_.dt, q_, qd_, target_, has_target_);
    io_ns += teleop_->poll_ns();
  }
  const std::uint32_t external = bus_faults() | loop_faults | teleop_faults | (stop_requested_ ? kStopRequested : 0u);
  control(external);
  // Bilateral: this tick's pose, twist and measured wrench back to the master (the controller's
  // kinematics of this tick; a non-finite reading leaves F_ext_WT_ NaN: not sent).
  if (teleop_ && teleop_->bilateral()) {
    const std::int64_t r0 = now_ns();
    teleop_->reply(t, controller_->X_WT(), controller_->last().V_WT, F_ext_WT_);
    io_ns += now_ns() - r0;
  }
  actuate();
  io_ns += flush_ns_;
  const double work = static_cast<double>(now_ns() - t0) * 1e-9;
  record(t, lateness, work, static_cast<double>(io_ns) * 1e-9);
  ++ticks_;
  publish_stats(work, lateness);
}

// Commands posted since the last tick: the target, a stop, new gains.
void CanHost::take_commands() {
  if (!mailbox_.take()) return;
  const HostCommand& c = mailbox_.front();
  if (c.has_target) target_ = c.target, has_target_ = true;
  if (c.stop) stop_requested_ = true;
  if (controller_ && c.gains_version != gains_version_) {
    gains_version_ = c.gains_version;
    try {
      controller_->set_gains(c.gains);  // validated before posting: never expected to throw
    } catch (const std::exception&) {
      ++gains_refused_;
    }
  }
}

// Ages: drive feedback (both TPDOs of every drive), F/T frames.
void CanHost::update_ages() {
  feedback_age_ = 0;
  for (int i = 0; i < dof_; ++i) {
    age_[i] = fb_[i].fresh_torque && fb_[i].fresh_position ? 0 : age_[i] + 1;
    feedback_age_ = std::max(feedback_age_, age_[i]);
  }
  ft_age_ = ft_fresh_[0] && ft_fresh_[1] ? 0 : ft_age_ + 1;
  sensor_age_ = config_.ft.port >= 0 ? ft_age_ : -1;
}

// The tick's frames: the supervisor's torque into enabled drives, or, once it is disabled (or
// when monitoring), the drives out of "operation enabled" (brakes) and the brakeless motors
// held: zero torque never goes into an enabled drive.
void CanHost::actuate() {
  if (monitor_) {
    hold_brakeless(true);  // a Damiao motor found enabled is held, never given zero torque
    send_cycle(kDisableOperation, out_);
    tau_sent_ = out_;
  } else if (tick_->last().brake) {
    if (!braked_) by_sdo_.fill(false);
    enabled_ = false, braked_ = true;
    disable_by_sdo();
    hold_brakeless(false);  // out_: 0 for the braked drives, the hold for the brakeless ones
    send_cycle(kDisableOperation, out_);
    tau_sent_ = out_;
  } else {
    send_cycle(kEnableOperation, tick_->last().tau);
    tau_sent_ = tick_->last().tau;
  }
}

// A drive that ignores the cycle's commands (CiA 402 not NMT-operational) disabled by its own
// frame (the controlword by SDO), once.
void CanHost::disable_by_sdo() {
  Frame frame;
  for (int i = 0; i < dof_; ++i) {
    if (by_sdo_[i] || !drives_[i]->disable_frame(fb_[i], frame)) continue;
    by_sdo_[i] = true;
    ports_[static_cast<size_t>(config_.drives[i].port)].queue(frame);
  }
}

// The link's channels of the tick's record (NaN and 0 without teleop).
void CanHost::record_link(Record& r) const {
  const HostTeleop::Channels c = teleop_ ? teleop_->channels() : HostTeleop::Channels{};
  for (int k = 0; k < 3; ++k) r.p_master[k] = c.p_master[k], r.F_master[k] = c.F_master[k];
  for (int k = 0; k < 2; ++k) r.E_in[k] = c.E_in[k], r.E_in_master[k] = c.E_in_master[k];
  r.link_accepted = c.accepted, r.link_rejected = c.rejected;
}

// The tick's record into the ring (dropped, counted, when the reader lags).
void CanHost::record(double t, double lateness, double work, double io) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (Record* r = ring_.claim()) {
    r->tick = ticks_;
    r->t = t;
    r->lateness = lateness;
    r->work = work;
    r->io = io;
    for (int i = 0; i < dof_; ++i) {
      r->q[i] = q_[i], r->qd[i] = qd_[i], r->tau_command[i] = tau_sent_[i], r->tau_measured[i] = tau_measured_[i];
      r->statusword[i] = fb_[i].status, r->emergency_code[i] = fb_[i].emergency_code;
      r->nmt[i] = fb_[i].nmt, r->emergency[i] = fb_[i].emergency;
    }
    for (int k = 0; k < 6; ++k) r->wrench_S[k] = wrench_S_[k], r->F_ext_WT[k] = F_ext_WT_[k];
    for (int k = 0; k < 3; ++k) r->p_WT0[k] = impedance_ ? target_.X_WT0.p[k] : 0.0;
    r->yaw_target = impedance_ ? target_.q_joint0 : nan;
    r->swivel_estimate = teleop_ ? teleop_->teleop().last().estimate.psi : nan;
    record_link(*r);
    r->state = static_cast<std::int32_t>(supervisor_.state());
    r->active = supervisor_.active();
    r->latched = supervisor_.latched();
    r->feedback_age = feedback_age_;
    r->sensor_age = sensor_age_;
    r->rx_frames = rx_this_tick_;
    std::int64_t malformed = malformed_;
    for (const CanPort& p : ports_) malformed += p.stats().malformed;
    r->malformed = malformed;
    ring_.commit();
  }
}

// The ControlTick (controller and supervisor) on this tick's reading; F_ext_WT_ the wrench it
// checked (NaN if the reading is not finite). With nothing posted yet, the tool is held where it is.
void CanHost::control(std::uint32_t external) {
  if (!has_target_ && q_.allFinite()) {
    forward_kinematics(model_, data_, q_);
    target_.X_WT0 = data_.X_WT;
    has_target_ = true;
  }
  F_ext_WT_ = tick_->step(q_, qd_, wrench_S_, target_, external, feedback_age_, sensor_age_).F_ext_WT;
}

void CanHost::publish_stats(double work, double lateness) {
  PortStats sum;
  bool bus_off = false;
  for (const CanPort& p : ports_) {
    const PortStats& s = p.stats();
    sum.rx += s.rx, sum.tx += s.tx, sum.tx_failed += s.tx_failed, sum.read_errors += s.read_errors;
    sum.error_frames += s.error_frames, sum.malformed += s.malformed;
    bus_off = bus_off || p.bus_off();
  }
  const auto r = std::memory_order_relaxed;
  shared_.ticks.store(ticks_, r);
  shared_.rx.store(sum.rx, r);
  shared_.tx.store(sum.tx, r);
  shared_.tx_failed.store(sum.tx_failed, r);
  shared_.read_errors.store(sum.read_errors, r);
  shared_.error_frames.store(sum.error_frames, r);
  shared_.malformed.store(sum.malformed + malformed_, r);
  shared_.unexpected.store(unexpected_, r);
  shared_.overruns.store(overruns_, r);
  shared_.gains_refused.store(gains_refused_, r);
  shared_.bus_off.store(bus_off, r);
  atomic_max(shared_.max_work, work);
  atomic_max(shared_.max_lateness, lateness);
}

HostStats CanHost::stats() const {
  const auto r = std::memory_order_relaxed;
  HostStats s;
  s.ticks = shared_.ticks.load(r);
  s.drops = ring_.drops();
  s.rx = shared_.rx.load(r);
  s.tx = shared_.tx.load(r);
  s.tx_failed = shared_.tx_failed.load(r);
  s.read_errors = shared_.read_errors.load(r);
  s.error_frames = shared_.error_frames.load(r);
  s.malformed = shared_.malformed.load(r);
  s.unexpected = shared_.unexpected.load(r);
  s.overruns = shared_.overruns.load(r);
  s.gains_refused = shared_.gains_refused.load(r);
  s.bus_off = shared_.bus_off.load(r);
  s.max_work = shared_.max_work.load(r);
  s.max_lateness = shared_.max_lateness.load(r);
  return s;
}

}  // namespace telesar::host
