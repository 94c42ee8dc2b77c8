// The C++ CAN host's frames: each drive's through its DriveProtocol (drive_protocol.hpp, over
// the core's codecs), the F/T sensor's, the bus's faults, the cycle's heartbeat and SYNC.
#include "telesar/host/can_host.hpp"

#include <algorithm>
#include <cmath>

#include "telesar/protocol/cia402.hpp"
#include "telesar/rnea.hpp"

#include "can_host_detail.hpp"

namespace telesar::host {

using namespace detail;

void CanHost::drain() {
  rx_this_tick_ = 0;
  for (int i = 0; i < dof_; ++i) ++fb_[i].since_heartbeat;
  const int cap = static_cast<int>(rx_buf_.size());
  for (int p = 0; p < static_cast<int>(ports_.size()); ++p) {
    int n;
    do {
      n = ports_[p].read_all(rx_buf_.data(), cap);
      for (int k = 0; k < n; ++k) handle(p, rx_buf_[k]);
      rx_this_tick_ += n;
    } while (n == cap);
  }
  // The joints as their drives last reported them (held where a frame did not come).
  for (int i = 0; i < dof_; ++i) q_[i] = fb_[i].q, qd_[i] = fb_[i].qd, tau_measured_[i] = fb_[i].tau;
}

// One received frame: decoded by what its id is on its port (the F/T sensor's, a drive's), or
// counted (malformed, unexpected).
void CanHost::handle(int port, const Frame& f) {
  if (f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG)) {
    ++unexpected_;
    return;
  }
  const std::uint32_t id = f.can_id & CAN_SFF_MASK;
  const std::int32_t entry = lookup_[static_cast<size_t>(port)][id];
  const int kind = entry >> 8, i = entry & 0xFF;
  bool good;
  if (entry == kNone) good = unknown(id, f);
  else if (kind == kFtForce || kind == kFtTorque) good = decode_ft(kind == kFtForce, f);
  else good = drives_[static_cast<size_t>(i)]->decode(kind - kDriveOf, f, fb_[i]);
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

bool CanHost::decode_ft(bool force, const Frame& f) {
  if (f.len != cia402::kFtSize) return false;
  const FtConfig& ft = config_.ft;
  wrench_S_.segment<3>(force ? 0 : 3) = cia402::decode_ft(f.data, force ? ft.force_scale : ft.torque_scale, ft.big_endian);
  ft_fresh_[force ? 0 : 1] = true;
  return true;
}

// Faults the bus reports now (CanArm.faults()): each drive's (expected enabled once enabled
// and answered), a port in bus-off.
std::uint32_t CanHost::bus_faults() const {
  std::uint32_t bits = 0;
  const bool expect = enabled_ && cycle_ > enabled_at_ + 1;
  for (int i = 0; i < dof_; ++i) bits |= drives_[i]->faults(fb_[i], expect, config_.heartbeat_lost_ticks);
  for (const CanPort& p : ports_)
    if (p.bus_off()) bits |= kDriveFault;
  return bits;
}

// Every drive's command, the host heartbeat when due, SYNC on every synced port (CanArm._cycle).
void CanHost::send_cycle(std::uint16_t controlword, const VectorXq& tau) {
  for (int i = 0; i < dof_; ++i) {
    const int port = config_.drives[i].port;
    Frame frame = drives_[i]->command(controlword, tau[i]);
    if (drives_[i]->fd() && config_.ports[static_cast<size_t>(port)].fd_frames) frame.flags = CANFD_FDF | CANFD_BRS;
    ports_[static_cast<size_t>(port)].queue(frame);
    fb_[i].fresh_torque = fb_[i].fresh_position = false;
  }
  if (cycle_ % config_.heartbeat_every == 0) {
    const std::uint8_t operational = kNmtOperational;
    for (int p = 0; p < static_cast<int>(ports_.size()); ++p)
      if (!unsynced_port_[static_cast<size_t>(p)]) send(p, kHeartbeat + config_.host_node_id, &operational, 1);
  }
  ft_fresh_[0] = ft_fresh_[1] = false;
  for (int p = 0; p < static_cast<int>(ports_.size()); ++p)
    if (!unsynced_port_[static_cast<size_t>(p)]) send(p, kSync, nullptr, 0);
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
  if (!brakeless_) return;
  if (!holding_) q_hold_ = q_, holding_ = true;
  gravity_torques(model_, data_, q_);
  const VectorXq& damping = supervisor_.limits().stop_damping;
  for (int i = 0; i < dof_; ++i) {
    if (drives_[i]->brakes()) continue;
    if (only_enabled && !drives_[i]->enabled(fb_[i])) continue;
    const double limit = model_.link(i).tau_max;
    const double tau = data_.tau[i] + limit / config_.hold_deflection * (q_hold_[i] - q_[i]) - damping[i] * qd_[i];
    out_[i] = std::isfinite(tau) ? std::min(std::max(tau, -limit), limit) : 0.0;
  }
}

void CanHost::send(int port, std::uint32_t id, const std::uint8_t* data, int len) {
  ports_[static_cast<size_t>(port)].queue(make_frame(id, data, len));  // sent by send_cycle's flush
}

}  // namespace telesar::host
