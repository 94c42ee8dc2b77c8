// What Python posts to a running loop, parsed and validated the same for every loop (the CAN
// host's mailbox, the live simulation's): the impedance target and the gains. Everything is
// checked before anything is posted; ValueError / TypeError name the argument.
#pragma once

#include <pybind11/pybind11.h>

#include <cmath>
#include <string>
#include <utility>

#include "convert.hpp"
#include "telesar/impedance.hpp"
#include "telesar/so3.hpp"

namespace telesar::py_convert {

// A 3 x 3 gain from a scalar (times I) or a (3, 3) matrix.
inline Matrix3d gain(const py::handle& obj, const char* name) {
  const Array a = as_array(obj, name);
  check_finite(a, name);
  if (a.ndim() == 0) return a.data()[0] * Matrix3d::Identity();
  return matrix<Matrix3d>(obj, 3, 3, name);
}

// The target of one tick from Python arguments.
inline ImpedanceTarget target(const py::handle& X_WT0, const py::handle& V_WT0, const py::handle& A_WT0, double q_joint0,
                       double qd_joint0, const py::handle& F_WT0) {
  ImpedanceTarget t;
  if (!F_WT0.is_none()) t.F_WT0 = vector<Vector6d>(F_WT0, 6, "F_WT0");
  t.X_WT0 = pose(X_WT0, "X_WT0");
  if (!is_rotation(t.X_WT0.R)) throw py::value_error("X_WT0 must hold a rotation matrix");
  if (!V_WT0.is_none()) t.V_WT0 = vector<Vector6d>(V_WT0, 6, "V_WT0");
  if (!A_WT0.is_none()) t.A_WT0 = vector<Vector6d>(A_WT0, 6, "A_WT0");
  if (!std::isfinite(q_joint0) || !std::isfinite(qd_joint0))
    throw py::value_error("q_joint0 and qd_joint0 must be finite");
  t.q_joint0 = q_joint0;
  t.qd_joint0 = qd_joint0;
  return t;
}

// target with what is given (not None): pose X_WT0 (4, 4), twist V_WT0 (6,), acceleration
// A_WT0 (6,), q_joint0, qd_joint0. Returns true if the pose was given.
inline bool update_target(ImpedanceTarget& target, const py::object& X_WT0, const py::object& V_WT0,
                          const py::object& A_WT0, const py::object& q_joint0, const py::object& qd_joint0) {
  if (!X_WT0.is_none()) {
    const Pose X = pose(X_WT0, "X_WT0");
    if (!is_rotation(X.R)) throw py::value_error("X_WT0 must hold a rotation matrix");
    target.X_WT0 = X;
  }
  if (!V_WT0.is_none()) target.V_WT0 = vector<Vector6d>(V_WT0, 6, "V_WT0");
  if (!A_WT0.is_none()) target.A_WT0 = vector<Vector6d>(A_WT0, 6, "A_WT0");
  for (const auto& [value, field, name] : {std::make_tuple(&q_joint0, &target.q_joint0, "q_joint0"),
                                           std::make_tuple(&qd_joint0, &target.qd_joint0, "qd_joint0")}) {
    if (value->is_none()) continue;
    const double v = value->cast<double>();
    if (!std::isfinite(v)) throw py::value_error(std::string(name) + " must be finite");
    *field = v;
  }
  return !X_WT0.is_none();
}

// base with the gains given ({name: scalar or (3, 3)}), validated by validator.set_gains
// (ValueError naming the block; validator is then unchanged).
inline ImpedanceGains updated_gains(const ImpedanceGains& base, const py::dict& gains, ImpedanceController& validator) {
  ImpedanceGains g = base;
  const std::pair<const char*, Matrix3d ImpedanceGains::*> fields[] = {
      {"Md", &ImpedanceGains::Md},         {"Bd", &ImpedanceGains::Bd},         {"Kd", &ImpedanceGains::Kd},
      {"Md_rot", &ImpedanceGains::Md_rot}, {"Bd_rot", &ImpedanceGains::Bd_rot}, {"Kd_rot", &ImpedanceGains::Kd_rot}};
  for (const auto& item : gains) {
    const std::string key = py::str(item.first);
    bool known = false;
    for (const auto& [name, member] : fields)
      if (key == name) g.*member = gain(item.second, name), known = true;
    if (!known) throw py::value_error("unknown gain '" + key + "': Md, Bd, Kd, Md_rot, Bd_rot, Kd_rot");
  }
  validator.set_gains(g);  // std::invalid_argument -> ValueError naming the block
  return g;
}

}  // namespace telesar::py_convert
