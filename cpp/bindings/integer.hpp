// Python ints at the boundary: an int that does not fit the C++ type is a ValueError naming
// its value and the range, never pybind11's wall of "incompatible function arguments" (the
// built-in caster gives up on overflow and lists every overload). A float or another
// non-integer still fails to match, so overloads resolve as before.
#pragma once

#include <pybind11/pybind11.h>

#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>

namespace telesar::py_convert {

namespace py = pybind11;

// The integer of a Python int or __index__ object (numpy ints, bool) in
// [lo, hi]; false if obj is no integer; if it is one out of range, however large, ValueError
// "name must be an integer in [lo, hi], got v" (name null: "an integer argument is out of
// range: v is not in [lo, hi]").
template <typename T>
bool integer_in(const py::handle& obj, T lo, T hi, const char* name, T& out) {
  static_assert(std::is_integral_v<T>, "integer_in converts to C++ integer types");
  if (!obj || PyFloat_Check(obj.ptr())) return false;
  PyObject* index = PyNumber_Index(obj.ptr());
  if (index == nullptr) {
    PyErr_Clear();
    return false;
  }
  const py::int_ value = py::reinterpret_steal<py::int_>(index);
  if (value < py::int_(lo) || value > py::int_(hi)) {
    const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    const std::string got = py::str(value).cast<std::string>();
    if (name) throw py::value_error(std::string(name) + " must be an integer in " + range + ", got " + got);
    throw py::value_error("an integer argument is out of range: " + got + " is not in " + range);
  }
  if constexpr (std::is_signed_v<T>)
    out = static_cast<T>(PyLong_AsLongLong(value.ptr()));
  else
    out = static_cast<T>(PyLong_AsUnsignedLongLong(value.ptr()));
  return true;
}

// The integer of obj in [lo, hi] (a dict entry, a keyword): TypeError naming it if obj is no
// integer, ValueError naming it if it is one out of range.
template <typename T>
T integer(const py::handle& obj, const char* name, T lo = std::numeric_limits<T>::min(),
          T hi = std::numeric_limits<T>::max()) {
  T out{};
  if (!integer_in(obj, lo, hi, name, out))
    throw py::type_error(std::string(name) + " must be an integer, got " +
                         py::str(py::type::handle_of(obj).attr("__name__")).cast<std::string>());
  return out;
}

// An integer argument of type T: bind a lambda's parameter as Integer<int> (or Int) and use it
// as a T.
template <typename T>
struct Integer {
  T value{};
  operator T() const { return value; }
};
using Int = Integer<int>;

}  // namespace telesar::py_convert

namespace pybind11::detail {

template <typename T>
struct type_caster<telesar::py_convert::Integer<T>> {
  PYBIND11_TYPE_CASTER(telesar::py_convert::Integer<T>, const_name("int"));

  bool load(handle src, bool /*convert*/) {
    return telesar::py_convert::integer_in(src, std::numeric_limits<T>::min(), std::numeric_limits<T>::max(),
                                           nullptr, value.value);
  }

  static handle cast(const telesar::py_convert::Integer<T>& v, return_value_policy, handle) {
    return pybind11::int_(v.value).release();
  }
};

}  // namespace pybind11::detail
