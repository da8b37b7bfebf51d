// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <concepts>
#include <cstddef>
#include <ranges>
#include <type_traits>
#include <utility>

#include <Eigen/Core>
#include <handpose/cloud/concept.hpp>
#include <handpose/cloud/eigen.hpp>

namespace handpose {

/// A struct with public floating-point members x, y, z of one type (pcl::PointXYZ,
/// pcl::PointXYZRGBA, Open3D-free structs of your own, padded or not).
template <class P>
concept xyz_struct = requires(const P& p) {
  requires std::floating_point<std::remove_cvref_t<decltype(p.x)>>;
  requires std::same_as<decltype(p.x), decltype(p.y)>;
  requires std::same_as<decltype(p.x), decltype(p.z)>;
};

/// Any random-access, sized range of xyz structs: std::vector<MyPoint>, std::array,
/// std::span, and pcl::PointCloud<pcl::PointXYZ> itself (it has begin/end/size). Zero-copy.
template <class R>
requires std::ranges::random_access_range<const R> && std::ranges::sized_range<const R> &&
    xyz_struct<std::ranges::range_value_t<R>> &&(!eigen_dense<R>)struct CloudTraits<R> {
  using scalar = std::remove_cvref_t<decltype(std::declval<std::ranges::range_value_t<R>>().x)>;
  static std::size_t size(const R& r) { return static_cast<std::size_t>(std::ranges::size(r)); }
  static Eigen::Matrix<scalar, 3, 1> point(const R& r, std::size_t i) {
    const auto& p = std::ranges::begin(r)[static_cast<std::ranges::range_difference_t<const R>>(i)];
    return {p.x, p.y, p.z};
  }
};

}  // namespace handpose
