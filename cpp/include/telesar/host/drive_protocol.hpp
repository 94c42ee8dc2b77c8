// What one joint's drive is on its bus, for the C++ host: the ids it answers on, what its
// frames mean (feedback and faults), and the frames the host sends it (the cycle's command, the
// disable of a drive that ignores PDOs), over the core's codecs (telesar/protocol). One class a
// protocol: CiA 402 drives in cyclic synchronous torque, Damiao motors in MIT mode. A new
// protocol is one more class; the host's tick does not change.
#pragma once

#include <cstdint>
#include <memory>

#include "telesar/host/can_port.hpp"
#include "telesar/host/host_config.hpp"

namespace telesar::host {

// One joint's feedback as its drive reported it (SI, the joint's side of the gear).
struct DriveFeedback {
  double q = 0.0, qd = 0.0, tau = 0.0;  // [rad, rad/s, N m]
  std::uint16_t status = 0;             // CiA 402 statusword, or the Damiao state code
  int nmt = 0x05;                       // NMT state (CiA 402; operational as the set-up left it)
  int since_heartbeat = 0;              // [ticks] (CiA 402)
  bool emergency = false;               // an EMCY active (CiA 402)
  std::uint16_t emergency_code = 0;
  bool fresh_torque = false, fresh_position = false;  // this cycle's (reset when the cycle is sent)
};

// An id a drive answers on, and which of its frames it is.
struct DriveRoute {
  std::uint32_t id = 0;
  int what = 0;
};

class DriveProtocol {
 public:
  static constexpr int kMaxRoutes = 4;
  virtual ~DriveProtocol() = default;

  // The ids to route to decode() (at most kMaxRoutes); returns how many.
  virtual int routes(DriveRoute* out) const = 0;
  // A frame of route `what` into fb; false if it is malformed (its length, its id field).
  virtual bool decode(int what, const Frame& f, DriveFeedback& fb) const = 0;
  // The faults fb shows (kDriveFault, kNodeState, kEmergency, kHeartbeatLost bits);
  // expect_enabled: the drive should be enabled by now.
  virtual std::uint32_t faults(const DriveFeedback& fb, bool expect_enabled, int heartbeat_lost_ticks) const = 0;
  // This cycle's command: tau [N m] (joint side), with the CiA 402 controlword.
  virtual Frame command(std::uint16_t controlword, double tau) const = 0;
  // The frame that disables a drive fb says ignores the cycle's commands; false: none needed.
  virtual bool disable_frame(const DriveFeedback& fb, Frame& out) const = 0;
  // It brakes when disabled (false: the host holds it, e.g. the brakeless Damiao motors).
  virtual bool brakes() const = 0;
  // Its bus carries SYNC and the host's heartbeat (CiA 402), or not (Damiao).
  virtual bool synced() const = 0;
  // Its commands are CAN FD frames on an FD port (Damiao's).
  virtual bool fd() const = 0;
  // It reports itself enabled (a held, brakeless motor found enabled).
  virtual bool enabled(const DriveFeedback& fb) const = 0;
};

// The protocol of one configured drive (DriveConfig::protocol).
std::unique_ptr<DriveProtocol> make_drive(const DriveConfig& drive);

}  // namespace telesar::host
