// The real-time CAN host: one control tick of CiA 402 drives in cyclic
// synchronous torque, as telesar.hw.can_arm.CanArm + telesar.sim.ClosedLoop do
// in Python, with no allocation, lock or syscall but frame I/O and the sleep.
//
// One tick:
//   1. drain every port: TPDO1/2 -> q, qd, tau (SI), F/T frames -> wrench_S,
//      heartbeats (NMT state), EMCY (active until an error-reset code);
//   2. ages (feedback: ticks since both TPDOs of every drive were fresh; F/T),
//      faults: kHeartbeatLost, kNodeState, kEmergency, kDriveFault (statusword
//      fault bit, or not "operation enabled" once enabled and answered, or a
//      port in bus-off), kOverrun (thread mode), kStopRequested (mailbox);
//   3. the ControlTick: the controller (gravity compensation + joint damping,
//      or impedance) and the SafetySupervisor, as in every other loop;
//   4. every RPDO1: enable operation (0x000F) with the supervisor's torque, or
//      once it is disabled: disable operation (0x0007) with 0 (the drives
//      brake; zero torque never goes into an enabled drive); the host heartbeat
//      when due; SYNC on every port. Damiao motors (no brakes): the MIT command
//      with the supervisor's torque, once disabled the hold of HostConfig::
//      hold_deflection (they stay enabled); no SYNC or heartbeat on their ports.
// Lockstep: tick() from the caller's thread. Thread mode: start() ticks on
// absolute CLOCK_MONOTONIC deadlines in its own thread until stop().
// Python -> loop: a Mailbox of HostCommand; loop -> Python: a RecordRing.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "telesar/host/can_port.hpp"
#include "telesar/host/drive_protocol.hpp"
#include "telesar/host/host_config.hpp"
#include "telesar/host/host_teleop.hpp"
#include "telesar/host/mailbox.hpp"
#include "telesar/host/record_ring.hpp"
#include "telesar/control_tick.hpp"
#include "telesar/gravity_compensation.hpp"
#include "telesar/impedance.hpp"
#include "telesar/protocol/cia402.hpp"
#include "telesar/safety.hpp"
#include "telesar/wrist_sensor.hpp"

namespace telesar::host {

// CiA 402 controlwords the host sends (telesar/protocol/cia402.hpp).
inline constexpr std::uint16_t kEnableOperation = cia402::kEnableOperation;
inline constexpr std::uint16_t kDisableOperation = cia402::kDisableOperation;

// What Python posts; applied at the next tick boundary.
struct HostCommand {
  ImpedanceTarget target;        // impedance target (pose, twist, acceleration, PD joint)
  bool has_target = false;       // false: the tool pose measured at the first tick is held
  ImpedanceGains gains;          // applied when gains_version changes (validated before posting)
  std::uint64_t gains_version = 0;
  bool stop = false;             // kStopRequested from then on
};

// Counters since construction (a consistent-enough snapshot, readable while running).
struct HostStats {
  std::int64_t ticks = 0, drops = 0, rx = 0, tx = 0, tx_failed = 0, read_errors = 0;
  std::int64_t error_frames = 0, malformed = 0, unexpected = 0, overruns = 0, gains_refused = 0;
  bool bus_off = false;
  double max_work = 0.0;   // [s] longest tick work
  double max_lateness = 0.0;  // [s] latest wake-up (thread mode)
};

// What start() asked of the OS and what it granted.
struct RealtimeReport {
  int priority = 0;            // SCHED_FIFO priority asked (0: not asked)
  bool priority_granted = false;
  std::string priority_error;  // strerror of the refusal
  int cpu = -1;                // CPU asked (-1: not asked)
  bool cpu_granted = false;
  std::string cpu_error;
  bool lock_memory = false;    // mlockall asked
  bool lock_granted = false;
  std::string lock_error;
};

class CanHost {
 public:
  // Gravity compensation: G(q) - damping qd [N m s/rad], the wrench from the
  // wrist sensor (hand compensated). Throws std::invalid_argument for an
  // invalid configuration, limits or sensor. The model is copied.
  CanHost(const HostConfig& config, const ArmModel& model, const WristSensor& sensor, double damping,
          const SafetyLimits& limits);
  // Impedance control: a copy of controller (gains, redundancy, observer), which
  // must have a wrist sensor.
  CanHost(const HostConfig& config, const ImpedanceController& controller, const SafetyLimits& limits);
  ~CanHost();
  CanHost(const CanHost&) = delete;
  CanHost& operator=(const CanHost&) = delete;

  // One cycle now (lockstep). Throws std::runtime_error while the thread runs.
  void tick();

  // Ticks at rate_hz [Hz] in a thread until stop(). priority > 0: SCHED_FIFO;
  // cpu >= 0: affinity; lock_memory: mlockall. Each is attempted only when
  // asked and reported in realtime(). Throws std::runtime_error if running.
  void start(double rate_hz, int priority = 0, int cpu = -1, bool lock_memory = false);
  void stop();  // joins; no-op when not running
  bool running() const { return running_.load(std::memory_order_acquire); }

  // The torque [N m] the supervisor's rate limit starts from (e.g. the gravity
  // torque the brakes hold). Throws std::runtime_error while the thread runs.
  void set_reference(const VectorXq& tau);

  // The joint state [rad, rad/s] measured before the host took over (the CanArm's last
  // reading): the first tick uses it if that cycle's frames were already read.
  void seed(const VectorXq& q, const VectorXq& qd);

  // Mailbox (one writer): edit staged(), then post().
  HostCommand& staged() { return staged_; }
  void post();
  // The gravity/impedance kind and the controller for validation (caller's thread only).
  bool impedance() const { return impedance_; }

