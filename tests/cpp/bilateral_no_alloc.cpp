// The C++ bilateral loop (cpp/sim/bilateral_rollout.hpp) over 1000 ticks, operator new counted:
// both sides (a rendering master and a following slave, with TDPA, then with waves), the
// operator's IK and accelerometer, the teleop tick, the link's packets through two lossy,
// jittered channels, each plant's read and step. The plants are stand-ins for MuJoCo (the loop
// reaches it by function pointers): mj_forward and mj_forwardSkip do nothing and the integrator
// moves qpos at a constant qvel. Run by tests/test_bilateral_rollout.py on the bundled arm's
// model file; prints allocations=0 rows=1 on success.
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "../../cpp/bench/count_allocations.hpp"
#include "bilateral_rollout.hpp"
#include "telesar/kinematics.hpp"
#include "telesar/model_io.hpp"

using namespace telesar;
using namespace telesar::sim;

namespace {

constexpr int kDof = 7, kBodies = 9, kTicks = 1000;

// One plant's mjData stand-in: the buffers the loop views.
struct FakeData {
  std::array<double, kDof> qpos{}, qvel{}, qacc{}, ctrl{}, actuator_force{};
  std::array<double, 6 * kBodies> xfrc_applied{}, cfrc_ext{};
  std::array<double, 3 * kBodies> xipos{};
  std::array<double, 6> sensordata{};
  std::array<double, 3> site_xpos{};
  std::array<double, 9> site_xmat{1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::array<double, kDof> frictionloss{};
  std::array<double, 2 * kDof> solref{};
  std::array<double, 5 * kDof> solimp{};
};

void nothing(const void*, void*) {}
void nothing_skip(const void*, void*, int, int) {}
void jac_site(const void*, const void*, double*, double*, int) {}
void euler(const void*, void* d) {
  FakeData& data = *static_cast<FakeData*>(d);
  for (int i = 0; i < kDof; ++i) data.qpos[static_cast<size_t>(i)] += 1e-3 * data.qvel[static_cast<size_t>(i)];
}

MujocoPlant plant(FakeData& d, const std::vector<double>& noise) {
  MujocoPlant p;
  p.model = &d, p.data = &d, p.nv = kDof, p.timestep = 1e-3, p.substeps = 1, p.tool_site = 0, p.hand_body = 1;
  p.force_adr = 0, p.torque_adr = 3, p.qpos = d.qpos.data(), p.qvel = d.qvel.data(), p.qacc = d.qacc.data();
  p.ctrl = d.ctrl.data(), p.xfrc_applied = d.xfrc_applied.data(), p.sensordata = d.sensordata.data();
  p.site_xpos = d.site_xpos.data(), p.site_xmat = d.site_xmat.data(), p.xipos = d.xipos.data();
  p.actuator_force = d.actuator_force.data(), p.noise = noise.data();
  p.noise_rows = static_cast<long>(noise.size() / 6);
  p.dof_frictionloss = d.frictionloss.data(), p.dof_solref = d.solref.data(), p.dof_solimp = d.solimp.data();
  p.brakes_engaged.assign(static_cast<size_t>(MujocoPlant::kBrakeRow * kDof), 1.0);
  return p;
}

}  // namespace

int main(int, char** argv) {
  const ArmModel arm = load_arm_model(argv[1]);
  const ArmModel elbow(arm.links(), 3, Pose{}, arm.gravity_W());
  const ArmModel wrist(arm.links(), 5, Pose{}, arm.gravity_W());
  const SwivelGeometry g(arm, elbow, wrist);
  const VectorXq q0 = VectorXq::Constant(kDof, 0.2);
  MujocoFunctions mj;
  mj.forward = nothing, mj.forward_skip = nothing_skip, mj.jac_site = jac_site, mj.integrate = euler;
  std::vector<double> noise(6 * (kTicks + 1), 0.0), zeros(kTicks, 0.0), swivels;
  SwivelData sd(g);
  swivels.assign(kTicks, swivel(g, sd, q0));
  WristSensor sensor;
  sensor.hand_mass = 0.3;
  long allocations = 0;
  bool rows = true;
  for (const bool wave : {false, true}) {
    FakeData dm, ds;
    for (int i = 0; i < kDof; ++i) {
      const size_t k = static_cast<size_t>(i);
      dm.qpos[k] = ds.qpos[k] = q0[i], dm.qvel[k] = 0.01, ds.qvel[k] = -0.01;
    }
    SensorSettings ss;
    ss.dof = kDof, ss.delay_ticks = 1;
    SensorModel sm(ss), sl(ss);
    sm.reset(q0, q0 * 0.0), sl.reset(q0, q0 * 0.0);
    MujocoRollout master(mj, plant(dm, noise), sm, 0.0), slave(mj, plant(ds, noise), sl, 0.0);
    // The sides: a rendering, reflecting master and a following slave, TDPA or waves.
    ImpedanceController controller(arm, Redundancy::kJointPd, 2);
    controller.set_wrist_sensor(sensor);
    controller.set_disturbance_observer(50.0, 1e-3, 1);
    PassivityPort pv(1e-3), pw(1e-3), sv(1e-3), sw(1e-3);
    PassiveReference reference(1e-3);
    WaveSide wave_m(1e-3, 60.0, 1.0, true, 2.0, 0.003), wave_s(1e-3, 60.0, 1.0, true, 2.0, 0.003);
    BilateralSideSettings settings;
    settings.reflects = true, settings.friction = VectorXq::Constant(kDof, 0.1);
    settings.wave_K = Eigen::Vector2d(1500.0, 10.0), settings.wave_B = Eigen::Vector2d(67.0, 1.0);
    const BilateralMethod mm = wave ? BilateralMethod{nullptr, nullptr, nullptr, &wave_m} : BilateralMethod{&pv, &pw};
    const BilateralMethod ms =
        wave ? BilateralMethod{nullptr, nullptr, nullptr, &wave_s} : BilateralMethod{&sv, &sw, &reference, nullptr};
    BilateralSide master_side(arm, sensor, nullptr, settings, mm), slave_side(arm, sensor, &controller, settings, ms);
    // The operator: the same arm, its hand at the handle, at the start's swivel.
    OperatorSettings os;
    os.K = 744.0, os.B = 20.7, os.K_rot = 5.7, os.B_rot = 0.16, os.gravity = arm.gravity_W();
    OperatorState state;
    ArmData de(elbow);
    forward_kinematics(elbow, de, q0);
    state.tick = 0, state.sampled_at = 0.0;  // as after observe(0)
    state.q = q0, state.X_site = {de.X_WT, de.X_WT, de.X_WT};
    SimulatedOperator op(g, elbow, os, {zeros.data(), zeros.data(), swivels.data(), kTicks, noise.data(), kTicks + 1},
                         state);
    // The slave's teleop tick and the network.
    SwivelEstimator estimator(g);
    SwivelMapping mapping(g, 2);
    TeleopSettings ts;
    ArmData da(arm);
    forward_kinematics(arm, da, q0);
    ts.X_start = da.X_WT, ts.yaw_start = q0[2];
    TeleopTick teleop(ts, estimator, &mapping);
    ChannelSettings cs;
    cs.delay = 0.05, cs.jitter = 0.015, cs.loss = 0.1;
    Channel to_slave(cs), to_master(cs);
    // Each side supervised (limits wide enough for the stand-in plants' drift).
    SafetyLimits limits = default_safety_limits(arm);
    limits.torque_rate_max = 1e6;
    SafetySupervisor master_supervisor(arm, limits, 1e-3), slave_supervisor(arm, limits, 1e-3);
    ControlTick master_tick(master_supervisor), slave_tick(slave_supervisor);
    const BilateralParts parts{&master,      &slave,      &master_side, &slave_side, &master_tick,      &slave_tick,
                               &op,          &teleop,     &g,           &to_slave,   &to_master,        da.X_WT,
                               ds.cfrc_ext.data(), 1};
    std::vector<double> xyz(3 * kTicks * 5, NAN), one(kTicks * 3, NAN);
    const BilateralOutputs out{&xyz[0],           &xyz[3 * kTicks], &xyz[6 * kTicks], &xyz[9 * kTicks],
                               &xyz[12 * kTicks], &one[0],          &one[kTicks],     &one[2 * kTicks]};
    const long before = telesar_bench::allocations();
    rows = rows && run_bilateral(parts, kTicks, out) == kTicks;
    allocations += telesar_bench::allocations() - before;
    rows = rows && master_supervisor.state() == SafetyState::kRunning && slave_supervisor.state() == SafetyState::kRunning;
    for (const double v : xyz) rows = rows && std::isfinite(v);
    for (const double v : one) rows = rows && std::isfinite(v);
  }
  std::printf("allocations=%ld rows=%d\n", allocations, rows ? 1 : 0);
  return 0;
}
