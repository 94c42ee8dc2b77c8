// telesar_bench: the control tick and its parts timed in C++, no Python.
//
//   telesar_bench MODEL [--repeat N] [--warmup N] [--seed S] [--pd-joint I] [--case NAME] [--json]
//
// MODEL is an arm file (`telesar model export`, see telesar/model_io.hpp). The
// states are seeded random: q uniform within the joint limits, qd in +-1 rad/s,
// a wrench of up to 20 N / 2 N m, the target 2 cm / 0.05 rad from the tool.
// Built with TELESAR_WITH_PINOCCHIO, it also times the same tick composed from
// Pinocchio (pinocchio_tick.hpp) and checks both give the same torques.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "harness.hpp"
#include "telesar/crba.hpp"
#include "telesar/damped_inverse.hpp"
#include "telesar/impedance.hpp"
#include "telesar/jacobian.hpp"
#include "telesar/kinematics.hpp"
#include "telesar/model_io.hpp"
#include "telesar/rnea.hpp"
#include "telesar/safety.hpp"
#ifdef TELESAR_WITH_PINOCCHIO
#include "pinocchio_tick.hpp"
#endif

using namespace telesar;
using telesar_bench::Stats;

namespace {

constexpr int kStates = 1024;  // distinct random states, cycled through

struct State {
  VectorXq q, qd, qdd;
  Vector6d F_ext_WT;
  Matrix6Xq J6;  // the first six columns of J_WT(q)
  ImpedanceTarget target;
};

struct Options {
  std::string model;
  long repeat = 200000, warmup = 20000;
  unsigned long seed = 0;
  int pd_joint = 2;
  bool json = false;
  std::string only;  // --case NAME: run this case alone (for profilers)
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--json") o.json = true;
    else if (a == "--repeat" && has_value) o.repeat = std::atol(argv[++i]);
    else if (a == "--warmup" && has_value) o.warmup = std::atol(argv[++i]);
    else if (a == "--seed" && has_value) o.seed = std::strtoul(argv[++i], nullptr, 10);
    else if (a == "--pd-joint" && has_value) o.pd_joint = std::atoi(argv[++i]);
    else if (a == "--case" && has_value) o.only = argv[++i];
    else if (o.model.empty() && a[0] != '-') o.model = a;
    else throw std::invalid_argument("unknown argument '" + a + "'");
  }
  if (o.model.empty()) throw std::invalid_argument("usage: telesar_bench MODEL [--repeat N] [--json]");
  if (o.repeat < 10000 || o.warmup < 0) throw std::invalid_argument("--repeat must be >= 10000, --warmup >= 0");
  return o;
}

