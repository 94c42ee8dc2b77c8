// The Python SwivelGeometry's C++ object (bind_teleop.cpp binds it; the bilateral loop's
// binding takes it too).
#pragma once

#include <pybind11/pybind11.h>

#include "convert.hpp"
#include "telesar/swivel.hpp"

namespace telesar::py_convert {

// A swivel geometry with its own workspace: what one Python object owns.
struct Geometry {
  SwivelGeometry g;
  SwivelData d;
  explicit Geometry(const SwivelGeometry& geometry) : g(geometry), d(g) {}
  VectorXq q(const pybind11::handle& obj, const char* name = "q") const { return vector<VectorXq>(obj, g.dof(), name); }
};

}  // namespace telesar::py_convert
