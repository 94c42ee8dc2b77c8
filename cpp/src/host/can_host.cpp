#include "telesar/host/can_host.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <future>
#include <limits>
#include <stdexcept>

#include "telesar/kinematics.hpp"
#include "telesar/protocol/cia402.hpp"
#include "telesar/protocol/damiao.hpp"
#include "telesar/rnea.hpp"

namespace telesar::host {

namespace {

// CANopen ids (CiA 301) and the PDOs of telesar.hw.cia402.
constexpr std::uint32_t kSync = 0x080, kEmcy = 0x080, kTpdo1 = 0x180, kRpdo1 = 0x200, kTpdo2 = 0x280;
constexpr std::uint32_t kSdoRx = 0x600, kHeartbeat = 0x700;
constexpr int kNmtOperational = 0x05;
// What an id is on a port (lookup table entries: kind << 8 | index).
enum Kind : std::int32_t { kNone = 0, kTpdo1Of, kTpdo2Of, kEmcyOf, kHeartbeatOf, kFtForce, kFtTorque, kDamiaoOf };
constexpr int kDamiaoEnabled = damiao::kEnabled, kDamiaoFaultMin = damiao::kFaultMin;

damiao::MotorLimits motor_limits(const DriveConfig& d) { return {d.p_max, d.v_max, d.t_max}; }
cia402::Units units(const DriveConfig& d) { return {d.rad_per_count, d.rad_s_per_unit, d.nm_per_mille, d.zero_offset}; }

std::int64_t now_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

std::uint16_t u16(const std::uint8_t* d) { return static_cast<std::uint16_t>(d[0] | d[1] << 8); }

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
  damiao_port_.assign(ports_.size(), 0);
  for (int i = 0; i < dof_; ++i) {
    const DriveConfig& d = config_.drives[i];
    auto& table = lookup_[static_cast<size_t>(d.port)];
    if (d.protocol == Protocol::kDamiao) {
      table[d.master_id] = kDamiaoOf << 8 | i;
      damiao_port_[static_cast<size_t>(d.port)] = 1;
      damiao_ = true;
      continue;
    }
    table[kTpdo1 + d.node_id] = kTpdo1Of << 8 | i;
    table[kTpdo2 + d.node_id] = kTpdo2Of << 8 | i;
    table[kEmcy + d.node_id] = kEmcyOf << 8 | i;
    table[kHeartbeat + d.node_id] = kHeartbeatOf << 8 | i;
  }
  if (config_.ft.port >= 0) {
    lookup_[static_cast<size_t>(config_.ft.port)][config_.ft.force_id] = kFtForce << 8;
    lookup_[static_cast<size_t>(config_.ft.port)][config_.ft.torque_id] = kFtTorque << 8;
  }
  q_ = qd_ = tau_measured_ = tau_sent_ = out_ = q_hold_ = VectorXq::Zero(dof_);
  nmt_.fill(kNmtOperational);  // CanArm.enable() left every drive operational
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
}

void CanHost::enable_teleop(std::unique_ptr<HostTeleop> teleop) {
  if (running()) throw std::runtime_error("CanHost.enable_teleop: the loop thread is running; stop() it first");
  if (!impedance_) throw std::invalid_argument("CanHost.enable_teleop: teleoperation needs impedance control");
  teleop_ = std::move(teleop);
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
  // Commands posted since the last tick.
  if (mailbox_.take()) {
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
  drain();
  std::int64_t io_ns = now_ns() - t0;  // the mailbox's few ns included
  // Ages: drive feedback (both TPDOs of every drive), F/T frames, heartbeats.
  feedback_age_ = 0;
  for (int i = 0; i < dof_; ++i) {
    age_[i] = fresh1_[i] && fresh2_[i] ? 0 : age_[i] + 1;
    feedback_age_ = std::max(feedback_age_, age_[i]);
  }
  ft_age_ = ft_fresh_[0] && ft_fresh_[1] ? 0 : ft_age_ + 1;
  sensor_age_ = config_.ft.port >= 0 ? ft_age_ : -1;
  if (lateness > supervisor_.limits().overrun_time) ++overruns_;
  // Teleoperation: the master's stream sets the target.
  std::uint32_t teleop_faults = 0;
  if (teleop_) {
    teleop_faults = teleop_->step(t, static_cast<double>(teleop_ticks_++) * config_.dt, q_, target_, has_target_);
    io_ns += teleop_->poll_ns();
  }
  const std::uint32_t external = bus_faults() | loop_faults | teleop_faults | (stop_requested_ ? kStopRequested : 0u);
  control(external);
  const VectorXq& tau = tick_->last().tau;
  // Bilateral: this tick's pose, twist and measured wrench back to the master (the controller's
  // kinematics of this tick; a non-finite reading leaves F_ext_WT_ NaN: not sent).
  if (teleop_ && teleop_->bilateral()) {
    const std::int64_t r0 = now_ns();
    teleop_->reply(t, controller_->X_WT(), controller_->last().V_WT, F_ext_WT_);
    io_ns += now_ns() - r0;
  }
  // Disabled: out of "operation enabled" (brakes), never zero torque into an enabled drive.
  if (monitor_) {
    hold_brakeless(true);  // a Damiao motor found enabled is held, never given zero torque
    send_cycle(kDisableOperation, out_);
    tau_sent_ = out_;
  } else if (supervisor_.state() == SafetyState::kDisabled) {
    if (!braked_) by_sdo_.fill(false);
    enabled_ = false, braked_ = true;
    for (int i = 0; i < dof_; ++i) {
      // A drive not operational ignores PDOs: the controlword by SDO (expedited write of 0x6040), once.
      if (config_.drives[i].protocol == Protocol::kCia402 && nmt_[i] != kNmtOperational && !by_sdo_[i]) {
        by_sdo_[i] = true;
        const std::uint8_t sdo[8] = {0x2B, 0x40, 0x60, 0x00, kDisableOperation & 0xFF, 0, 0, 0};
        send(config_.drives[i].port, kSdoRx + config_.drives[i].node_id, sdo, 8);
      }
    }
    hold_brakeless(false);  // out_: 0 for the braked drives, the hold for the brakeless ones
    send_cycle(kDisableOperation, out_);
    tau_sent_ = out_;
  } else {
    send_cycle(kEnableOperation, tau);
    tau_sent_ = tau;
  }
  io_ns += flush_ns_;
  // The record.
  const double work = static_cast<double>(now_ns() - t0) * 1e-9;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (Record* r = ring_.claim()) {
    r->tick = ticks_;
    r->t = t;
    r->lateness = lateness;
    r->work = work;
    r->io = static_cast<double>(io_ns) * 1e-9;
    for (int i = 0; i < dof_; ++i) {
      r->q[i] = q_[i], r->qd[i] = qd_[i], r->tau_command[i] = tau_sent_[i], r->tau_measured[i] = tau_measured_[i];
      r->statusword[i] = status_[i], r->emergency_code[i] = emcy_code_[i];
      r->nmt[i] = nmt_[i], r->emergency[i] = emcy_[i];
    }
    for (int k = 0; k < 6; ++k) r->wrench_S[k] = wrench_S_[k], r->F_ext_WT[k] = F_ext_WT_[k];
    for (int k = 0; k < 3; ++k) r->p_WT0[k] = impedance_ ? target_.X_WT0.p[k] : 0.0;
    r->yaw_target = impedance_ ? target_.q_joint0 : nan;
    r->swivel_estimate = teleop_ ? teleop_->teleop().last().estimate.psi : nan;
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
  ++ticks_;
  publish_stats(work, lateness);
}

void CanHost::drain() {
  rx_this_tick_ = 0;
  for (int i = 0; i < dof_; ++i) ++since_heartbeat_[i];
  const int cap = static_cast<int>(rx_buf_.size());
  for (int p = 0; p < static_cast<int>(ports_.size()); ++p) {
    int n;
    do {
      n = ports_[p].read_all(rx_buf_.data(), cap);
      for (int k = 0; k < n; ++k) handle(p, rx_buf_[k]);
      rx_this_tick_ += n;
    } while (n == cap);
  }
}

void CanHost::handle(int port, const Frame& f) {
  if (f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) {
    ++unexpected_;
    return;
  }
  const std::uint32_t id = f.can_id & CAN_SFF_MASK;
  const std::int32_t entry = lookup_[static_cast<size_t>(port)][id];
  const int kind = entry >> 8, i = entry & 0xFF;
  const std::uint8_t* d = f.data;
  switch (kind) {
    case kFtForce:
    case kFtTorque: {
      if (f.len != cia402::kFtSize) break;
      const FtConfig& ft = config_.ft;
      const bool force = kind == kFtForce;
      wrench_S_.segment<3>(force ? 0 : 3) = cia402::decode_ft(d, force ? ft.force_scale : ft.torque_scale, ft.big_endian);
      ft_fresh_[force ? 0 : 1] = true;
      return;
    }
    case kTpdo1Of:
      if (f.len != cia402::kTpdo1Size) break;
      cia402::decode_tpdo1(d, config_.drives[i].nm_per_mille, status_[i], tau_measured_[i]);
      fresh1_[i] = true;
      return;
    case kTpdo2Of:
      if (f.len != cia402::kTpdo2Size) break;
      cia402::decode_tpdo2(d, units(config_.drives[i]), q_[i], qd_[i]);
      fresh2_[i] = true;
      return;
    case kEmcyOf:
      if (f.len != 8) break;
      // CiA 301: error code 0x00xx is "error reset / no error" (as canopen's consumer).
      emcy_code_[i] = u16(d);
      emcy_[i] = (emcy_code_[i] & 0xFF00) != 0;
      return;
    case kDamiaoOf: {
      const DriveConfig& m = config_.drives[i];
      if (f.len != damiao::kFrameSize || (d[0] & 0x0F) != static_cast<int>(m.can_id & 0x0F)) break;
      const damiao::Feedback fb = damiao::decode_feedback(d, motor_limits(m));
      status_[i] = static_cast<std::uint16_t>(fb.state);  // the motor's state code
      q_[i] = m.direction * fb.p + m.zero_offset;
      qd_[i] = m.direction * fb.v;
      tau_measured_[i] = m.direction * fb.tau;
      fresh1_[i] = fresh2_[i] = true;
      return;
    }
    case kHeartbeatOf:
      if (f.len != 1) break;
      nmt_[i] = d[0] & 0x7F;
      since_heartbeat_[i] = 0;
      return;
    default: {
      // Unknown nodes' EMCY and heartbeats of a wrong length are malformed, as in CanArm.
      const bool emcy_range = (id & 0x780) == kEmcy && id != kSync;
      if ((emcy_range && f.len != 8) || ((id & 0x780) == kHeartbeat && f.len != 1)) break;
      ++unexpected_;
      return;
    }
  }
  ++malformed_;
}

// Faults the bus reports now (CanArm.faults()).
std::uint32_t CanHost::bus_faults() const {
  std::uint32_t bits = 0;
  const bool answered = cycle_ > enabled_at_ + 1;
  for (int i = 0; i < dof_; ++i) {
    if (config_.drives[i].protocol == Protocol::kDamiao) {
      // A fault code, or not enabled once enabled and answered (no heartbeat, NMT or EMCY).
      const int state = status_[i];
      if (state >= kDamiaoFaultMin || (enabled_ && answered && state != kDamiaoEnabled)) bits |= kDriveFault;
      continue;
    }
    if (since_heartbeat_[i] > config_.heartbeat_lost_ticks) bits |= kHeartbeatLost;
    if (nmt_[i] != kNmtOperational) bits |= kNodeState;
    if (emcy_[i]) bits |= kEmergency;
    // Fault bit (FAULT, FAULT REACTION ACTIVE), or not "operation enabled" (mask 0x6F).
    const std::uint16_t sw = status_[i];
    if ((sw & 0x0008) || (enabled_ && answered && (sw & 0x6F) != 0x27)) bits |= kDriveFault;
  }
  for (const CanPort& p : ports_)
    if (p.bus_off()) bits |= kDriveFault;
  return bits;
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

// Every RPDO1, the host heartbeat when due, SYNC on every port (CanArm._cycle).
void CanHost::send_cycle(std::uint16_t controlword, const VectorXq& tau) {
  for (int i = 0; i < dof_; ++i) {
    const DriveConfig& d = config_.drives[i];
    if (d.protocol == Protocol::kDamiao) {
      std::uint8_t mit[damiao::kFrameSize];
      damiao::encode_torque(d.direction * tau[i], motor_limits(d), mit);
      Frame frame = make_frame(d.can_id, mit, damiao::kFrameSize);
      if (config_.ports[static_cast<size_t>(d.port)].fd_frames) frame.flags = CANFD_FDF | CANFD_BRS;
      ports_[static_cast<size_t>(d.port)].queue(frame);
      continue;
    }
    std::uint8_t rpdo[cia402::kRpdo1Size];
    cia402::encode_rpdo1(controlword, tau[i], d.nm_per_mille, rpdo);
    send(d.port, kRpdo1 + d.node_id, rpdo, cia402::kRpdo1Size);
  }
  if (cycle_ % config_.heartbeat_every == 0) {
    const std::uint8_t operational = kNmtOperational;
    for (int p = 0; p < static_cast<int>(ports_.size()); ++p)
      if (!damiao_port_[static_cast<size_t>(p)]) send(p, kHeartbeat + config_.host_node_id, &operational, 1);
  }
  fresh1_.fill(false);
  fresh2_.fill(false);
  ft_fresh_[0] = ft_fresh_[1] = false;
  for (int p = 0; p < static_cast<int>(ports_.size()); ++p)
    if (!damiao_port_[static_cast<size_t>(p)]) send(p, kSync, nullptr, 0);
  // Each port's frames in order, one system call per port.
  const std::int64_t t_flush = now_ns();
  for (CanPort& port : ports_) port.flush();
  flush_ns_ = now_ns() - t_flush;
  ++cycle_;
}

// The disabled arm's torques out_: 0 for drives with brakes; the brakeless (Damiao) joints
// (only_enabled: those reporting "enabled") held where the hold began: gravity, a spring of
// tau_max per hold_deflection, stop damping.
void CanHost::hold_brakeless(bool only_enabled) {
  out_.setZero();
  if (!damiao_) return;
  if (!holding_) q_hold_ = q_, holding_ = true;
  gravity_torques(model_, data_, q_);
  const VectorXq& damping = supervisor_.limits().stop_damping;
  for (int i = 0; i < dof_; ++i) {
    if (config_.drives[i].protocol != Protocol::kDamiao) continue;
    if (only_enabled && status_[i] != kDamiaoEnabled) continue;
    const double limit = model_.link(i).tau_max;
    const double tau = data_.tau[i] + limit / config_.hold_deflection * (q_hold_[i] - q_[i]) - damping[i] * qd_[i];
    out_[i] = std::isfinite(tau) ? std::min(std::max(tau, -limit), limit) : 0.0;
  }
}

void CanHost::send(int port, std::uint32_t id, const std::uint8_t* data, int len) {
  ports_[static_cast<size_t>(port)].queue(make_frame(id, data, len));  // sent by send_cycle's flush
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

// --- Thread mode ------------------------------------------------------------

void CanHost::start(double rate_hz, int priority, int cpu, bool lock_memory) {
  if (running()) throw std::runtime_error("CanHost.start: already running; stop() first");
  if (!std::isfinite(rate_hz) || rate_hz <= 0 || rate_hz > 100000)
    throw std::invalid_argument("rate_hz must be in (0, 100000] Hz, got " + std::to_string(rate_hz));
  if (priority < 0 || priority > 99) throw std::invalid_argument("priority must be 0 (none) or 1..99 (SCHED_FIFO)");
  if (cpu < -1) throw std::invalid_argument("cpu must be -1 (any) or a CPU index");
  if (thread_.joinable()) thread_.join();
  realtime_ = RealtimeReport{};
  realtime_.priority = priority, realtime_.cpu = cpu, realtime_.lock_memory = lock_memory;
  if (lock_memory) {
    if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0) realtime_.lock_granted = true;
    else realtime_.lock_error = std::strerror(errno);
  }
  if (epoch_ns_ < 0) epoch_ns_ = now_ns();
  const auto period_ns = static_cast<std::int64_t>(std::llround(1e9 / rate_hz));
  stop_flag_.store(false);
  running_.store(true, std::memory_order_release);
  std::promise<void> ready;
  std::future<void> applied = ready.get_future();
  thread_ = std::thread([this, period_ns, ready = std::move(ready)]() mutable {
    // Scheduling of this thread, each only when asked; the outcome reported.
    if (realtime_.priority > 0) {
      sched_param sp{};
      sp.sched_priority = realtime_.priority;
      const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
      realtime_.priority_granted = e == 0;
      if (e) realtime_.priority_error = std::strerror(e);
    }
    if (realtime_.cpu >= 0) {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(realtime_.cpu, &set);
      const int e = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
      realtime_.cpu_granted = e == 0;
      if (e) realtime_.cpu_error = std::strerror(e);
    }
    ready.set_value();
    run(period_ns);
  });
  applied.wait();
}

void CanHost::stop() {
  stop_flag_.store(true);
  if (thread_.joinable()) thread_.join();
  running_.store(false, std::memory_order_release);
}

void CanHost::run(std::int64_t period_ns) {
  std::int64_t next = now_ns();
  while (!stop_flag_.load(std::memory_order_relaxed)) {
    next += period_ns;
    timespec ts{static_cast<time_t>(next / 1000000000LL), static_cast<long>(next % 1000000000LL)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
    const std::int64_t wake = now_ns();
    const double lateness = static_cast<double>(wake - next) * 1e-9;
    const std::uint32_t overrun = lateness > supervisor_.limits().overrun_time ? kOverrun : 0u;
    step(static_cast<double>(wake - epoch_ns_) * 1e-9, lateness, overrun);
    // Missed deadlines are not made up in a burst: the next one is a period from now.
    if (wake - next > period_ns) next = wake;
  }
}

}  // namespace telesar::host
