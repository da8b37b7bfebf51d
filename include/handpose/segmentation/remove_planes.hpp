// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <vector>

#include <handpose/cloud/concept.hpp>
#include <handpose/core/random.hpp>
#include <handpose/core/status.hpp>
#include <handpose/segmentation/common.hpp>
#include <handpose/segmentation/plane_ransac.hpp>

namespace handpose {

/// Parameters of remove_planes(): background subtraction by peeling off dominant planes.
struct RemovePlanesParams {
  PlaneRansacParams ransac{};  ///< each plane's fit (plane k uses a seed derived from seed, k)
  int max_planes = 2;          ///< a wall and a table in the grasping scenes
  /// A plane is removed only while it holds at least this many points ...
  std::size_t min_inliers = 500;
  /// ... and at least this share of the finite input points ...
  double min_share = 0.05;
  /// ... and its inliers span at least this much [m] (the second side of their bounding box,
  /// so a long thin strip does not count): a wall or a table, not an open hand close to the
  /// camera. 0 = any size.
  double min_extent = 0.0;

  void validate() const {
    ransac.validate();
    if (max_planes < 0)
      throw std::invalid_argument("RemovePlanesParams: max_planes must be >= 0");
    if (!(min_share >= 0.0 && min_share <= 1.0)) {
      throw std::invalid_argument("RemovePlanesParams: min_share must be in [0, 1]");
    }
    if (!(min_extent >= 0.0) || !std::isfinite(min_extent))
      throw std::invalid_argument("RemovePlanesParams: min_extent must be >= 0 and finite");
  }
};

/// Result of remove_planes().
struct PlaneRemoval {
  /// Cloud indices of the finite input points on none of the removed planes, in input order.
  std::vector<std::uint32_t> remaining;
  std::vector<PlaneFit> planes;            ///< the planes removed, largest (first found) first
  std::size_t skipped_nonfinite = 0;       ///< non-finite input points (not in `remaining`)
  Status status = Status::too_few_points;  ///< too_few_points: no finite input point
  [[nodiscard]] bool ok() const noexcept { return status == Status::ok; }
};

namespace detail {

/// The second side of the inliers' bounding box in the plane's own axes [m].
template <point_cloud Cloud>
double plane_span(const Cloud& cloud, const PlaneFit& fit) {
  const Eigen::Vector3d n = fit.plane.head<3>();
  const Eigen::Vector3d u = n.unitOrthogonal();
  const Eigen::Vector3d v = n.cross(u);
  // The shorter side of the inliers' bounding box in the in-plane axes (u, v) and in the same
  // axes turned by 45 degrees; the larger of the two (a diagonal strip is not wide).
  double lo[4], hi[4];
  for (int k = 0; k < 4; ++k) {
    lo[k] = std::numeric_limits<double>::infinity();
    hi[k] = -lo[k];
  }
  const Eigen::Vector3d a = (u + v).normalized(), b = (u - v).normalized();
  for (const std::uint32_t i : fit.inliers) {
    const Eigen::Vector3d p = point3d(cloud, i);
    const double c[4] = {p.dot(u), p.dot(v), p.dot(a), p.dot(b)};
    for (int k = 0; k < 4; ++k) {
      lo[k] = std::min(lo[k], c[k]);
      hi[k] = std::max(hi[k], c[k]);
    }
  }
  const double box1 = std::min(hi[0] - lo[0], hi[1] - lo[1]);
  const double box2 = std::min(hi[2] - lo[2], hi[3] - lo[3]);
  return std::max(box1, box2);
}

template <point_cloud Cloud>
PlaneRemoval remove_planes(const Cloud& cloud, FiniteInput in, const RemovePlanesParams& p) {
  PlaneRemoval out;
  out.skipped_nonfinite = in.skipped_nonfinite;
  out.status = in.ids.empty() ? Status::too_few_points : Status::ok;
  const std::size_t finite = in.ids.size();
  const auto needed = std::max<std::size_t>(
      {p.min_inliers,
       static_cast<std::size_t>(std::ceil(p.min_share * static_cast<double>(finite))), 3});
  std::vector<std::uint32_t> remaining = std::move(in.ids);
  std::vector<std::uint8_t> removed;
  for (int k = 0; k < p.max_planes && remaining.size() >= needed; ++k) {
    PlaneRansacParams rp = p.ransac;
    rp.seed = splitmix64(p.ransac.seed + static_cast<std::uint64_t>(k));
    PlaneFit fit = fit_plane_ransac(cloud, std::span<const std::uint32_t>(remaining), rp);
    if (!fit.ok() || fit.inliers.size() < needed)
      break;
    if (p.min_extent > 0.0 && plane_span(cloud, fit) < p.min_extent)
      break;
    if (removed.empty())
      removed.assign(point_count(cloud), 0);
    for (const std::uint32_t i : fit.inliers)
      removed[i] = 1;
    std::erase_if(remaining, [&](std::uint32_t i) { return removed[i] != 0; });
    out.planes.push_back(std::move(fit));
  }
  out.remaining = std::move(remaining);
  return out;
}

}  // namespace detail

/// Background subtraction: fits the dominant plane (fit_plane_ransac), removes its inliers,
/// and repeats on what is left, up to max_planes planes, while a plane still holds at least
/// min_inliers points and min_share of the finite input. Returns the indices that remain.
/// @code
///   const auto bg = handpose::remove_planes(frame, {.ransac = {.distance_threshold = 0.015}});
///   const auto clusters = handpose::cluster_dbscan(frame, bg.remaining, {.eps = 0.02});
/// @endcode
template <point_cloud Cloud>
[[nodiscard]] PlaneRemoval remove_planes(const Cloud& cloud,
                                         const RemovePlanesParams& params = {}) {
  params.validate();
  return detail::remove_planes(cloud, detail::FiniteInput::of(cloud, "remove_planes"), params);
}

/// The same on cloud[indices]; `remaining` are cloud indices, in the order of `indices`.
/// @throws std::invalid_argument for an index out of range
template <point_cloud Cloud>
[[nodiscard]] PlaneRemoval remove_planes(const Cloud& cloud, std::span<const std::uint32_t> indices,
                                         const RemovePlanesParams& params = {}) {
  params.validate();
  return detail::remove_planes(cloud, detail::FiniteInput::of(cloud, indices, "remove_planes"),
                               params);
}

}  // namespace handpose
