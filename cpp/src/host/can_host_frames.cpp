// The C++ CAN host's frames: the drives' and the F/T sensor's decoded (the core's codecs,
// telesar/protocol), the bus's faults, each cycle's commands, heartbeat and SYNC encoded.
#include "telesar/host/can_host.hpp"

#include <algorithm>
#include <cmath>

#include "telesar/rnea.hpp"

#include "can_host_detail.hpp"

namespace telesar::host {

using namespace detail;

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

// One received frame: decoded by what its id is on its port, or counted (malformed,
// unexpected).
void CanHost::handle(int port, const Frame& f) {
  if (f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) {
    ++unexpected_;
    return;
  }
  const std::uint32_t id = f.can_id & CAN_SFF_MASK;
  const std::int32_t entry = lookup_[static_cast<size_t>(port)][id];
  const bool good = entry == kNone ? unknown(id, f) : decode(entry >> 8, entry & 0xFF, f);
  if (!good) ++malformed_;
}

// An id of no drive or sensor: unexpected, or malformed (an EMCY or heartbeat of the wrong
// length, as in CanArm). False: malformed.
bool CanHost::unknown(std::uint32_t id, const Frame& f) {
  const bool emcy_range = (id & 0x780) == kEmcy && id != kSync;
  if ((emcy_range && f.len != 8) || ((id & 0x780) == kHeartbeat && f.len != 1)) return false;
  ++unexpected_;
  return true;
}

// A frame of joint i (or of the F/T sensor) of this kind; false if its length is wrong.
bool CanHost::decode(int kind, int i, const Frame& f) {
  const std::uint8_t* d = f.data;
  switch (kind) {
    case kFtForce:
    case kFtTorque: return decode_ft(kind == kFtForce, f);
    case kTpdo1Of:
      if (f.len != cia402::kTpdo1Size) return false;
      cia402::decode_tpdo1(d, config_.drives[i].nm_per_mille, status_[i], tau_measured_[i]);
      fresh1_[i] = true;
      return true;
    case kTpdo2Of:
      if (f.len != cia402::kTpdo2Size) return false;
      cia402::decode_tpdo2(d, units(config_.drives[i]), q_[i], qd_[i]);
      fresh2_[i] = true;
      return true;
    case kEmcyOf:
      if (f.len != 8) return false;
      // CiA 301: error code 0x00xx is "error reset / no error" (as canopen's consumer).
      emcy_code_[i] = u16(d);
      emcy_[i] = (emcy_code_[i] & 0xFF00) != 0;
      return true;
    case kDamiaoOf: return decode_damiao(i, f);
    case kHeartbeatOf:
      if (f.len != 1) return false;
      nmt_[i] = d[0] & 0x7F;
      since_heartbeat_[i] = 0;
      return true;
    default: return false;
  }
}

bool CanHost::decode_ft(bool force, const Frame& f) {
  if (f.len != cia402::kFtSize) return false;
  const FtConfig& ft = config_.ft;
  wrench_S_.segment<3>(force ? 0 : 3) = cia402::decode_ft(f.data, force ? ft.force_scale : ft.torque_scale, ft.big_endian);
  ft_fresh_[force ? 0 : 1] = true;
  return true;
}

// A Damiao motor's feedback (its own id in the low nibble), the joint's side of its gear.
bool CanHost::decode_damiao(int i, const Frame& f) {
  const DriveConfig& m = config_.drives[i];
  if (f.len != damiao::kFrameSize || (f.data[0] & 0x0F) != static_cast<int>(m.can_id & 0x0F)) return false;
  const damiao::Feedback fb = damiao::decode_feedback(f.data, motor_limits(m));
  status_[i] = static_cast<std::uint16_t>(fb.state);  // the motor's state code
  q_[i] = m.direction * fb.p + m.zero_offset;
  qd_[i] = m.direction * fb.v;
  tau_measured_[i] = m.direction * fb.tau;
  fresh1_[i] = fresh2_[i] = true;
  return true;
}

// Faults the bus reports now (CanArm.faults()).
std::uint32_t CanHost::bus_faults() const {
  std::uint32_t bits = 0;
  const bool answered = cycle_ > enabled_at_ + 1;
  for (int i = 0; i < dof_; ++i)
    bits |= config_.drives[i].protocol == Protocol::kDamiao ? damiao_faults(i, answered) : cia402_faults(i, answered);
  for (const CanPort& p : ports_)
    if (p.bus_off()) bits |= kDriveFault;
  return bits;
}

// A Damiao motor: a fault code, or not enabled once enabled and answered (no heartbeat, NMT or EMCY).
std::uint32_t CanHost::damiao_faults(int i, bool answered) const {
  return damiao::drive_fault(status_[i], enabled_ && answered) ? kDriveFault : 0u;
}

// A CiA 402 drive: its heartbeat, NMT state, EMCY, and its statusword's fault bit (FAULT,
// FAULT REACTION ACTIVE) or "operation enabled" lost (mask 0x6F) once enabled and answered.
std::uint32_t CanHost::cia402_faults(int i, bool answered) const {
  std::uint32_t bits = 0;
  if (since_heartbeat_[i] > config_.heartbeat_lost_ticks) bits |= kHeartbeatLost;
  if (nmt_[i] != kNmtOperational) bits |= kNodeState;
  if (emcy_[i]) bits |= kEmergency;
  if (cia402::drive_fault(status_[i], enabled_ && answered)) bits |= kDriveFault;
  return bits;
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

}  // namespace telesar::host
