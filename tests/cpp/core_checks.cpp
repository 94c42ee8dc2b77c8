// The core's argument checks (telesar/assert.hpp), built with -DTELESAR_CHECKS by
// tests/test_core_checks.py: every free function refuses a wrong size or a foreign
// ArmData with std::invalid_argument (one "caught <message>" line each); step and
// check take their fail-safe path on a wrong size or NaN, without allocating or
// throwing. Exit 0 when every case behaves, else 1 with a "FAIL" line.
#include <cmath>
#include <cstdio>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "../../cpp/bench/count_allocations.hpp"
#include "telesar/assert.hpp"
#include "telesar/crba.hpp"
#include "telesar/damped_inverse.hpp"
#include "telesar/impedance.hpp"
#include "telesar/jacobian.hpp"
#include "telesar/kinematics.hpp"
#include "telesar/momentum_observer.hpp"
#include "telesar/rnea.hpp"
#include "telesar/safety.hpp"
#include "telesar/wrist_sensor.hpp"

#ifndef TELESAR_CHECKS
#error "build with -DTELESAR_CHECKS"
#endif

using namespace telesar;

namespace {

int failures = 0;

void expect(bool ok, const char* what) {
  if (!ok) {
    std::printf("FAIL %s\n", what);
    ++failures;
  }
}

// Runs call; it must throw std::invalid_argument, whose message is printed.
void expect_refused(const char* what, const std::function<void()>& call) {
  try {
    call();
  } catch (const std::invalid_argument& e) {
    std::printf("caught %s\n", e.what());
    return;
  }
  expect(false, what);
}

// A serial arm of n links with offsets, tilted axes, inertias and torque limits.
ArmModel make_arm(int n) {
  std::vector<Link> links(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    Link& l = links[static_cast<size_t>(i)];
    l.joint_name = "j" + std::to_string(i);
    l.X_PB.p = Vector3d(0.01 * i, -0.02, -0.1);
    l.axis_B = Vector3d(i % 3 == 0, i % 3 == 1, i % 3 == 2) + Vector3d(0.1, 0.2, 0.3);
    l.mass = 1.0 + 0.1 * i;
    l.com_B = Vector3d(0.0, 0.01, -0.05);
    l.I_com_B = Vector3d(0.01, 0.012, 0.008).asDiagonal();
    l.tau_max = 50.0;
  }
  return ArmModel(links, n - 1, Pose{}, Vector3d(0.0, 0.0, -9.81));
}

}  // namespace

