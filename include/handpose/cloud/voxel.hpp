// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <handpose/cloud/concept.hpp>
#include <handpose/cloud/eigen.hpp>

namespace handpose {

/// Voxel-grid downsampling (as PCL's VoxelGrid): the centroid of the finite points in each
/// cubic voxel of side `leaf` [m], voxels in (z, y, x) order of the grid anchored at the
/// points' minimum corner. Deterministic; non-finite points are skipped.
/// @throws std::invalid_argument for leaf <= 0 or non-finite
template <point_cloud Cloud>
[[nodiscard]] std::vector<Eigen::Vector3f> voxel_downsample(const Cloud& cloud, double leaf) {
  if (!(leaf > 0.0) || !std::isfinite(leaf))
    throw std::invalid_argument("voxel_downsample: leaf must be > 0 and finite");
  const std::size_t n = point_count(cloud);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  std::vector<std::uint32_t> ids;
  for (std::size_t i = 0; i < n; ++i) {
    if (!is_finite_point(point_at(cloud, i)))
      continue;
    const Eigen::Vector3d p = point3d(cloud, i);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
    ids.push_back(static_cast<std::uint32_t>(i));
  }
  std::vector<Eigen::Vector3f> out;
  if (ids.empty())
    return out;
  // At most 2^21 voxels a side (a 63-bit key); a coarser leaf beyond that.
  const double extent = (hi - lo).maxCoeff();
  const double side = std::max(leaf, extent / static_cast<double>((1 << 21) - 2));
  const auto cell = [&](double v, double o) { return static_cast<std::uint64_t>((v - o) / side); };
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;
  keyed.reserve(ids.size());
  for (const std::uint32_t i : ids) {
    const Eigen::Vector3d p = point3d(cloud, i);
    const std::uint64_t key =
        (cell(p.z(), lo.z()) << 42) | (cell(p.y(), lo.y()) << 21) | cell(p.x(), lo.x());
    keyed.emplace_back(key, i);
  }
  std::sort(keyed.begin(), keyed.end());
  for (std::size_t a = 0; a < keyed.size();) {
    std::size_t b = a;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    const Eigen::Vector3d ref = point3d(cloud, keyed[a].second);
    while (b < keyed.size() && keyed[b].first == keyed[a].first)
      sum += point3d(cloud, keyed[b++].second) - ref;
    out.push_back((ref + sum / static_cast<double>(b - a)).cast<float>());
    a = b;
  }
  return out;
}

/// Voxel downsampling to at most `max_points` points: the smallest leaf (found by bisection
/// to within 1%) whose result has no more than max_points points. The cloud as it is (finite
/// points only) when it already has no more.
/// @throws std::invalid_argument for max_points == 0
template <point_cloud Cloud>
[[nodiscard]] std::vector<Eigen::Vector3f> voxel_downsample_to(const Cloud& cloud,
                                                               std::size_t max_points) {
  if (max_points == 0)
    throw std::invalid_argument("voxel_downsample_to: max_points must be >= 1");
  std::vector<Eigen::Vector3f> all;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (std::size_t i = 0; i < point_count(cloud); ++i) {
    if (!is_finite_point(point_at(cloud, i)))
      continue;
    const Eigen::Vector3d p = point3d(cloud, i);
    all.push_back(p.cast<float>());
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  if (all.size() <= max_points)
    return all;
  double a = 1e-6;                                      // too fine: more than max_points
  double b = std::max((hi - lo).maxCoeff(), 1e-6) * 2;  // one voxel
  for (int it = 0; it < 60 && b > a * 1.01; ++it) {
    const double m = std::sqrt(a * b);
    (voxel_downsample(all, m).size() > max_points ? a : b) = m;
  }
  return voxel_downsample(all, b);
}

}  // namespace handpose
