// The teleop tick (telesar/teleop.hpp) with both mappings over 2000 ticks: operator new counted
// (tests/test_teleop.py runs it on the bundled arm's model file).
#include <cstdio>
#include "../../cpp/bench/count_allocations.hpp"
#include "telesar/kinematics.hpp"
#include "telesar/model_io.hpp"
#include "telesar/teleop.hpp"
using namespace telesar;
int main(int, char** argv) {
  const ArmModel hand = load_arm_model(argv[1]);
  const ArmModel elbow(hand.links(), 3, Pose{}, hand.gravity_W());
  const ArmModel wrist(hand.links(), 5, Pose{}, hand.gravity_W());
  const SwivelGeometry g(hand, elbow, wrist);
  SwivelEstimator estimator(g);
  SwivelMapping mapping(g, 2);
  PaperMapping paper(g, 2, VectorXq::Constant(7, 0.2));
  TeleopSettings s;
  VectorXq q = VectorXq::Constant(7, 0.2);
  ArmData d(hand);
  forward_kinematics(hand, d, q);
  s.X_start = d.X_WT;
  TeleopTick tick(s, estimator, &mapping), tick_paper(s, estimator, &paper);
  Pose X_M = s.X_start;
  tick.tick(0.0, X_M, Vector3d(0.3, -0.2, 9.7), q);  // warm-up
  const long before = telesar_bench::allocations();
  double sum = 0.0;
  for (int k = 1; k < 2000; ++k) {
    X_M.p[0] = s.X_start.p[0] + 0.05 * k / 2000.0;  // the master moving away
    sum += tick.tick(1e-3 * k, X_M, Vector3d(0.3, -0.2, 9.7), q).target.q_joint0;
    sum += tick_paper.tick(1e-3 * k, X_M, Vector3d(0.3, -0.2, 9.7), q).target.q_joint0;
  }
  std::printf("allocations=%ld finite=%d\n", telesar_bench::allocations() - before, sum == sum);
  return 0;
}