int main() {
  const ArmModel arm = make_arm(7), small = make_arm(5);
  ArmData data(arm), small_data(small);
  const VectorXq q = VectorXq::Constant(7, 0.3), qd = VectorXq::Constant(7, -0.5);
  const VectorXq short3 = VectorXq::Zero(3);
  const Vector6d F = Vector6d::Zero();

  // Debug/TELESAR_CHECKS assertions of the free functions: one message each.
  expect(kChecksArmed, "kChecksArmed with -DTELESAR_CHECKS");
  expect_refused("forward_kinematics q", [&] { forward_kinematics(arm, data, short3); });
  expect_refused("forward_kinematics data", [&] { forward_kinematics(arm, small_data, q); });
  expect_refused("forward_motion qdd", [&] { forward_motion(arm, data, qd, short3, Vector3d::Zero()); });
  expect_refused("tool_jacobian data", [&] { tool_jacobian(arm, small_data); });
  expect_refused("tool_jacobian_dot_qdot qd", [&] { tool_jacobian_dot_qdot(arm, data, short3); });
  expect_refused("rnea qd", [&] { rnea(arm, data, q, short3, qd, F); });
  expect_refused("rnea_from_kinematics qdd", [&] { rnea_from_kinematics(arm, data, qd, short3, F); });
  expect_refused("gravity_torques q", [&] { gravity_torques(arm, data, short3); });
  expect_refused("crba q", [&] { crba(arm, data, short3); });
  expect_refused("crba_from_kinematics data", [&] { crba_from_kinematics(arm, small_data); });
  DampedInverse inverse(0.02, 0.05);
  expect_refused("DampedInverse::solve J", [&] { inverse.solve(Matrix6Xq::Identity(6, 5), F); });
  MomentumObserver observer(arm, 50.0);
  expect_refused("MomentumObserver::update tau_applied", [&] { observer.update(arm, data, qd, short3, F, 1e-3); });
  expect_refused("MomentumObserver::update model", [&] { observer.update(small, small_data, qd, qd, F, 1e-3); });
  const WristSensor sensor;
  expect_refused("estimate_external_wrench qd", [&] { estimate_external_wrench(arm, sensor, data, short3, qd, F); });

  // Valid calls pass the checks.
  forward_kinematics(arm, data, q);
  rnea(arm, data, q, qd, qd, F);
  expect(data.tau.allFinite(), "rnea with valid sizes");

  // Always-on checks of the tick: no throw, no allocation, the fail-safe.
  ImpedanceController ctrl(arm, Redundancy::kJointPd, 2);
  ctrl.set_wrist_sensor(sensor);
  ImpedanceTarget target;
  target.X_WT0 = data.X_WT;
  SafetySupervisor supervisor(arm, default_safety_limits(arm), 1e-3);
  VectorXq q_nan = q;
  q_nan[4] = std::nan("");
  const long before = telesar_bench::allocations();
  try {
    const bool step_ok = ctrl.step(q, qd, F, target).finite;
    const ImpedanceStep& a = ctrl.step(short3, qd, F, target);
    const bool a_safe = !a.finite && a.tau.size() == 7 && a.tau.isZero(0.0);
    const ImpedanceStep& b = ctrl.step_from_sensor(q, short3, F, target);
    const bool b_safe = !b.finite && b.tau.isZero(0.0);
    const ImpedanceStep& c = ctrl.step(q_nan, qd, F, target);
    const bool c_safe = !c.finite && c.tau.isZero(0.0);
    const bool recovers = ctrl.step(q, qd, F, target).finite && ctrl.last().tau.allFinite();
    std::printf("step: valid=%d wrong_q=%d wrong_qd_sensor=%d nan_q=%d recovers=%d\n", step_ok, a_safe, b_safe, c_safe,
                recovers);
    expect(step_ok && a_safe && b_safe && c_safe && recovers, "ImpedanceController fail-safe");

    // A command of the wrong size: kNonFiniteTorque, a controlled stop holding the arm.
    const VectorXq& t1 = supervisor.check(q, qd, short3, F, 0u, 0, -1);
    const FaultEvent& e1 = supervisor.event(0);
    std::printf("check tau(3): state=%d latched=%u value=%g limit=%g finite=%d\n", static_cast<int>(supervisor.state()),
                supervisor.latched(), e1.value, e1.limit, t1.allFinite());
    expect(supervisor.state() == SafetyState::kControlledStop && supervisor.latched() == kNonFiniteTorque &&
               e1.value == 3.0 && e1.limit == 7.0 && t1.size() == 7 && t1.allFinite(),
           "SafetySupervisor wrong-size command");
    // A q of the wrong size: kNonFiniteInput, disabled, zero torque.
    const VectorXq& t2 = supervisor.check(short3, qd, qd, F, 0u, 0, -1);
    const FaultEvent& e2 = supervisor.event(1);
    std::printf("check q(3): state=%d latched=%u value=%g limit=%g zero=%d\n", static_cast<int>(supervisor.state()),
                supervisor.latched(), e2.value, e2.limit, t2.isZero(0.0));
    expect(supervisor.state() == SafetyState::kDisabled && (supervisor.latched() & kNonFiniteInput) &&
               e2.value == 3.0 && e2.limit == 7.0 && t2.size() == 7 && t2.isZero(0.0),
           "SafetySupervisor wrong-size q");
    // NaN qd after a reset: disabled, zero torque.
    supervisor.check(q, qd, qd, F, 0u, 0, -1);
    expect(supervisor.reset(), "reset once the inputs are valid again");
    VectorXq qd_nan = qd;
    qd_nan[1] = std::nan("");
    const VectorXq& t3 = supervisor.check(q, qd_nan, qd, F, 0u, 0, -1);
    expect(supervisor.state() == SafetyState::kDisabled && t3.isZero(0.0), "SafetySupervisor NaN qd");
  } catch (const std::exception& e) {
    std::printf("FAIL the tick threw: %s\n", e.what());
    return 1;
  }
  const long allocations = telesar_bench::allocations() - before;
  std::printf("tick allocations=%ld\n", allocations);
  expect(allocations == 0, "no allocation in the fail-safe ticks");

  // set_reference (set-up, not the tick) refuses a wrong size.
  expect_refused("set_reference tau", [&] { supervisor.set_reference(short3); });
  std::printf(failures == 0 ? "all checks passed\n" : "%d checks failed\n", failures);
  return failures == 0 ? 0 : 1;
}
