// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <concepts>
#include <cstddef>

#include <Eigen/Core>
#include <handpose/cloud/concept.hpp>

namespace handpose {

/// A view of interleaved points in a raw buffer: xyz, xyzw, or xyz followed by any padding
/// (a depth camera's float4 output, a ROS PointCloud2 with float fields at offset 0).
/// Does not own the buffer, which must outlive every use of the view.
template <std::floating_point S>
struct StridedPoints {
  const S* data = nullptr;
  std::size_t count = 0;
  std::size_t stride = 3;  ///< distance between consecutive points, in scalars (>= 3)
};

template <std::floating_point S>
struct CloudTraits<StridedPoints<S>> {
  using scalar = S;
  static std::size_t size(const StridedPoints<S>& v) { return v.count; }
  static auto point(const StridedPoints<S>& v, std::size_t i) {
    return Eigen::Map<const Eigen::Matrix<S, 3, 1>>(v.data + i * v.stride);
  }
};

}  // namespace handpose
