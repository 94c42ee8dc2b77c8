#include "telesar/host/drive_protocol.hpp"

#include "telesar/protocol/cia402.hpp"
#include "telesar/protocol/damiao.hpp"
#include "telesar/safety.hpp"

#include "can_host_detail.hpp"

namespace telesar::host {

using namespace detail;

namespace {

// A CiA 402 drive in cyclic synchronous torque (telesar/protocol/cia402.hpp).
class Cia402Drive final : public DriveProtocol {
 public:
  explicit Cia402Drive(const DriveConfig& d) : d_(d) {}
  enum What { kTpdo1Of, kTpdo2Of, kEmcyOf, kHeartbeatOf };

  int routes(DriveRoute* out) const override {
    out[0] = {kTpdo1 + d_.node_id, kTpdo1Of}, out[1] = {kTpdo2 + d_.node_id, kTpdo2Of};
    out[2] = {kEmcy + d_.node_id, kEmcyOf}, out[3] = {kHeartbeat + d_.node_id, kHeartbeatOf};
    return 4;
  }

  bool decode(int what, const Frame& f, DriveFeedback& fb) const override {
    switch (what) {
      case kTpdo1Of:
        if (f.len != cia402::kTpdo1Size) return false;
        cia402::decode_tpdo1(f.data, d_.nm_per_mille, fb.status, fb.tau);
        fb.fresh_torque = true;
        return true;
      case kTpdo2Of:
        if (f.len != cia402::kTpdo2Size) return false;
        cia402::decode_tpdo2(f.data, {d_.rad_per_count, d_.rad_s_per_unit, d_.nm_per_mille, d_.zero_offset}, fb.q,
                             fb.qd);
        fb.fresh_position = true;
        return true;
      case kEmcyOf:
        if (f.len != 8) return false;
        // CiA 301: error code 0x00xx is "error reset / no error" (as canopen's consumer).
        fb.emergency_code = static_cast<std::uint16_t>(f.data[0] | f.data[1] << 8);
        fb.emergency = (fb.emergency_code & 0xFF00) != 0;
        return true;
      default:
        if (f.len != 1) return false;
        fb.nmt = f.data[0] & 0x7F;
        fb.since_heartbeat = 0;
        return true;
    }
  }

  std::uint32_t faults(const DriveFeedback& fb, bool expect_enabled, int heartbeat_lost_ticks) const override {
    std::uint32_t bits = 0;
    if (fb.since_heartbeat > heartbeat_lost_ticks) bits |= kHeartbeatLost;
    if (fb.nmt != kNmtOperational) bits |= kNodeState;
    if (fb.emergency) bits |= kEmergency;
    if (cia402::drive_fault(fb.status, expect_enabled)) bits |= kDriveFault;
    return bits;
  }

  Frame command(std::uint16_t controlword, double tau) const override {
    std::uint8_t rpdo[cia402::kRpdo1Size];
    cia402::encode_rpdo1(controlword, tau, d_.nm_per_mille, rpdo);
    return make_frame(kRpdo1 + d_.node_id, rpdo, cia402::kRpdo1Size);
  }

  // A drive not operational ignores PDOs: the controlword by SDO (expedited write of 0x6040).
  bool disable_frame(const DriveFeedback& fb, Frame& out) const override {
    if (fb.nmt == kNmtOperational) return false;
    std::uint8_t sdo[cia402::kSdoSize];
    cia402::encode_controlword_sdo(cia402::kDisableOperation, sdo);
    out = make_frame(kSdoRx + d_.node_id, sdo, cia402::kSdoSize);
    return true;
  }

  bool brakes() const override { return true; }
  bool synced() const override { return true; }
  bool fd() const override { return false; }
  bool enabled(const DriveFeedback& fb) const override { return (fb.status & 0x6F) == 0x27; }

 private:
  DriveConfig d_;
};

// A Damiao motor in MIT mode (telesar/protocol/damiao.hpp): feedback on its master id, the
// joint = direction * motor + zero offset; no brakes, no SYNC, no heartbeat.
class DamiaoDrive final : public DriveProtocol {
 public:
  explicit DamiaoDrive(const DriveConfig& d) : d_(d), limits_{d.p_max, d.v_max, d.t_max} {}

  int routes(DriveRoute* out) const override {
    out[0] = {d_.master_id, 0};
    return 1;
  }

  bool decode(int, const Frame& f, DriveFeedback& fb) const override {
    if (f.len != damiao::kFrameSize || (f.data[0] & 0x0F) != static_cast<int>(d_.can_id & 0x0F)) return false;
    const damiao::Feedback m = damiao::decode_feedback(f.data, limits_);
    fb.status = static_cast<std::uint16_t>(m.state);  // the motor's state code
    fb.q = d_.direction * m.p + d_.zero_offset;
    fb.qd = d_.direction * m.v;
    fb.tau = d_.direction * m.tau;
    fb.fresh_torque = fb.fresh_position = true;
    return true;
  }

  std::uint32_t faults(const DriveFeedback& fb, bool expect_enabled, int) const override {
    return damiao::drive_fault(fb.status, expect_enabled) ? kDriveFault : 0u;
  }

  Frame command(std::uint16_t, double tau) const override {
    std::uint8_t mit[damiao::kFrameSize];
    damiao::encode_torque(d_.direction * tau, limits_, mit);
    return make_frame(d_.can_id, mit, damiao::kFrameSize);
  }

  bool disable_frame(const DriveFeedback&, Frame&) const override { return false; }
  bool brakes() const override { return false; }
  bool synced() const override { return false; }
  bool fd() const override { return true; }
  bool enabled(const DriveFeedback& fb) const override { return fb.status == damiao::kEnabled; }

 private:
  DriveConfig d_;
  damiao::MotorLimits limits_;
};

}  // namespace

std::unique_ptr<DriveProtocol> make_drive(const DriveConfig& drive) {
  if (drive.protocol == Protocol::kDamiao) return std::make_unique<DamiaoDrive>(drive);
  return std::make_unique<Cia402Drive>(drive);
}

}  // namespace telesar::host
