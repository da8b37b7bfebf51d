// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

// The depth the camera measured, for the fit's visibility test: a model sample whose pixel
// holds a surface well in front of it is hidden; the frame's point on its line of sight is
// data for it even where that point lies outside the hand's cluster (an arm running on to the
// body).

#include <cstddef>
#include <limits>
#include <optional>

#include <Eigen/Core>
#include <handpose/cloud/concept.hpp>
#include <handpose/fitting/fit_params.hpp>

namespace handpose {

/// The depth of an organised cloud that is a view's image (view.width x view.height points,
/// row-major: index = row * width + column), read in place: it keeps a pointer to the cloud,
/// which must outlive its use. Cheap to copy.
class DepthImage {
 public:
  /// The depth image `cloud` is, or none when it is not `view`'s image (its point count is
  /// not view.width x view.height).
  template <point_cloud Cloud>
  [[nodiscard]] static std::optional<DepthImage> of(const Cloud& cloud, const FitView& view) {
    if (point_count(cloud) !=
        static_cast<std::size_t>(view.width) * static_cast<std::size_t>(view.height))
      return std::nullopt;
    // A captureless lambda is a plain function: the cloud's type is erased, nothing copied.
    const auto depth = [](const void* c, std::size_t i) {
      const Eigen::Vector3d p = point3d(*static_cast<const Cloud*>(c), i);
      return is_finite_point(p) && p.z() > 0.0 ? p.z() : std::numeric_limits<double>::quiet_NaN();
    };
    return DepthImage(&cloud, depth, view.width, view.height);
  }

  [[nodiscard]] int width() const noexcept { return width_; }
  [[nodiscard]] int height() const noexcept { return height_; }
  /// The depth [m] at pixel (u, v): NaN outside the image or where it has none.
  [[nodiscard]] double at(int u, int v) const {
    if (u < 0 || v < 0 || u >= width_ || v >= height_)
      return std::numeric_limits<double>::quiet_NaN();
    return depth_(cloud_, static_cast<std::size_t>(v) * static_cast<std::size_t>(width_) +
                              static_cast<std::size_t>(u));
  }

 private:
  using Depth = double (*)(const void*, std::size_t);
  DepthImage(const void* cloud, Depth depth, int width, int height)
      : cloud_(cloud), depth_(depth), width_(width), height_(height) {}

  const void* cloud_;
  Depth depth_;
  int width_, height_;
};

}  // namespace handpose