  // Teleoperation: each tick reads the master's stream and sets the impedance target
  // (HostTeleop) instead of the mailbox's. Impedance control only; not while running.
  void enable_teleop(std::unique_ptr<HostTeleop> teleop);

  // Monitoring only (telesar hw check): every cycle keeps the drives out of "operation
  // enabled" (controlword 0x0007, zero torque: switched on, brakes closed) while the host
  // reads and checks them as usual. Not while running; there is no way back.
  void monitor_only();
  bool monitoring() const { return monitor_; }
  const HostTeleop* teleop() const { return teleop_.get(); }  // safe only while not running

  RecordRing& ring() { return ring_; }
  HostStats stats() const;
  const RealtimeReport& realtime() const { return realtime_; }
  const HostConfig& config() const { return config_; }
  int dof() const { return dof_; }
  // Safe only while not running.
  const SafetySupervisor& supervisor() const { return supervisor_; }
  const ImpedanceController* controller() const { return controller_.get(); }
  const ControlTick& control_tick() const { return *tick_; }
  std::uint16_t statusword(int i) const { return fb_[static_cast<size_t>(i)].status; }
  int nmt_state(int i) const { return fb_[static_cast<size_t>(i)].nmt; }
  bool emergency(int i) const { return fb_[static_cast<size_t>(i)].emergency; }
  std::uint16_t emergency_code(int i) const { return fb_[static_cast<size_t>(i)].emergency_code; }
  bool braked() const { return braked_; }
  std::int64_t cycle() const { return cycle_; }

 private:
  CanHost(const HostConfig& config, const ArmModel& model, const SafetyLimits& limits);
  void run(std::int64_t period_ns);
  void schedule();
  void step(double t, double lateness, std::uint32_t loop_faults);
  void take_commands();
  void update_ages();
  void actuate();
  void disable_by_sdo();
  void record(double t, double lateness, double work, double io);
  void record_link(Record& r) const;
  void drain();
  void handle(int port, const Frame& f);
  bool unknown(std::uint32_t id, const Frame& f);
  bool decode_ft(bool force, const Frame& f);
  std::uint32_t bus_faults() const;
  void control(std::uint32_t external);
  void send_cycle(std::uint16_t controlword, const VectorXq& tau);
  void hold_brakeless(bool only_enabled);
  void send(int port, std::uint32_t id, const std::uint8_t* data, int len);
  void publish_stats(double work, double lateness);

  // Set-up (constants).
  HostConfig config_;
  int dof_;
  ArmModel model_;
  ArmData data_;
  bool impedance_ = false;
  std::unique_ptr<ImpedanceController> controller_;
  std::unique_ptr<GravityCompensation> gravity_;
  SafetySupervisor supervisor_;
  std::unique_ptr<ControlTick> tick_;  // over controller_ or gravity_, and supervisor_
  std::vector<CanPort> ports_;
  // Each joint's drive (its protocol) and, per port, what each 11-bit id is: kind << 8 |
  // index, or 0 (can_host_detail.hpp).
  std::vector<std::unique_ptr<DriveProtocol>> drives_;
  std::vector<std::array<std::int32_t, 2048>> lookup_;
  std::vector<char> unsynced_port_;  // per port: no SYNC or heartbeat (its drives are not synced)
  bool brakeless_ = false;           // some joint's drive has no brakes

  // Bus state (SI after decoding).
  VectorXq q_, qd_, tau_measured_, tau_sent_, out_, q_hold_;
  bool holding_ = false;  // brakeless joints held (q_hold_ latched)
  Vector6d wrench_S_ = Vector6d::Zero(), F_ext_WT_ = Vector6d::Zero();
  std::array<DriveFeedback, kMaxDof> fb_{};  // what each drive reported
  std::array<int, kMaxDof> age_{};
  std::array<bool, kMaxDof> by_sdo_{};
  bool ft_fresh_[2] = {false, false};
  int ft_age_ = 0, feedback_age_ = 0, sensor_age_ = -1, rx_this_tick_ = 0;
  std::int64_t flush_ns_ = 0;  // [ns] the last send_cycle's system calls
  std::int64_t cycle_ = 0, enabled_at_ = 0, ticks_ = 0, unexpected_ = 0, malformed_ = 0, overruns_ = 0,
               gains_refused_ = 0;
  bool enabled_ = true, braked_ = false, stop_requested_ = false, monitor_ = false;
  std::array<Frame, 64> rx_buf_{};

  // Teleoperation (optional).
  std::unique_ptr<HostTeleop> teleop_;
  std::int64_t teleop_ticks_ = 0;

  // Commands.
  HostCommand staged_;          // the writer's copy
  Mailbox<HostCommand> mailbox_;
  ImpedanceTarget target_;
  bool has_target_ = false;
  std::uint64_t gains_version_ = 0;

  // Records and stats.
  RecordRing ring_;
  struct Shared {
    std::atomic<std::int64_t> ticks{0}, rx{0}, tx{0}, tx_failed{0}, read_errors{0}, error_frames{0}, malformed{0},
        unexpected{0}, overruns{0}, gains_refused{0};
    std::atomic<bool> bus_off{false};
    std::atomic<double> max_work{0.0}, max_lateness{0.0};
  } shared_;

  // Thread mode.
  std::thread thread_;
  std::atomic<bool> running_{false}, stop_flag_{false};
  RealtimeReport realtime_;
  std::int64_t epoch_ns_ = -1;  // CLOCK_MONOTONIC at the first start
};

}  // namespace telesar::host
