// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// A model prepared for ICP.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/cloud/concept.hpp>

namespace handpose {

/// A model prepared for ICP: its finite points in double, centred on their centroid, in Morton
/// order. Made once per template, it serves every ICP run and restart of that template.
struct IcpModel {
  std::vector<Eigen::Vector3d> local;  ///< point - centroid
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  double radius = 0.0;  ///< max |local|
  std::size_t skipped_nonfinite = 0;

  template <point_cloud Cloud>
  static IcpModel from(const Cloud& cloud) {
    IcpModel m;
    m.assign(cloud);
    return m;
  }

  /// Fills from `cloud`, reusing this object's memory.
  template <point_cloud Cloud>
  void assign(const Cloud& cloud) {
    const std::size_t n = point_count(cloud);
    local.clear();
    local.reserve(n);
    skipped_nonfinite = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d p = point3d(cloud, i);
      if (is_finite_point(p)) {
        local.push_back(p);
      } else {
        ++skipped_nonfinite;
      }
    }
    sort_spatially();
    recentre();
  }

  /// Orders the points along a Morton (Z-order) curve, so that consecutive correspondence
  /// queries touch neighbouring grid cells (cache locality); the order of the sums is the
  /// only thing it changes in the result.
  void sort_spatially() {
    if (local.size() < 2)
      return;
    Eigen::AlignedBox3d box;
    for (const auto& p : local)
      box.extend(p);
    const Eigen::Vector3d lo = box.min(), hi = box.max();
    const Eigen::Vector3d scale =
        1023.0 * (hi - lo).cwiseMax(Eigen::Vector3d::Constant(1e-12)).cwiseInverse();
    const auto spread = [](std::uint32_t v) {  // 10 bits -> every third bit of 30
      std::uint64_t x = v & 0x3ffu;
      x = (x | (x << 16)) & 0x30000ffull;
      x = (x | (x << 8)) & 0x300f00full;
      x = (x | (x << 4)) & 0x30c30c3ull;
      x = (x | (x << 2)) & 0x9249249ull;
      return x;
    };
    auto& keys = keys_;
    keys.resize(local.size());
    for (std::size_t i = 0; i < local.size(); ++i) {
      const Eigen::Vector3d c = (local[i] - lo).cwiseProduct(scale);
      keys[i] = {spread(static_cast<std::uint32_t>(c.x())) |
                     (spread(static_cast<std::uint32_t>(c.y())) << 1) |
                     (spread(static_cast<std::uint32_t>(c.z())) << 2),
                 static_cast<std::uint32_t>(i)};
    }
    std::sort(keys.begin(), keys.end());  // ties by original index: deterministic
    sorted_.resize(local.size());
    for (std::size_t i = 0; i < keys.size(); ++i)
      sorted_[i] = local[keys[i].second];
    local.swap(sorted_);
  }

 private:
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keys_;  // sort scratch
  std::vector<Eigen::Vector3d> sorted_;

 public:
  /// Every stride-th point (a deterministic subsample for coarse restarts).
  [[nodiscard]] IcpModel every(std::size_t stride) const {
    IcpModel m;
    m.local.reserve(local.size() / stride + 1);
    for (std::size_t i = 0; i < local.size(); i += stride)
      m.local.push_back(local[i] + centroid);
    m.recentre();
    return m;
  }

  void recentre() {
    centroid.setZero();
    for (const auto& p : local)
      centroid += p;
    if (!local.empty())
      centroid /= static_cast<double>(local.size());
    radius = 0.0;
    for (auto& p : local) {
      p -= centroid;
      radius = std::max(radius, p.norm());
    }
  }
};

}  // namespace handpose
