#include "bilateral_rollout.hpp"

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace telesar::sim {

namespace {

// Hands every datagram `channel` delivered by t [s] to `end`.
void deliver(Channel& channel, double t, LinkReceiver& end) {
  std::array<std::uint8_t, Channel::kMaxDatagram> datagram{};
  int size = 0;
  while (channel.receive(t, datagram.data(), size)) end.consider(datagram.data(), size, t);
}

// This period's packet from `side` into `channel` (seq k, stamped t [s]).
void send(Channel& channel, LinkSide side, long k, double t, const Pose& X, const Vector6d& V,
          const BilateralSide& from, const Vector3d& f_elbow) {
  std::array<std::uint8_t, kLinkPacketSize> datagram{};
  encode_link_packet(side, static_cast<std::uint32_t>(k), t, X, V, from.F_measured(), f_elbow, from.E_in(), from.W(),
                     datagram.data());
  channel.send(datagram.data(), kLinkPacketSize, t);
}

// The wrench [N; N m about the tool point] (world) on the plant's hand body until changed,
// as MujocoArm.push applies it (the torque moved to the body's com).
void push(const MujocoPlant& p, const Vector6d& wrench) {
  const double* site = p.site_xpos + 3 * p.tool_site;
  const double* com = p.xipos + 3 * p.hand_body;
  const Vector3d r(site[0] - com[0], site[1] - com[1], site[2] - com[2]);
  const Vector3d f = wrench.head<3>();
  const Vector3d torque = r.cross(f) + wrench.tail<3>();
  double* xfrc = p.xfrc_applied + 6 * p.hand_body;
  for (int k = 0; k < 3; ++k) xfrc[k] = f[k], xfrc[3 + k] = torque[k];
}

// A side's period: the supervisor's torque, or the brakes once it is disabled.
void period(MujocoRollout& plant, const TickResult& r) {
  if (r.brake) plant.brake();
  else plant.step(r.tau);
}

void joints(const MujocoPlant& p, VectorXq& q, VectorXq& qd) {
  for (int i = 0; i < p.nv; ++i) q[i] = p.qpos[i], qd[i] = p.qvel[i];
}


// std::invalid_argument unless every part is there.
void check(const BilateralParts& p) {
  const void* parts[] = {p.master, p.slave, p.master_side, p.slave_side, p.master_tick, p.slave_tick, p.op,
                         p.teleop, p.slave_geometry, p.to_slave, p.to_master};
  for (const void* part : parts)
    if (!part) throw std::invalid_argument("run_bilateral: a part is missing");
  if (p.contact_body >= 0 && !p.cfrc_ext) throw std::invalid_argument("run_bilateral: the contact's forces are missing");
}

}  // namespace

long run_bilateral(const BilateralParts& parts, long ticks, const BilateralOutputs& out) {
  check(parts);
  MujocoRollout& master = *parts.master;
  MujocoRollout& slave = *parts.slave;
  const MujocoRollout::Running master_running(master, "run_bilateral");
  const MujocoRollout::Running slave_running(slave, "run_bilateral");
  BilateralSide& master_side = *parts.master_side;
  BilateralSide& slave_side = *parts.slave_side;
  SimulatedOperator& op = *parts.op;
  const MujocoPlant& pm = master.plant();
  const MujocoPlant& ps = slave.plant();
  if (master_side.dof() != pm.nv || slave_side.dof() != ps.nv || parts.slave_geometry->dof() != ps.nv)
    throw std::invalid_argument("run_bilateral: a side's or the slave geometry's dof is not its plant's");
  SwivelData swivel_data(*parts.slave_geometry);
  // Each side's receiving end of the link; before the first packet, the master at rest at its start.
  LinkReceiver at_slave(LinkSide::kMasterToSlave), at_master(LinkSide::kSlaveToMaster);
  LinkSample start;
  start.X = parts.X_start;
  VectorXq q_true(pm.nv), qd_true(pm.nv), q_slave(ps.nv), qd_slave(ps.nv);
  // The handle's true pose and twist, carried from each step to the next period.
  Pose X_handle;
  Vector6d V_handle;
  joints(pm, q_true, qd_true);
  master_side.kinematics(q_true, qd_true, X_handle, V_handle);
  const double dt = slave.dt();
  for (long k = 0; k < ticks; ++k) {
    const double t = static_cast<double>(k) * dt;
    // What the network has delivered by now.
    deliver(*parts.to_slave, t, at_slave);
    deliver(*parts.to_master, t, at_master);
    const LinkSample& from_master = at_slave.has_sample() ? at_slave.latest() : start;
    const LinkSample& from_slave = at_master.has_sample() ? at_master.latest() : start;
    const SensorReading& rm = master.read();
    const SensorReading& rs = slave.read();
    // The slave's teleop tick on the master's last packet: the yaw from the elbow.
    const TeleopCommand& command = parts.teleop->tick(t, from_master.X, from_master.f_elbow, rs.q);
    const VectorXq& tau_m =
        master_side.torque(rm.q, rm.qd, rm.wrench_S, from_slave, at_master.has_sample(), 0.0, 0.0, t);
    const VectorXq& tau_s = slave_side.torque(rs.q, rs.qd, rs.wrench_S, from_master, at_slave.has_sample(),
                                              command.target.q_joint0, command.target.qd_joint0, t);
    // The simulated arms report no bus faults; their readings are fresh.
    const TickResult& cm = parts.master_tick->supervise(rm.q, rm.qd, tau_m, master_side.F_measured(), 0u, 0, 0);
    const TickResult& cs = parts.slave_tick->supervise(rs.q, rs.qd, tau_s, slave_side.F_measured(), 0u, 0, 0);
    // This period's packets into the network (the poses and twists the torques were computed at).
    send(*parts.to_slave, LinkSide::kMasterToSlave, k, t, master_side.X(), master_side.V(), master_side, op.reading());
    send(*parts.to_master, LinkSide::kSlaveToMaster, k, t, slave_side.X(), slave_side.V(), slave_side,
         Vector3d::Zero());
    // The master's period: the operator's wrench from the handle's true state, the step, the arm
    // at the handle's new true state (the next period's).
    const Vector6d wrench = op.wrench(k, X_handle, V_handle);
    for (int i = 0; i < 3; ++i) out.xm[3 * k + i] = X_handle.p[i];
    push(pm, wrench);
    period(master, cm);
    joints(pm, q_true, qd_true);
    master_side.kinematics(q_true, qd_true, X_handle, V_handle);
    op.observe(k + 1, X_handle);
    // The row of this period (the slave before its step).
    Pose X_intended;
    Vector6d V_intended;
    op.intended(k, X_intended, V_intended);
    const Vector3d fh = wrench.head<3>() + op.settings().hand_weight;
    const double* xs = ps.site_xpos + 3 * ps.tool_site;
    const double* fe = parts.contact_body >= 0 ? parts.cfrc_ext + 6 * parts.contact_body + 3 : nullptr;
    for (int i = 0; i < 3; ++i) {
      out.xs[3 * k + i] = xs[i], out.fh[3 * k + i] = fh[i];
      out.fe[3 * k + i] = fe ? fe[i] : 0.0, out.xi[3 * k + i] = X_intended.p[i];
    }
    out.operator_swivel[k] = op.swivel(k), out.estimated_swivel[k] = command.estimate.psi;
    joints(ps, q_slave, qd_slave);
    out.slave_swivel[k] = swivel(*parts.slave_geometry, swivel_data, q_slave);
    period(slave, cs);
  }
  return ticks;
}

}  // namespace telesar::sim
