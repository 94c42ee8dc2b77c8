// Counts heap allocations made by the core's algorithms after set-up: must be 0.
// Built and run by tests/test_core_no_alloc.py.
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>

#include "telesar/crba.hpp"
#include "telesar/jacobian.hpp"
#include "telesar/kinematics.hpp"
#include "telesar/rnea.hpp"

static std::atomic<long> g_allocations{0};

void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, std::align_val_t align) {
  ++g_allocations;
  const std::size_t a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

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

  // The algorithms, many times: no allocation allowed.
  const long before = g_allocations.load();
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
  }
  const long allocations = g_allocations.load() - before;
  std::printf("allocations=%ld checksum=%.6f\n", allocations, checksum);
  return allocations == 0 ? 0 : 1;
}
