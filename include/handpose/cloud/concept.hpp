// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <cmath>
#include <concepts>
#include <cstddef>
#include <type_traits>

#include <Eigen/Core>

namespace handpose {

/// Customisation point: specialise it for your own cloud type. A specialisation provides
///   using scalar = float or double;
///   static std::size_t size(const Cloud&);
///   static <convertible to Eigen::Matrix<scalar, 3, 1>> point(const Cloud&, std::size_t i);
/// and, for an organised cloud (a width x height grid such as a depth image, row-major),
///   static std::size_t width(const Cloud&), height(const Cloud&).
/// point() may return a value or an Eigen expression that refers into the cloud, never a
/// reference to a temporary. See README.md, "Adapting your own cloud type".
template <class Cloud>
struct CloudTraits;  // intentionally undefined

template <class Cloud>
using traits_of = CloudTraits<std::remove_cvref_t<Cloud>>;

/// A type the library can read as a sequence of 3-D points through CloudTraits.
template <class Cloud>
concept point_cloud = requires(const Cloud& c, std::size_t i) {
  typename traits_of<Cloud>::scalar;
  { traits_of<Cloud>::size(c) } -> std::convertible_to<std::size_t>;
  {
    traits_of<Cloud>::point(c, i)
    } -> std::convertible_to<Eigen::Matrix<typename traits_of<Cloud>::scalar, 3, 1>>;
}
&&std::floating_point<typename traits_of<Cloud>::scalar>;

/// A point cloud laid out as a width x height grid, row-major (index = row * width + column).
template <class Cloud>
concept organized_point_cloud = point_cloud<Cloud> && requires(const Cloud& c) {
  { traits_of<Cloud>::width(c) } -> std::convertible_to<std::size_t>;
  { traits_of<Cloud>::height(c) } -> std::convertible_to<std::size_t>;
};

template <point_cloud Cloud>
using scalar_of = typename traits_of<Cloud>::scalar;

/// Number of points (finite or not) in the cloud.
template <point_cloud Cloud>
[[nodiscard]] std::size_t point_count(const Cloud& c) {
  return static_cast<std::size_t>(traits_of<Cloud>::size(c));
}

/// Point i of the cloud, as a 3-vector (value or expression) of the cloud's scalar.
template <point_cloud Cloud>
[[nodiscard]] decltype(auto) point_at(const Cloud& c, std::size_t i) {
  return traits_of<Cloud>::point(c, i);
}

/// Point i converted to double, the precision every accumulation in the library runs in.
template <point_cloud Cloud>
[[nodiscard]] Eigen::Vector3d point3d(const Cloud& c, std::size_t i) {
  const Eigen::Matrix<scalar_of<Cloud>, 3, 1> p = point_at(c, i);
  return p.template cast<double>();
}

/// Grid width and height of an organised cloud.
template <organized_point_cloud Cloud>
[[nodiscard]] std::size_t cloud_width(const Cloud& c) {
  return static_cast<std::size_t>(traits_of<Cloud>::width(c));
}
template <organized_point_cloud Cloud>
[[nodiscard]] std::size_t cloud_height(const Cloud& c) {
  return static_cast<std::size_t>(traits_of<Cloud>::height(c));
}

/// [m] The largest coordinate magnitude of a usable point: the squared distance of two such
/// points (at most 12 times its square) stays finite even in float.
inline constexpr double max_coordinate = 5e18;

/// True when the point is usable: every coordinate finite and within +-max_coordinate. Every
/// algorithm skips the other points (Kinect holes are NaN; a coordinate past 5e18 m, in no
/// real cloud, would overflow a squared distance to infinity).
template <class Vec>
[[nodiscard]] bool is_finite_point(const Vec& p) {
  using S = std::remove_cvref_t<decltype(p[0])>;
  constexpr S bound = static_cast<S>(max_coordinate);
  return std::abs(p[0]) <= bound && std::abs(p[1]) <= bound && std::abs(p[2]) <= bound;
}

}  // namespace handpose
