// The control tick's C++ guarantees: no heap allocation after set-up in any
// algorithm or controller step, and the fail-safe on non-finite inputs.
// Built and run by tests/test_core_no_alloc.py; exit 0 on success.
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "../../cpp/bench/count_allocations.hpp"
#include "telesar/control_tick.hpp"
#include "telesar/crba.hpp"
#include "telesar/impedance.hpp"
#include "telesar/jacobian.hpp"
#include "telesar/kinematics.hpp"
#include "telesar/protocol/cia402.hpp"
#include "telesar/protocol/damiao.hpp"
#include "telesar/rnea.hpp"
#include "telesar/safety.hpp"

int main() {
  using namespace telesar;
  // A 7-link arm with arbitrary offsets, axes and inertias.
  std::vector<Link> links(7);
  for (int i = 0; i < 7; ++i) {
    Link& l = links[i];
    l.joint_name = "joint_with_a_name_longer_than_sso_" + std::to_string(i);
    l.X_PB.p = Vector3d(0.01 * i, -0.02, -0.1 - 0.01 * i);
    l.X_PB.R = Eigen::AngleAxisd(0.3 * i, Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    l.axis_B = Vector3d(i % 3 == 0, i % 3 == 1, i % 3 == 2) + Vector3d(0.1, 0.2, 0.3);
    l.anchor_B = Vector3d(0.01, 0.0, -0.02);
    l.mass = 1.0 + 0.1 * i;
    l.com_B = Vector3d(0.0, 0.01, -0.05);
    l.I_com_B = Eigen::Vector3d(0.01, 0.012, 0.008).asDiagonal();
    l.armature = 0.01;
  }
  const ArmModel model(links, 6, Pose{}, Vector3d(0.0, 0.0, -9.81));
  ArmData data(model);
  VectorXq q = VectorXq::Constant(7, 0.3), qd = VectorXq::Constant(7, -0.5), qdd = VectorXq::Constant(7, 2.0);
  Vector6d F;
  F << 1, 2, 3, 0.1, 0.2, 0.3;

  ImpedanceController pd(model, Redundancy::kJointPd, 2);
  ImpedanceController pinv(model, Redundancy::kPseudoInverse, -1);
  WristSensor sensor;
  sensor.hand_mass = 0.4;
  sensor.hand_com_S = Vector3d(0.0, 0.0, -0.04);
  sensor.hand_I_com_S = Eigen::Vector3d(1e-3, 1e-3, 5e-4).asDiagonal();
  pd.set_wrist_sensor(sensor);
  pd.set_disturbance_observer(50.0, 1e-3, 1);
  std::vector<Link> limited = links;
  for (Link& l : limited) l.tau_max = 50.0;
  const ArmModel limited_model(limited, 6, Pose{}, Vector3d(0.0, 0.0, -9.81));
  SafetyLimits safety = default_safety_limits(limited_model);
  safety.q_max[0] = 0.4;  // [rad] narrower than the model: crossed during the run
  SafetySupervisor supervisor(limited_model, safety, 1e-3);
  VectorXq tau_nan = VectorXq::Zero(7);
  tau_nan[2] = std::nan("");
  long events = 0;
  // The one control tick over each controller, each with its own supervisor.
  ImpedanceController ticked(limited_model, Redundancy::kJointPd, 2);
  ticked.set_wrist_sensor(sensor);
  GravityCompensation gravity(limited_model, 0.5);
  gravity.set_wrist_sensor(sensor);
  SafetySupervisor tick_supervisor(limited_model, default_safety_limits(limited_model), 1e-3);
  SafetySupervisor gravity_supervisor(limited_model, default_safety_limits(limited_model), 1e-3);
  ControlTick tick(ticked, tick_supervisor), gravity_tick(gravity, gravity_supervisor);
  std::uint8_t frame[8];
  const damiao::MotorLimits motor;
  ImpedanceTarget target;
  forward_kinematics(model, data, q);
  target.X_WT0 = data.X_WT;
  target.X_WT0.p += Vector3d(0.01, -0.02, 0.005);

  // The algorithms and controller ticks, many times: no allocation allowed.
  const long before = telesar_bench::allocations();
  double checksum = 0.0;
  for (int k = 0; k < 1000; ++k) {
    q[k % 7] += 1e-3;
    forward_kinematics(model, data, q);
    tool_jacobian(model, data);
    tool_jacobian_dot_qdot(model, data, qd);
    rnea(model, data, q, qd, qdd, F);
    checksum += data.tau.sum();
    gravity_torques(model, data, q);
    crba(model, data, q);
    checksum += data.M.sum() + data.J_WT.sum() + data.Jdot_qd_WT.sum();
    checksum += pd.step(q, qd, F, target).tau.sum() + pinv.step(q, qd, F, target).tau.sum();
    checksum += pd.step_from_sensor(q, qd, F, target).tau.sum();
    // The supervisor with faults of each kind latching (events recorded) and resets.
    const int phase = k % 100;
    const std::uint32_t external = phase == 0 ? kOverrun : phase == 5 ? kNodeState | kStopRequested : 0u;
    const VectorXq& tau_command = phase == 20 ? tau_nan : pd.last().tau;
    const int feedback_age = phase == 15 ? 9 : 0, sensor_age = phase == 10 ? 7 : -1;
    checksum += supervisor.check(q, qd, tau_command, F, external, feedback_age, sensor_age).sum();
    events += supervisor.event_count();
    if (phase == 50) supervisor.reset();
    // The tick (a stop and its restart each 100 ticks), and the drives' bytes both ways.
    const std::uint32_t stop = phase == 30 ? kStopRequested : 0u;
    checksum += tick.step(q, qd, F, target, stop, 0, 0).tau.sum() + gravity_tick.step(q, qd, F, target, 0u, 0, -1).tau.sum();
    if (phase == 99) tick.restart(q, qd, F, 0u, 0, 0);
    double q_i = 0.0, qd_i = 0.0, tau_i = 0.0;
    std::uint16_t status = 0;
    cia402::encode_rpdo1(0x0F, tick.last().tau[k % 7], 0.01, frame);
    cia402::decode_tpdo1(frame, 0.01, status, tau_i);
    cia402::decode_tpdo2(frame, cia402::Units{1e-5, 1e-4, 0.01, 0.1}, q_i, qd_i);
    checksum += tau_i + q_i + qd_i + cia402::decode_ft(frame, 0.01, k % 2 == 0).sum();
    damiao::encode_torque(tick.last().tau[k % 7], motor, frame);
    damiao::encode_mit(q[0], qd[0], 20.0, 1.0, 0.5, motor, frame);
    checksum += damiao::decode_feedback(frame, motor).p + damiao::decode_mit(frame, motor).tau;
  }
  const long allocations = telesar_bench::allocations() - before;
  std::printf("allocations=%ld checksum=%.6f events=%ld\n", allocations, checksum, events);

  // A non-finite input: zero torque, flagged; a finite tick afterwards recovers.
  VectorXq q_bad = q;
  q_bad[3] = std::nan("");
  const ImpedanceStep& bad = pd.step(q_bad, qd, F, target);
  const bool failsafe = !bad.finite && bad.tau.isZero(0.0);
  Vector6d F_bad = F;
  F_bad[0] = INFINITY;
  const bool failsafe_f = !pinv.step(q, qd, F_bad, target).finite && pinv.last().tau.isZero(0.0);
  const bool recovers = pd.step(q, qd, F, target).finite && pd.last().tau.allFinite();
  ImpedanceController no_sensor(model, Redundancy::kJointPd, 2);
  const bool needs_sensor = !no_sensor.step_from_sensor(q, qd, F, target).finite;
  std::printf("failsafe=%d failsafe_f=%d recovers=%d needs_sensor=%d\n", failsafe, failsafe_f, recovers, needs_sensor);
  const bool recorded = events > 0 && supervisor.event_count() > 0;
  const bool ticked_through = tick.ticks() == 1000 && gravity_tick.ticks() == 1000 && tick.supervisor().ticks() > 1000;
  std::printf("ticked=%d\n", ticked_through);
  return allocations == 0 && recorded && failsafe && failsafe_f && recovers && needs_sensor && ticked_through ? 0 : 1;
}
