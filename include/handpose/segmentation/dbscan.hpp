// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <stdexcept>
#include <vector>

#include <handpose/detail/simd.hpp>
#include <handpose/cloud/concept.hpp>
#include <handpose/core/status.hpp>
#include <handpose/segmentation/dbscan_core.hpp>
#include <handpose/segmentation/eps_grid.hpp>
#include <handpose/detail/parallel.hpp>
#include <handpose/segmentation/common.hpp>

namespace handpose {

/// Parameters of cluster_dbscan().
struct DbscanParams {
  double eps = 0.02;            ///< [m] neighbourhood radius; a distance of exactly eps counts
  std::size_t min_points = 10;  ///< points within eps (itself included) that make a core point
  int num_threads = 1;          ///< 0 = all cores; the labels do not depend on it

  void validate() const {
    if (!(eps > 0.0) || !std::isfinite(eps))
      throw std::invalid_argument("DbscanParams: eps must be > 0 and finite");
    if (min_points < 1)
      throw std::invalid_argument("DbscanParams: min_points must be >= 1");
    if (num_threads < 0)
      throw std::invalid_argument("DbscanParams: num_threads must be >= 0");
  }
};

/// Parameters of euclidean_clusters() (Rusu's Euclidean Cluster Extraction, as in PCL).
struct EuclideanClusterParams {
  double tolerance = 0.02;  ///< [m] points this close (or closer) are linked
  std::size_t min_cluster_size = 1;
  std::size_t max_cluster_size = std::numeric_limits<std::uint32_t>::max();
  int num_threads = 1;

