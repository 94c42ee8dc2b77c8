// numpy <-> Eigen at the Python boundary: shape and finiteness checks with
// messages that name the argument, and row-major outputs.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cmath>
#include <string>

#include "integer.hpp"
#include "telesar/types.hpp"

namespace telesar::py_convert {

namespace py = pybind11;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// Refuses arrays whose dtype is not a real number (complex, str, bytes, datetime64,
// timedelta64, structured, object): TypeError naming the argument and the dtype.
inline void check_real_dtype(const py::array& a, const char* name) {
  const char kind = a.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u' && kind != 'b')
    throw py::type_error(std::string(name) + " must be an array of real numbers (float, int or bool), got dtype " +
                         py::str(a.dtype()).cast<std::string>());
}

// Refuses a numpy.ma.MaskedArray with any masked entry (ValueError); an unmasked one
// is read as its data. Plain ndarrays (the common case) are not looked at.
inline void check_unmasked(const py::handle& obj, const char* name) {
  if (!py::isinstance<py::array>(obj) || Py_TYPE(obj.ptr()) == py::detail::npy_api::get().PyArray_Type_) return;
  if (!py::hasattr(obj, "mask")) return;
  const py::array mask = py::array::ensure(obj.attr("mask"));
  if (!mask) return;
  const py::array flags = py::array::ensure(mask.attr("any")());
  if (flags && py::bool_(flags.attr("item")()))
    throw py::value_error(std::string(name) + " has masked entries; pass a plain array (e.g. a.filled(value))");
}

// Converts obj to a C-contiguous float64 array: TypeError for a dtype that is not a
// real number, ValueError for None, masked entries or what numpy cannot convert.
inline Array as_array(const py::handle& obj, const char* name) {
  if (obj.is_none()) throw py::value_error(std::string(name) + " must be an array of floats, got None");
  check_unmasked(obj, name);
  // A C-contiguous float64 ndarray is used as it is (no conversion call).
  if (Array::check_(obj)) return py::reinterpret_borrow<Array>(obj);
  // numpy's own dtype first (a str or complex must not be cast to float), then float64.
  const py::array any = py::array::ensure(obj);
  if (!any) throw py::value_error(std::string(name) + " must be an array of floats");
  check_real_dtype(any, name);
  Array a = Array::ensure(any);
  if (!a) throw py::value_error(std::string(name) + " must be an array of floats");
  return a;
}

inline std::string shape_str(const Array& a) {
  std::string s = "(";
  for (py::ssize_t k = 0; k < a.ndim(); ++k) s += (k ? ", " : "") + std::to_string(a.shape(k));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// Raises ValueError naming the first non-finite entry.
inline void check_finite(const Array& a, const char* name) {
  const double* d = a.data();
  for (py::ssize_t k = 0; k < a.size(); ++k)
    if (!std::isfinite(d[k]))
      throw py::value_error(std::string(name) + " must be finite, got " + std::to_string(d[k]) + " at flat index " +
                            std::to_string(k));
}

// A vector of exactly n entries, shape (n,); finite unless allow_nonfinite.
template <typename Vec>
Vec vector(const py::handle& obj, int n, const char* name, bool allow_nonfinite = false) {
  const Array a = as_array(obj, name);
  if (a.ndim() != 1 || a.shape(0) != n)
    throw py::value_error(std::string(name) + " must have shape (" + std::to_string(n) + ",), got " + shape_str(a));
  if (!allow_nonfinite) check_finite(a, name);
  Vec v(n);
  const double* d = a.data();
  for (int k = 0; k < n; ++k) v[k] = d[k];
  return v;
}

// A finite matrix of shape (rows, cols), read row-major.
template <typename Mat>
Mat matrix(const py::handle& obj, int rows, int cols, const char* name) {
  const Array a = as_array(obj, name);
  if (a.ndim() != 2 || a.shape(0) != rows || a.shape(1) != cols)
    throw py::value_error(std::string(name) + " must have shape (" + std::to_string(rows) + ", " +
                          std::to_string(cols) + "), got " + shape_str(a));
  check_finite(a, name);
  Mat m(rows, cols);
  const double* d = a.data();
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) m(r, c) = d[r * cols + c];
  return m;
}

// A real number from a Python int/float or a shape () array (non-finite allowed: the
// caller validates values): ValueError "name must be a number, got shape (...)" for
// arrays of other shapes, TypeError for a str, bytes or other non-number.
inline double scalar(const py::handle& obj, const char* name) {
  if (PyFloat_Check(obj.ptr()) || PyLong_Check(obj.ptr())) {
    const double v = PyFloat_AsDouble(obj.ptr());
    if (v == -1.0 && PyErr_Occurred()) {
      PyErr_Clear();
      throw py::value_error(std::string(name) + " is too large for a float");
    }
    return v;
  }
  if (obj.is_none() || PyUnicode_Check(obj.ptr()) || PyBytes_Check(obj.ptr()))
    throw py::type_error(std::string(name) + " must be a number, got " +
                         py::str(py::type::handle_of(obj).attr("__name__")).cast<std::string>());
  const Array a = as_array(obj, name);
  if (a.ndim() != 0) throw py::value_error(std::string(name) + " must be a number, got shape " + shape_str(a));
  return a.data()[0];
}

// Copies an Eigen vector into a new (n,) array.
template <typename Vec>
py::array_t<double> to_numpy(const Vec& v) {
  py::array_t<double> out(static_cast<py::ssize_t>(v.size()));
  double* d = out.mutable_data();
  for (Eigen::Index k = 0; k < v.size(); ++k) d[k] = v[k];
  return out;
}

// Copies an Eigen matrix into a new row-major (rows, cols) array.
template <typename Mat>
py::array_t<double> to_numpy_2d(const Mat& m) {
  py::array_t<double> out({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
  double* d = out.mutable_data();
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) d[r * m.cols() + c] = m(r, c);
  return out;
}

// Homogeneous 4x4 matrix of a pose.
inline Eigen::Matrix4d homogeneous(const Pose& X) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = X.R;
  T.topRightCorner<3, 1>() = X.p;
  return T;
}

// Pose from a finite 4x4 homogeneous matrix (the last row is checked).
inline Pose pose(const py::handle& obj, const char* name) {
  const Eigen::Matrix4d T = matrix<Eigen::Matrix4d>(obj, 4, 4, name);
  if ((T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-12)
    throw py::value_error(std::string(name) + " must be homogeneous: last row (0, 0, 0, 1)");
  return {T.topLeftCorner<3, 3>(), T.topRightCorner<3, 1>()};
}

}  // namespace telesar::py_convert