std::vector<State> random_states(const ArmModel& model, unsigned long seed) {
  telesar_bench::Random rng(seed);
  ArmData data(model);
  std::vector<State> states(kStates);
  const int n = model.dof();
  for (State& s : states) {
    s.q.resize(n), s.qd.resize(n), s.qdd.resize(n);
    for (int i = 0; i < n; ++i) {
      const Link& l = model.link(i);
      s.q[i] = rng.uniform(std::max(l.q_min, -M_PI), std::min(l.q_max, M_PI));
      s.qd[i] = rng.uniform(-1.0, 1.0);
      s.qdd[i] = rng.uniform(-5.0, 5.0);
    }
    for (int k = 0; k < 6; ++k) s.F_ext_WT[k] = k < 3 ? rng.uniform(-20, 20) : rng.uniform(-2, 2);
    forward_kinematics(model, data, s.q);
    tool_jacobian(model, data);
    s.J6 = data.J_WT.leftCols(6);
    s.target.X_WT0 = data.X_WT;
    for (int k = 0; k < 3; ++k) s.target.X_WT0.p[k] += rng.uniform(-0.02, 0.02);
    const Vector3d w(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    s.target.X_WT0.R = Eigen::AngleAxisd(0.05, w.normalized()).toRotationMatrix() * data.X_WT.R;
    s.target.q_joint0 = rng.uniform(-0.1, 0.1);
  }
  return states;
}

void print_json(const Options& o, const ArmModel& model, double overhead, const std::vector<Stats>& all,
                double checksum, double max_torque_difference) {
  std::printf("{\n  \"model\": \"%s\",\n  \"dof\": %d,\n  \"repeat\": %ld,\n  \"warmup\": %ld,\n", o.model.c_str(),
              model.dof(), o.repeat, o.warmup);
  std::printf("  \"clock_overhead_ns\": %.3f,\n  \"checksum\": %.17g,\n", overhead, checksum);
  if (max_torque_difference >= 0)
    std::printf("  \"max_torque_difference_vs_pinocchio\": %.3e,\n", max_torque_difference);
  std::printf("  \"cases\": {\n");
  for (size_t i = 0; i < all.size(); ++i) {
    const Stats& s = all[i];
    std::printf(
        "    \"%s\": {\"median_ns\": %.2f, \"p999_ns\": %.2f, \"p999_worst_round_ns\": %.2f, "
        "\"mean_ns\": %.2f, \"min_ns\": %.2f, \"calls\": %ld, \"allocations_per_call\": %.6g}%s\n",
        s.name.c_str(), s.median_ns, s.p999_ns, s.p999_worst_round_ns, s.mean_ns, s.min_ns, s.calls,
        s.allocations_per_call, i + 1 < all.size() ? "," : "");
  }
  std::printf("  }\n}\n");
}

void print_table(const Options& o, const ArmModel& model, double overhead, const std::vector<Stats>& all) {
  std::printf(
      "%s: %d dof, %ld calls per case in %d rounds, the round with the lowest p99.9 shown\n"
      "(clock overhead %.1f ns subtracted)\n",
      o.model.c_str(), model.dof(), o.repeat, telesar_bench::kRounds, overhead);
  std::printf("%-26s %10s %10s %12s %10s %7s\n", "case", "median ns", "p99.9 ns", "worst p99.9", "mean ns", "allocs");
  for (const Stats& s : all)
    std::printf("%-26s %10.1f %10.1f %12.1f %10.1f %7.3g\n", s.name.c_str(), s.median_ns, s.p999_ns,
                s.p999_worst_round_ns, s.mean_ns, s.allocations_per_call);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options o = parse(argc, argv);
    const ArmModel model = load_arm_model(o.model);
    if (o.pd_joint < 0 || o.pd_joint >= model.dof()) throw std::invalid_argument("--pd-joint out of range");
    const std::vector<State> states = random_states(model, o.seed);
    auto at = [&](long k) -> const State& { return states[static_cast<size_t>(k % kStates)]; };

    // Set-up: the one place that allocates.
    ArmData data(model);
    ImpedanceController pd(model, Redundancy::kJointPd, o.pd_joint);
    ImpedanceController pinv(model, Redundancy::kPseudoInverse, -1);
    SafetySupervisor supervisor(model, default_safety_limits(model), 1e-3);
    DampedInverse inverse(0.02, 0.05);
    volatile double sink = 0.0;
    double checksum = 0.0;
    telesar_bench::pin_to_current_cpu();
    const double overhead = telesar_bench::clock_overhead_ns();
    telesar_bench::Suite suite(o.warmup, o.repeat, overhead);
    auto run = [&](const char* name, auto f) {
      if (o.only.empty() || o.only == name) suite.add(name, f);
    };

    // The whole tick: impedance step (FK, J, Jdot qd, law, 6x6 solve, RNEA with F_ext) + safety checks.
    auto tick = [&](const State& s) {
      const VectorXq& tau = pd.step(s.q, s.qd, s.F_ext_WT, s.target).tau;
      sink = supervisor.check(s.q, s.qd, tau, s.F_ext_WT, 0u, 0, 0)[0];
      if (supervisor.latched()) supervisor.reset();
    };
    run("tick", [&](long k) { tick(at(k)); });
    // One state again and again, as a loop at rest sees it (iterative estimates settle there).
    run("tick_at_rest", [&](long) { tick(at(0)); });
    run("impedance_step", [&](long k) {
      const State& s = at(k);
      sink = pd.step(s.q, s.qd, s.F_ext_WT, s.target).tau[0];
    });
    run("impedance_step_pinv", [&](long k) {
      const State& s = at(k);
      sink = pinv.step(s.q, s.qd, s.F_ext_WT, s.target).tau[0];
    });
    run("safety_check", [&](long k) {
      const State& s = at(k);
      sink = supervisor.check(s.q, s.qd, pd.last().tau, s.F_ext_WT, 0u, 0, 0)[0];
      if (supervisor.latched()) supervisor.reset();
    });
    // The parts on their own (J, Jdot qd and RNEA on whatever kinematics the workspace holds).
    run("forward_kinematics", [&](long k) {
      forward_kinematics(model, data, at(k).q);
      sink = data.X_WT.p[0];
    });
    run("jacobian", [&](long) {
      tool_jacobian(model, data);
      sink = data.J_WT(0, 0);
    });
    run("jdot_qd", [&](long k) {
      tool_jacobian_dot_qdot(model, data, at(k).qd);
      sink = data.Jdot_qd_WT[0];
    });
    run("rnea_from_kinematics", [&](long k) {
      const State& s = at(k);
      rnea_from_kinematics(model, data, s.qd, s.qdd, s.F_ext_WT);
      sink = data.tau[0];
    });
    run("rnea", [&](long k) {
      const State& s = at(k);
      rnea(model, data, s.q, s.qd, s.qdd, s.F_ext_WT);
      sink = data.tau[0];
    });
    run("damped_solve_6x6", [&](long k) { sink = inverse.solve(at(k).J6, at(k).F_ext_WT)[0]; });
    run("mass_matrix", [&](long k) {
      crba(model, data, at(k).q);
      sink = data.M(0, 0);
    });
    for (long k = 0; k < kStates; ++k) checksum += pd.step(at(k).q, at(k).qd, at(k).F_ext_WT, at(k).target).tau.sum();
    double max_difference = -1.0;
#ifdef TELESAR_WITH_PINOCCHIO
    // Same torques as ours wherever ours is undamped (the composed tick has no damped inverse).
    telesar_bench::PinocchioTick reference(model, o.pd_joint);
    max_difference = 0.0;
    for (long k = 0; k < kStates; ++k) {
      const State& s = at(k);
      const ImpedanceStep& ours = pd.step(s.q, s.qd, s.F_ext_WT, s.target);
      if (ours.damping > 0.0) continue;
      const double scale = std::max(1.0, ours.tau_request.cwiseAbs().maxCoeff());
      const double difference =
          (reference.tau(s.q, s.qd, s.F_ext_WT, s.target, pd) - ours.tau_request).cwiseAbs().maxCoeff();
      max_difference = std::max(max_difference, difference / scale);
    }
    run("pinocchio_composed_tick", [&](long k) {
      const State& s = at(k);
      sink = reference.tau(s.q, s.qd, s.F_ext_WT, s.target, pd)[0];
    });
    run("pinocchio_rnea", [&](long k) {
      const State& s = at(k);
      sink = reference.rnea(s.q, s.qd, s.qdd)[0];
    });
#endif
    const std::vector<Stats> all = suite.run();
    (void)sink;
    if (o.json) print_json(o, model, overhead, all, checksum, max_difference);
    else print_table(o, model, overhead, all);
    return 0;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "telesar_bench: %s\n", error.what());
    return 2;
  }
}