  void validate() const {
    if (!(tolerance > 0.0) || !std::isfinite(tolerance)) {
      throw std::invalid_argument("EuclideanClusterParams: tolerance must be > 0 and finite");
    }
    if (min_cluster_size > max_cluster_size) {
      throw std::invalid_argument(
          "EuclideanClusterParams: min_cluster_size must be <= max_cluster_size");
    }
    if (num_threads < 0)
      throw std::invalid_argument("EuclideanClusterParams: num_threads must be >= 0");
  }
};

/// Buffers of cluster_dbscan() and euclidean_clusters() kept between calls: pass the same
/// workspace frame after frame and, once it has grown to the largest input, a call allocates
/// nothing but its result (on this project's VM a fresh 20k-point call spends about as long in
/// page faults as in clustering). Holds O(n) memory of the largest input seen; not for two
/// threads at once. Its members are implementation details.
struct ClusterWorkspace {
  detail::FiniteInput input;
  detail::DbscanScratch scratch;
};

/// DBSCAN (Ester, Kriegel, Sander, Xu 1996), exact.
///
/// A point is core when at least min_points points, itself included, lie within eps of it (a
/// distance of exactly eps counts, as in scikit-learn). Clusters are the connected components
/// of core points (two core points within eps are linked) together with their border points:
/// a non-core point within eps of a core point joins the cluster of its nearest such core
/// point (ties: the one first in the input), so a border point reachable from two clusters
/// goes to the closer one and the result does not depend on any visiting order. Everything
/// else, and every non-finite point, is noise (-1). Clusters are numbered by size, largest
/// first (see Clustering).
///
/// @note  A grid of eps / sqrt(3) cells: a cell holding min_points points is all core without a
///        distance test, cells are linked by their first close pair, and a core test stops at
///        min_points. O(n) memory (no neighbour lists); labels identical for every num_threads.
/// @code
///   const auto c = handpose::cluster_dbscan(cloud, remaining, {.eps = 0.02, .min_points = 10});
///   const auto members = handpose::cluster_members(c, remaining);  // cloud indices per cluster
/// @endcode
template <point_cloud Cloud>
[[nodiscard]] Clustering cluster_dbscan(const Cloud& cloud, const DbscanParams& params,
                                        ClusterWorkspace& workspace) {
  params.validate();
  workspace.input.assign(cloud, "cluster_dbscan");
  return detail::dbscan(cloud, workspace.input, params.eps, params.min_points, params.num_threads,
                        workspace.scratch);
}

/// The same on cloud[indices]: one label per entry of `indices`.
/// @throws std::invalid_argument for an index out of range
template <point_cloud Cloud>
[[nodiscard]] Clustering cluster_dbscan(const Cloud& cloud, std::span<const std::uint32_t> indices,
                                        const DbscanParams& params, ClusterWorkspace& workspace) {
  params.validate();
  workspace.input.assign(cloud, indices, "cluster_dbscan");
  return detail::dbscan(cloud, workspace.input, params.eps, params.min_points, params.num_threads,
                        workspace.scratch);
}

/// cluster_dbscan() with buffers of its own (a workspace used once).
template <point_cloud Cloud>
[[nodiscard]] Clustering cluster_dbscan(const Cloud& cloud, const DbscanParams& params = {}) {
  ClusterWorkspace workspace;
  return cluster_dbscan(cloud, params, workspace);
}

/// cluster_dbscan() on cloud[indices] with buffers of its own.
template <point_cloud Cloud>
[[nodiscard]] Clustering cluster_dbscan(const Cloud& cloud, std::span<const std::uint32_t> indices,
                                        const DbscanParams& params = {}) {
  ClusterWorkspace workspace;
  return cluster_dbscan(cloud, indices, params, workspace);
}

namespace detail {

template <point_cloud Cloud>
Clustering euclidean(const Cloud& cloud, const FiniteInput& in, const EuclideanClusterParams& p,
                     DbscanScratch& w) {
  // Connected components of the tolerance graph: DBSCAN with every point core.
  Clustering c = dbscan(cloud, in, p.tolerance, 1, p.num_threads, w);
  // Clusters outside [min, max] points are dropped (their points become -1), as in PCL.
  std::vector<std::int32_t> keep(c.sizes.size(), -1);
  std::int32_t next = 0;
  for (std::size_t k = 0; k < c.sizes.size(); ++k) {
    if (c.sizes[k] >= p.min_cluster_size && c.sizes[k] <= p.max_cluster_size)
      keep[k] = next++;
  }
  if (next == c.cluster_count)
    return c;
  for (auto& l : c.labels) {
    if (l >= 0)
      l = keep[static_cast<std::size_t>(l)];
  }
  finish_clustering(c, cloud, in);
  return c;
}

}  // namespace detail

/// Euclidean Cluster Extraction (Rusu 2009, PCL's EuclideanClusterExtraction): connected
/// components of the graph linking points within `tolerance` (a distance of exactly tolerance
/// links); clusters with fewer than min_cluster_size or more than max_cluster_size points are
/// dropped (labelled -1). Numbered by size, largest first.
template <point_cloud Cloud>
[[nodiscard]] Clustering euclidean_clusters(const Cloud& cloud,
                                            const EuclideanClusterParams& params,
                                            ClusterWorkspace& workspace) {
  params.validate();
  workspace.input.assign(cloud, "euclidean_clusters");
  return detail::euclidean(cloud, workspace.input, params, workspace.scratch);
}

/// The same on cloud[indices]: one label per entry of `indices`.
/// @throws std::invalid_argument for an index out of range
template <point_cloud Cloud>
[[nodiscard]] Clustering euclidean_clusters(const Cloud& cloud,
                                            std::span<const std::uint32_t> indices,
                                            const EuclideanClusterParams& params,
                                            ClusterWorkspace& workspace) {
  params.validate();
  workspace.input.assign(cloud, indices, "euclidean_clusters");
  return detail::euclidean(cloud, workspace.input, params, workspace.scratch);
}

/// euclidean_clusters() with buffers of its own.
template <point_cloud Cloud>
[[nodiscard]] Clustering euclidean_clusters(const Cloud& cloud,
                                            const EuclideanClusterParams& params = {}) {
  ClusterWorkspace workspace;
  return euclidean_clusters(cloud, params, workspace);
}

/// euclidean_clusters() on cloud[indices] with buffers of its own.
template <point_cloud Cloud>
[[nodiscard]] Clustering euclidean_clusters(const Cloud& cloud,
                                            std::span<const std::uint32_t> indices,
                                            const EuclideanClusterParams& params = {}) {
  ClusterWorkspace workspace;
  return euclidean_clusters(cloud, indices, params, workspace);
}

}  // namespace handpose
