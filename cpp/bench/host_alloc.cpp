// The C++ CAN host's tick: no heap allocation after construction (operator new
// counted), gravity, impedance and bilateral teleoperation (the master's link packets over
// loopback UDP, the reply sent), over a socketpair with a minimal drive echo.
// Built and run by tests/test_cpp_host.py; exit 0 on success.
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>

#include "count_allocations.hpp"
#include "telesar/host/can_host.hpp"
#include "telesar/protocol/damiao.hpp"

using namespace telesar;
using namespace telesar::host;

// The drives' side: answers each SYNC with TPDO1/TPDO2 of every node, a heartbeat and F/T frames.
static void echo(int fd, int dof) {
  Frame in;
  while (::recv(fd, &in, sizeof in, MSG_DONTWAIT) == static_cast<ssize_t>(CAN_MTU)) {
    if ((in.can_id & CAN_SFF_MASK) != 0x080) continue;
    for (int node = 1; node <= dof; ++node) {
      const std::uint8_t t1[4] = {0x37, 0x02, 10, 0}, t2[8] = {100, 0, 0, 0, 3, 0, 0, 0}, hb[1] = {5};
      Frame f = make_frame(0x180 + node, t1, 4);
      ::send(fd, &f, CAN_MTU, 0);
      f = make_frame(0x280 + node, t2, 8);
      ::send(fd, &f, CAN_MTU, 0);
      f = make_frame(0x700 + node, hb, 1);
      ::send(fd, &f, CAN_MTU, 0);
    }
    const std::uint8_t ft[6] = {1, 0, 2, 0, 3, 0};
    Frame f = make_frame(0x1A0, ft, 6);
    ::send(fd, &f, CAN_MTU, 0);
    f = make_frame(0x1A1, ft, 6);
    ::send(fd, &f, CAN_MTU, 0);
    f = make_frame(0x123, ft, 2);  // unexpected
    ::send(fd, &f, CAN_MTU, 0);
  }
}

// Damiao motors: each MIT command (id 1..7) answered by its feedback (id 0x11..0x17), enabled,
// at 0.1 id rad, its torque the command's; and an unexpected frame.
static void echo_damiao(int fd) {
  Frame in;
  const damiao::MotorLimits L;
  while (::recv(fd, &in, sizeof in, MSG_DONTWAIT) > 0) {
    const std::uint32_t id = in.can_id & CAN_SFF_MASK;
    if (id < 1 || id > 7) continue;
    const std::uint32_t p = damiao::float_to_uint(0.1 * id, -L.p_max, L.p_max, damiao::kPBits);
    const std::uint32_t v = damiao::float_to_uint(0.0, -L.v_max, L.v_max, damiao::kVBits);
    const std::uint32_t t = damiao::float_to_uint(damiao::decode_mit(in.data, L).tau, -L.t_max, L.t_max, damiao::kTBits);
    const std::uint8_t fb[8] = {static_cast<std::uint8_t>(damiao::kEnabled << 4 | id), static_cast<std::uint8_t>(p >> 8),
                                static_cast<std::uint8_t>(p & 0xFF), static_cast<std::uint8_t>(v >> 4),
                                static_cast<std::uint8_t>((v & 0xF) << 4 | t >> 8), static_cast<std::uint8_t>(t & 0xFF),
                                30, 35};
    Frame f = make_frame(0x10 + id, fb, 8);
    ::send(fd, &f, CAN_MTU, 0);
    const std::uint8_t junk[2] = {1, 2};
    f = make_frame(0x123, junk, 2);
    ::send(fd, &f, CAN_MTU, 0);
  }
}

