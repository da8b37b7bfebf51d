// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// NumPy arrays as the library's point clouds, poses and index lists, and the library's results
// as NumPy arrays: the conversions every binding shares.
#include <cstdint>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <handpose/cloud/strided_points.hpp>
#include <handpose/core/status.hpp>

namespace handpose::python {

namespace py = pybind11;

using View = std::variant<StridedPoints<float>, StridedPoints<double>>;

/// An (N, 3) float32 or float64 array seen as points, without a copy when each point's three
/// coordinates are adjacent (C order, or rows taken with a step); else a C-ordered copy, kept.
struct Points {
  py::array array;  ///< what the view reads (the caller's array, or the copy)
  View view;
  [[nodiscard]] std::size_t size() const {
    return std::visit([](const auto& v) { return v.count; }, view);
  }
};

template <class S>
StridedPoints<S> strided(const py::array& a) {
  const auto item = static_cast<py::ssize_t>(sizeof(S));
  return {static_cast<const S*>(a.data()), static_cast<std::size_t>(a.shape(0)),
          static_cast<std::size_t>(a.strides(0) / item)};
}

/// `obj` as points: an (N, 3) or organised (H, W, 3) float32 / float64 array.
/// @throws py::type_error (not an array, another dtype), py::value_error (another shape),
///         both naming the argument `name`
inline Points points_of(const py::handle& obj, const char* name) {
  if (!py::isinstance<py::array>(obj))
    throw py::type_error(std::string(name) + ": expected a NumPy array of shape (N, 3)");
  py::array a = py::reinterpret_borrow<py::array>(obj);
  const bool f32 = a.dtype().is(py::dtype::of<float>());
  const bool f64 = a.dtype().is(py::dtype::of<double>());
  if (!f32 && !f64)
    throw py::type_error(std::string(name) + ": dtype must be float32 or float64, not " +
                         std::string(py::str(a.dtype())));
  if (a.ndim() == 3 && a.shape(2) == 3)  // an organised cloud: its pixels in order
    a = a.attr("reshape")(-1, 3).cast<py::array>();
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw py::value_error(std::string(name) + ": expected shape (N, 3) or (H, W, 3), got " +
                          std::string(py::str(a.attr("shape"))));
  const py::ssize_t item = a.itemsize();
  const bool in_place =
      a.strides(1) == item && a.strides(0) >= 3 * item && a.strides(0) % item == 0;
  if (!in_place || a.shape(0) == 0)
    a = py::array::ensure(a, py::array::c_style | py::array::forcecast);
  if (f32)
    return {a, strided<float>(a)};
  return {a, strided<double>(a)};
}

/// Calls f(view) with the points' view of its own type.
template <class F>
decltype(auto) visit(const Points& p, F&& f) {
  return std::visit(std::forward<F>(f), p.view);
}

/// Point indices: a 1-D integer array (or sequence), each in [0, count).
/// @throws py::type_error, py::value_error naming `name`
inline std::vector<std::uint32_t> indices_of(const py::handle& obj, std::size_t count,
                                             const char* name) {
  const auto a = py::array::ensure(obj);
  if (!a || a.ndim() != 1)
    throw py::value_error(std::string(name) + ": expected a 1-D array of point indices");
  if (a.size() > 0 && a.dtype().kind() != 'i' && a.dtype().kind() != 'u')
    throw py::type_error(std::string(name) + ": dtype must be an integer type, not " +
                         std::string(py::str(a.dtype())));
  const auto as64 = py::array_t<std::int64_t, py::array::forcecast>::ensure(a);
  std::vector<std::uint32_t> out(static_cast<std::size_t>(as64.size()));
  const auto v = as64.unchecked<1>();
  for (py::ssize_t k = 0; k < v.shape(0); ++k) {
    if (v(k) < 0 || static_cast<std::uint64_t>(v(k)) >= count)
      throw py::value_error(std::string(name) + ": index " + std::to_string(v(k)) +
                            " is not a point (there are " + std::to_string(count) + ")");
    out[static_cast<std::size_t>(k)] = static_cast<std::uint32_t>(v(k));
  }
  return out;
}

/// A (4, 4) float64 array of a pose (a copy).
inline py::array_t<double> matrix_of(const Eigen::Isometry3d& T) {
  py::array_t<double> out({4, 4});
  auto m = out.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      m(r, c) = T.matrix()(r, c);
  return out;
}

/// A pose from a (4, 4) array; None is the identity.
/// @throws py::value_error naming `name` for another shape or a value that is not finite
inline Eigen::Isometry3d pose_of(const py::object& obj, const char* name) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (obj.is_none())
    return T;
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    throw py::value_error(std::string(name) + ": expected a (4, 4) pose");
  auto m = a.unchecked<2>();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      T.matrix()(r, c) = m(r, c);
  if (!T.matrix().allFinite())
    throw py::value_error(std::string(name) + ": the pose has a value that is not finite");
  return T;
}

/// `a`, marked read-only: a view of a result must not write into the C++ object holding it.
inline py::array read_only(py::array a) {
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

/// A read-only NumPy view of `values`, which `owner` (the Python object holding them) keeps
/// alive: results are read without a copy.
template <class T>
py::array view_of(const std::vector<T>& values, const py::handle& owner) {
  return read_only(py::array(py::dtype::of<T>(), {static_cast<py::ssize_t>(values.size())}, {},
                             values.data(), owner));
}

/// A read-only (N, 3) view of 3-vectors held in one block (std::vector or std::array of
/// Eigen::Vector3f / Vector3d), kept alive by `owner`.
template <class V>
py::array rows_of(std::span<const V> values, const py::handle& owner) {
  using S = typename V::Scalar;
  static_assert(sizeof(V) == 3 * sizeof(S), "3-vectors without padding");
  return read_only(py::array(py::dtype::of<S>(),
                             {static_cast<py::ssize_t>(values.size()), py::ssize_t{3}}, {},
                             values.empty() ? nullptr : values.front().data(), owner));
}

/// A new (N, 3) float32 array of points.
inline py::array_t<float> array_of(std::span<const Eigen::Vector3f> points) {
  py::array_t<float> a({static_cast<py::ssize_t>(points.size()), py::ssize_t{3}});
  float* out = a.mutable_data();
  for (std::size_t i = 0; i < points.size(); ++i)
    for (int c = 0; c < 3; ++c)
      out[3 * i + static_cast<std::size_t>(c)] = points[i][c];
  return a;
}

[[nodiscard]] inline std::string status_of(Status s) {
  return std::string(to_string(s));
}

}  // namespace handpose::python
