// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <queue>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <handpose/cloud/voxel.hpp>
#include <handpose/search/kdtree.hpp>

namespace handpose::detail {

/// The end of a surface farthest from `source` along it: an outstretched hand's fingertips
/// on a body seen with its arm (the geodesic extremum, as body-part detectors use it). The
/// distance runs over a graph of the points' voxel centroids (side `cell`), each linked to the
/// centroids within `link`, from the centroid nearest `source`. Every point counts: a thin
/// bridge (a wrist) a sample might miss cuts the graph. Returns that centroid farthest along
/// the graph; `source` itself when `points` is empty. Deterministic; cell > 0, link >= 0.
[[nodiscard]] inline Eigen::Vector3f geodesic_extremity(std::span<const Eigen::Vector3f> points,
                                                        const Eigen::Vector3f& source, double cell,
                                                        double link) {
  if (points.empty())
    return source;
  const std::vector<Eigen::Vector3f> nodes = voxel_downsample(points, cell);
  if (nodes.empty())
    return source;
  const KdTree<std::vector<Eigen::Vector3f>> tree(nodes);
  const auto root = tree.nearest(source);
  if (!root)
    return source;
  constexpr double unreached = std::numeric_limits<double>::infinity();
  std::vector<double> dist(nodes.size(), unreached);
  using Entry = std::pair<double, std::uint32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  dist[root->index] = 0.0;
  open.emplace(0.0, root->index);
  std::vector<Neighbor> near;
  std::uint32_t far = root->index;
  while (!open.empty()) {
    const auto [d, v] = open.top();
    open.pop();
    if (d > dist[v])
      continue;
    if (d > dist[far])
      far = v;
    tree.radius(nodes[v], link, near);
    for (const Neighbor& n : near) {
      const double nd = d + (nodes[n.index] - nodes[v]).cast<double>().norm();
      if (nd < dist[n.index]) {
        dist[n.index] = nd;
        open.emplace(nd, n.index);
      }
    }
  }
  return nodes[far];
}

}  // namespace handpose::detail
