// The Python-side arm: a model with its own workspace.
#pragma once

#include <pybind11/pybind11.h>

#include <utility>
#include <vector>

#include "convert.hpp"
#include "telesar/model.hpp"

namespace telesar::py_convert {

// A model with its own workspace: what one Python ArmModel object owns (the C++
// ArmModel holds the constants only; Python never sees an ArmData alone).
struct Arm {
  ArmModel model;
  ArmData data;
  Arm(std::vector<Link> links, int tool_link, const py::handle& X_BT, const py::handle& gravity)
      : model(std::move(links), tool_link, pose(X_BT, "X_BT"), vector<Vector3d>(gravity, 3, "gravity")), data(model) {}

  VectorXq q(const py::handle& obj, const char* name = "q") const { return vector<VectorXq>(obj, model.dof(), name); }

  // Per-joint attribute as a (dof,) array.
  template <typename F>
  py::array_t<double> per_joint(F get) const {
    VectorXq v(model.dof());
    for (int i = 0; i < model.dof(); ++i) v[i] = get(model.link(i));
    return to_numpy(v);
  }
};

}  // namespace telesar::py_convert
