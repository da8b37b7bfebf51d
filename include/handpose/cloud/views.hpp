// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>

#include <handpose/cloud/concept.hpp>

namespace handpose {

/// An organised view of a cloud: its points read as a width x height grid, row-major (index =
/// row * width + column), the layout of a depth image. Zero-copy: keeps a pointer to the cloud,
/// which must outlive the view. Holes are non-finite points, as a Kinect delivers them.
template <point_cloud Cloud>
struct Organized {
  const Cloud* cloud = nullptr;
  std::size_t width = 0;
  std::size_t height = 0;
};

/// Views `cloud` as a width x height grid. Throws std::invalid_argument when width * height
/// differs from the number of points.
template <point_cloud Cloud>
[[nodiscard]] Organized<Cloud> organized(const Cloud& cloud, std::size_t width,
                                         std::size_t height) {
  if (width * height != point_count(cloud)) {
    throw std::invalid_argument("organized: width * height (" + std::to_string(width * height) +
                                ") must equal the number of points (" +
                                std::to_string(point_count(cloud)) + ")");
  }
  return {&cloud, width, height};
}

template <point_cloud Cloud>
struct CloudTraits<Organized<Cloud>> {
  using scalar = scalar_of<Cloud>;
  static std::size_t size(const Organized<Cloud>& o) { return o.width * o.height; }
  static decltype(auto) point(const Organized<Cloud>& o, std::size_t i) {
    return point_at(*o.cloud, i);
  }
  static std::size_t width(const Organized<Cloud>& o) { return o.width; }
  static std::size_t height(const Organized<Cloud>& o) { return o.height; }
};

/// The points of `cloud` at `indices`, in that order, without copying them (the points left
/// after background removal, one cluster, ...). Point i of the view is cloud[indices[i]].
/// Keeps a pointer to the cloud and the index span, which must outlive the view.
template <point_cloud Cloud>
struct Subset {
  const Cloud* cloud = nullptr;
  std::span<const std::uint32_t> indices;
};

/// Views cloud[indices]. Throws std::invalid_argument when an index is out of range.
template <point_cloud Cloud>
[[nodiscard]] Subset<Cloud> subset(const Cloud& cloud, std::span<const std::uint32_t> indices) {
  const std::size_t n = point_count(cloud);
  for (const std::uint32_t i : indices) {
    if (i >= n) {
      throw std::invalid_argument("subset: index " + std::to_string(i) +
                                  " is out of range for a cloud of " + std::to_string(n) +
                                  " points");
    }
  }
  return {&cloud, indices};
}

template <point_cloud Cloud>
struct CloudTraits<Subset<Cloud>> {
  using scalar = scalar_of<Cloud>;
  static std::size_t size(const Subset<Cloud>& s) { return s.indices.size(); }
  static decltype(auto) point(const Subset<Cloud>& s, std::size_t i) {
    return point_at(*s.cloud, s.indices[i]);
  }
};

}  // namespace handpose
