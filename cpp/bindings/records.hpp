// A loop's per-tick records (a host::Ring) as numpy columns for Python: every record since the
// last call, one array per field, first axis the records. The CAN host's and the live loop's.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <type_traits>
#include <vector>

#include "telesar/host/record_ring.hpp"

namespace telesar::py_convert {

// Hidden, as pybind11's own types: it holds a py::dict.
template <typename R>
class __attribute__((visibility("hidden"))) Columns {
 public:
  // Takes every record the ring holds now.
  explicit Columns(host::Ring<R>& ring) : got_(ring.size()) { got_.resize(ring.pop(got_.data(), got_.size())); }

  // name: (records,) of get(record), a number.
  template <class Get>
  void column(const char* name, Get get) {
    using T = decltype(get(got_[0]));
    py::array_t<T> a(size());
    for (py::ssize_t k = 0; k < size(); ++k) a.mutable_data()[k] = get(got_[static_cast<size_t>(k)]);
    out_[name] = a;
  }

  // name: (records, width) of the first width entries of get(record), an array of numbers.
  template <class Get>
  void rows(const char* name, Get get, int width) {
    using T = std::decay_t<decltype(get(got_[0])[0])>;
    py::array_t<T> a({size(), static_cast<py::ssize_t>(width)});
    for (py::ssize_t k = 0; k < size(); ++k)
      for (int i = 0; i < width; ++i)
        a.mutable_data()[k * width + i] = get(got_[static_cast<size_t>(k)])[static_cast<size_t>(i)];
    out_[name] = a;
  }

  py::dict& dict() { return out_; }

 private:
  py::ssize_t size() const { return static_cast<py::ssize_t>(got_.size()); }
  std::vector<R> got_;
  py::dict out_;
};

}  // namespace telesar::py_convert
