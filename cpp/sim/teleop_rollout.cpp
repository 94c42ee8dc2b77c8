#include "teleop_rollout.hpp"

#include <stdexcept>

namespace telesar::sim {

namespace {

// The master's pose at tick k from the table (row-major 4 x 4).
Pose master_pose(const TeleopInputs& in, long k) {
  Pose X_M;
  const double* T = in.X_M + 16 * k;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X_M.R(r, c) = T[4 * r + c];
    X_M.p[r] = T[4 * r + 3];
  }
  return X_M;
}

}  // namespace

TeleopRunResult run_teleop(MujocoRollout& loop, ControlTick& control, TeleopTick& teleop,
                           const SwivelGeometry& slave, const double* site_xmat, double end,
                           const VectorXq& q_measured0, const TeleopInputs& in, const TeleopOutputs& out) {
  const MujocoRollout::Running running(loop, "run_teleop");
  const MujocoPlant& p = loop.plant();
  const int n = p.nv;
  if (slave.dof() != n || q_measured0.size() != n) throw std::invalid_argument("run_teleop: dof mismatch");
  if (!site_xmat) throw std::invalid_argument("run_teleop: the site_xmat view is missing");
  SwivelData swivel_data(slave);
  TeleopRunResult result;
  const long saturated0 = loop.saturated_ticks();
  VectorXq q_measured = q_measured0, q_true(n);
  Vector3d f_S = Vector3d::Zero();
  const double* xpos = p.site_xpos + 3 * p.tool_site;
  const double* xmat = site_xmat + 9 * p.tool_site;
  for (long k = 0; loop.time() < end; ++k) {
    if (k >= in.ticks) throw std::runtime_error("the master's table is used up");
    const double t = loop.time();
    // The master's sample and, at the sensor's period, the accelerometer's.
    const Pose X_M = master_pose(in, k);
    if (teleop.sensor_due(t)) {
      if (result.samples_used >= in.samples) throw std::runtime_error("the accelerometer's table is used up");
      for (int i = 0; i < 3; ++i) f_S[i] = in.f_S[3 * result.samples_used + i];
      ++result.samples_used;
    }
    const TeleopCommand& command = teleop.tick(t, X_M, f_S, q_measured);
    const TickResult& step = loop.tick(control, command.target);
    q_measured = loop.last_reading().q;
    // The row of this tick.
    for (int i = 0; i < n; ++i) q_true[i] = p.qpos[i];
    out.t[k] = t;
    for (int i = 0; i < 3; ++i) {
      out.target[3 * k + i] = command.target.X_WT0.p[i];
      out.slave[3 * k + i] = xpos[i];
    }
    for (int i = 0; i < 9; ++i) out.slave_R[9 * k + i] = xmat[i];
    out.estimated_swivel[k] = command.estimate.psi;
    out.slave_swivel[k] = swivel(slave, swivel_data, q_true);
    out.yaw_target[k] = command.target.q_joint0;
    for (int i = 0; i < n; ++i) {
      out.tau[n * k + i] = step.brake ? 0.0 : step.tau[i];
      out.q[n * k + i] = q_true[i];
    }
    result.ticks = k + 1;
  }
  result.saturated_ticks = loop.saturated_ticks() - saturated0;
  return result;
}

}  // namespace telesar::sim
