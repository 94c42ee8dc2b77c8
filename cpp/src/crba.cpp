#include "telesar/crba.hpp"

#include <array>

#include "telesar/assert.hpp"
#include "telesar/kinematics.hpp"

namespace telesar {
namespace {

Matrix3d skew(const Vector3d& v) {
  Matrix3d S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}

// Spatial inertia of one link about the point O, mapping the twist
// [v_O; omega] to the momentum [h; L_O] (axes of W). c_O: com relative to O.
Matrix6d spatial_inertia(const Link& link, const Matrix3d& R_WB, const Vector3d& c_O) {
  const Matrix3d C = skew(c_O);
  Matrix6d I;
  I.topLeftCorner<3, 3>() = link.mass * Matrix3d::Identity();
  I.topRightCorner<3, 3>() = -link.mass * C;
  I.bottomLeftCorner<3, 3>() = link.mass * C;
  I.bottomRightCorner<3, 3>() = R_WB * link.I_com_B * R_WB.transpose() - link.mass * C * C;
  return I;
}

// Unit twist of hinge i about the point O: [(anchor - O) x axis; axis].
Vector6d joint_twist(const ArmData& data, int i, const Vector3d& p_WO) {
  Vector6d S;
  S << (data.anchor_W[i] - p_WO).cross(data.axis_W[i]), data.axis_W[i];
  return S;
}

}  // namespace

void crba(const ArmModel& model, ArmData& data, const VectorXq& q) {
  TELESAR_ASSERT_DATA(model, data);
  TELESAR_ASSERT_SIZE(q, model.dof(), "q");
  forward_kinematics(model, data, q);
  crba_from_kinematics(model, data);
}

void crba_from_kinematics(const ArmModel& model, ArmData& data) {
  TELESAR_ASSERT_DATA(model, data);
  const int n = model.dof();
  // Spatial quantities about O = the first anchor (not the world origin, far
  // from the arm, which would cost digits). Composite inertias about one
  // point simply add up the chain.
  const Vector3d p_WO = data.anchor_W[0];
  for (int i = n - 1; i >= 0; --i) {
    data.Ic_W[i] = spatial_inertia(model.link(i), data.X_WB[i].R, data.com_W[i] - p_WO);
    if (i + 1 < n) data.Ic_W[i] += data.Ic_W[i + 1];
  }
  // M_ij = S_j^T Ic_i S_i for j <= i.
  std::array<Vector6d, kMaxDof> S;
  for (int i = 0; i < n; ++i) S[i] = joint_twist(data, i, p_WO);
  for (int i = 0; i < n; ++i) {
    const Vector6d F = data.Ic_W[i] * S[i];
    for (int j = 0; j <= i; ++j) {
      data.M(j, i) = S[j].dot(F);
      data.M(i, j) = data.M(j, i);
    }
    data.M(i, i) += model.link(i).armature;
  }
}

}  // namespace telesar