// An S-R-S arm (shoulder z-y-z, elbow y 0.3 m below, wrist z-y-z 0.3 m further): the
// swivel estimator's geometry for the bilateral kind.
static std::vector<Link> srs_links() {
  std::vector<Link> links(7);
  for (int i = 0; i < 7; ++i) {
    Link& l = links[i];
    l.joint_name = "srs_" + std::to_string(i);
    l.X_PB.p = Vector3d(0.0, 0.0, i == 3 || i == 4 ? -0.3 : 0.0);
    l.axis_B = i % 2 == 0 ? Vector3d(0, 0, 1) : Vector3d(0, 1, 0);
    l.mass = 1.0;
    l.com_B = Vector3d(0.0, 0.0, -0.05);
    l.I_com_B = Eigen::Vector3d(0.01, 0.01, 0.01).asDiagonal();
    l.tau_max = 50.0;
  }
  return links;
}

// Two loopback UDP sockets connected to each other (the slave's first); false on failure.
static bool udp_pair(int fd[2]) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  sockaddr_in bound[2];
  for (int k = 0; k < 2; ++k) {
    fd[k] = ::socket(AF_INET, SOCK_DGRAM, 0);
    socklen_t n = sizeof bound[k];
    if (fd[k] < 0 || ::bind(fd[k], reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
        ::getsockname(fd[k], reinterpret_cast<sockaddr*>(&bound[k]), &n) != 0)
      return false;
  }
  return ::connect(fd[0], reinterpret_cast<sockaddr*>(&bound[1]), sizeof bound[1]) == 0 &&
         ::connect(fd[1], reinterpret_cast<sockaddr*>(&bound[0]), sizeof bound[0]) == 0;
}

int main() {
  std::vector<Link> links(7);
  for (int i = 0; i < 7; ++i) {
    Link& l = links[i];
    l.joint_name = "joint_with_a_name_longer_than_sso_" + std::to_string(i);
    l.X_PB.p = Vector3d(0.01 * i, -0.02, -0.1 - 0.01 * i);
    l.axis_B = Vector3d(i % 3 == 0, i % 3 == 1, i % 3 == 2);
    l.mass = 1.0 + 0.1 * i;
    l.com_B = Vector3d(0.0, 0.01, -0.05);
    l.I_com_B = Eigen::Vector3d(0.01, 0.012, 0.008).asDiagonal();
    l.armature = 0.01;
    l.tau_max = 50.0;
  }
  const ArmModel model(links, 6, Pose{}, Vector3d(0.0, 0.0, -9.81));
  WristSensor sensor;
  sensor.hand_mass = 0.4;
  long total = 0;
  int failures = 0;
  const std::vector<Link> srs = srs_links();
  Pose X_BT;
  X_BT.p = Vector3d(0.0, 0.0, -0.1);
  const ArmModel hand(srs, 6, X_BT, Vector3d(0, 0, -9.81)), elbow(srs, 3, Pose{}, Vector3d(0, 0, -9.81)),
      wrist(srs, 4, Pose{}, Vector3d(0, 0, -9.81));
  const SwivelGeometry geometry(hand, elbow, wrist);
  const SwivelEstimator estimator(geometry);
  int udp[2] = {-1, -1};
  if (!udp_pair(udp)) return 3;
  // gravity, impedance, bilateral TDPA, bilateral wave (CiA 402 drives); impedance on Damiao motors
  for (int kind = 0; kind < 5; ++kind) {
    const bool link = kind == 2 || kind == 3, motors = kind == 4;
    int sv[2];
    if (::socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv) != 0) return 2;
    HostConfig c;
    c.ports.push_back({sv[0], false});
    for (int i = 0; i < 7; ++i) {
      DriveConfig d{0, i + 1, 1e-4, 1e-3, 0.01, 0.0};
      if (motors) {
        d.protocol = Protocol::kDamiao, d.can_id = static_cast<std::uint32_t>(i + 1);
        d.master_id = static_cast<std::uint32_t>(0x11 + i), d.p_max = 12.5, d.v_max = 30.0, d.t_max = 10.0;
      }
      c.drives.push_back(d);
    }
    c.ft = {motors ? -1 : 0, 0x1A0, 0x1A1, 0.01, 0.001, false};  // OpenArm's motors: no F/T sensor
    if (motors) c.hold_deflection = 0.05;  // [rad] the brakeless motors' hold (their stop)
    c.ring_capacity = 256;  // fills up: drops counted, nothing allocated
    SafetyLimits limits = default_safety_limits(model);
    ImpedanceController controller(model, Redundancy::kJointPd, 2);
    controller.set_wrist_sensor(sensor);
    CanHost host = kind == 0 ? CanHost(c, model, sensor, 1.0, limits) : CanHost(c, controller, limits);
    // Bilateral: the master's packets on udp[0] (sent from udp[1] each tick), replies drained.
    std::uint8_t packet[kLinkPacketSize], reply[2048];
    Pose X_M;
    X_M.p = Vector3d(0.3, -0.1, -0.4);
    if (link) {
      TeleopSettings t;
      t.engage_time = 0.01;  // [s] the waves move the target from then on
      BilateralCoupling coupling;
      coupling.tdpa = kind == 2;
      coupling.wave = kind == 3;
      host.enable_teleop(
          std::make_unique<HostTeleop>(udp[0], LinkLimits{}, coupling, 0.1, 0.1, Pose{}, t, estimator, nullptr));
    }
    LinkReceiver replies(LinkSide::kSlaveToMaster);
    auto master = [&](int k) {
      if (!link) return;
      ssize_t n = 0;
      while ((n = ::recv(udp[1], reply, sizeof reply, MSG_DONTWAIT)) > 0) replies.consider(reply, static_cast<int>(n));
      // A steady wave of 0.1 (its integral and energy) beside the pose, twist and wrench.
      const double t = 1e-3 * (k + 1);
      encode_link_packet(LinkSide::kMasterToSlave, static_cast<std::uint32_t>(k + 1), 1e-3 * k, X_M,
                         Vector6d::Constant(0.01), Vector6d::Constant(0.5), Vector3d(0.0, 0.0, 9.81),
                         Eigen::Vector2d::Constant(0.5 * 0.01 * 3 * t), Vector6d::Constant(0.1 * t), packet);
      ::send(udp[1], packet, sizeof packet, 0);
    };
    // A gains change, applied at the first tick's boundary (ImpedanceController::set_gains).
    host.staged().gains.Kd *= 2.0;
    host.staged().gains_version = 1;
    host.post();
    master(0);
    const long before_gains = telesar_bench::allocations();
    host.tick();
    motors ? echo_damiao(sv[1]) : echo(sv[1], 7);
    const long gains_tick = telesar_bench::allocations() - before_gains;
    std::printf("kind=%d gains_tick_allocations=%ld\n", kind, gains_tick);
    total += gains_tick;
    const long before = telesar_bench::allocations();
    for (int k = 1; k < 1000; ++k) {
      master(k);
      host.tick();
      motors ? echo_damiao(sv[1]) : echo(sv[1], 7);
    }
    const long used = telesar_bench::allocations() - before;
    total += used;
    const HostStats s = host.stats();
    std::printf("kind=%d allocations=%ld ticks=%lld drops=%lld unexpected=%lld state=%d\n", kind, used,
                static_cast<long long>(s.ticks), static_cast<long long>(s.drops), static_cast<long long>(s.unexpected),
                static_cast<int>(host.supervisor().state()));
    failures += s.ticks != 1000 || s.drops != 1000 - 256 || s.unexpected < 999;
    if (link) {
      const HostTeleop& t = *host.teleop();
      const double W = replies.has_sample() ? replies.latest().W.norm() : 0.0;
      std::printf("kind=%d link accepted=%ld sent=%ld unsent=%ld send_failed=%ld replies=%ld |W|=%g\n", kind,
                  t.link().accepted(), t.sent(), t.unsent(), t.send_failed(), replies.accepted(), W);
      failures += t.link().accepted() != 1000 || t.sent() + t.unsent() != 1000;
      failures += kind == 3 && !(W > 0.0);  // the slave's waves went back
    }
    ::close(sv[0]);
    ::close(sv[1]);
  }
  ::close(udp[0]);
  ::close(udp[1]);
  std::printf("allocations=%ld\n", total);
  return total == 0 && failures == 0 ? 0 : 1;
}
