// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numeric>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <handpose/cloud/concept.hpp>
#include <handpose/core/status.hpp>

namespace handpose {

/// A partition of the input points into clusters (cluster_dbscan, euclidean_clusters, kmeans).
///
/// `labels` has one entry per input point: per point of the cloud, or, for the overloads that
/// take an index subset, per entry of the subset (labels[k] belongs to cloud point indices[k]).
/// Clusters are numbered 0 .. cluster_count - 1 by size, largest first; clusters of equal size
/// by their smallest input position. -1 is noise (and every non-finite point).
struct Clustering {
  std::vector<std::int32_t> labels;        ///< cluster id per input point, -1 = noise
  std::int32_t cluster_count = 0;          ///< number of clusters
  std::vector<std::uint32_t> sizes;        ///< points per cluster (descending)
  std::vector<Eigen::Vector3d> centroids;  ///< [m] mean of each cluster's points
  std::size_t skipped_nonfinite = 0;       ///< non-finite input points (labelled -1)
  int iterations = 0;                      ///< kmeans: Lloyd iterations run
  Status status = Status::too_few_points;  ///< too_few_points: no finite input point
  [[nodiscard]] bool ok() const noexcept { return status == Status::ok; }
};

/// The members of every cluster as cloud indices (positions in the input when `indices` is
/// empty, else indices[position]), in ascending input order.
[[nodiscard]] inline std::vector<std::vector<std::uint32_t>> cluster_members(
    const Clustering& c, std::span<const std::uint32_t> indices = {}) {
  if (!indices.empty() && indices.size() != c.labels.size()) {
    throw std::invalid_argument("cluster_members: indices must have one entry per label");
  }
  std::vector<std::vector<std::uint32_t>> out(static_cast<std::size_t>(c.cluster_count));
  for (std::size_t k = 0; k < out.size() && k < c.sizes.size(); ++k)
    out[k].reserve(c.sizes[k]);
  for (std::size_t i = 0; i < c.labels.size(); ++i) {
    const std::int32_t l = c.labels[i];
    if (l >= 0) {
      out[static_cast<std::size_t>(l)].push_back(indices.empty() ? static_cast<std::uint32_t>(i)
                                                                 : indices[i]);
    }
  }
  return out;
}

/// A 0/1 mask of n entries with ones at `indices` (an organised cloud's inliers as an image).
[[nodiscard]] inline std::vector<std::uint8_t> index_mask(std::span<const std::uint32_t> indices,
                                                          std::size_t n) {
  std::vector<std::uint8_t> mask(n, 0);
  for (const std::uint32_t i : indices) {
    if (i >= n)
      throw std::invalid_argument("index_mask: index " + std::to_string(i) + " >= n");
    mask[i] = 1;
  }
  return mask;
}

namespace detail {

/// Most points append_kept() takes at once.
inline constexpr std::size_t kept_chunk = 64;

/// Appends id(j) for every j in [0, len) with keep(j) (len <= kept_chunk) without a branch per
/// point: every id is written to a stack array at the next free place, and the count advances
/// only past the kept ones; then they are appended at once (into reserved capacity, only the
/// pages written are touched). keep is called once per j, in order.
template <class Id, class Keep>
void append_kept(std::vector<std::uint32_t>& out, std::size_t len, Id&& id, Keep&& keep) {
  std::uint32_t buf[kept_chunk];
  std::size_t k = 0;
  for (std::size_t j = 0; j < len; ++j) {
    buf[k] = static_cast<std::uint32_t>(id(j));
    k += keep(j) ? 1 : 0;
  }
  out.insert(out.end(), buf, buf + k);
}

/// Appends id(j) for every set bit j of `bits` (j < 64), in order, a run of consecutive bits
/// at a time: a chunk that is nearly all kept (a wall's points, but for a few) costs a few
/// runs, not a test per point.
template <class Id>
void append_bits(std::vector<std::uint32_t>& out, std::uint64_t bits, Id&& id) {
  std::uint32_t buf[64];
  std::size_t k = 0;
  while (bits != 0) {
    const int first = std::countr_zero(bits);
    const int end = first + std::countr_one(bits >> first);  // one past the run
    for (int j = first; j < end; ++j)  // (k is not advanced per point: this vectorises)
      buf[k + static_cast<std::size_t>(j - first)] =
          static_cast<std::uint32_t>(id(static_cast<std::size_t>(j)));
    k += static_cast<std::size_t>(end - first);
    bits = end >= 64 ? 0 : bits & (~std::uint64_t{0} << end);
  }
  out.insert(out.end(), buf, buf + k);
}

/// The finite points of an input (a whole cloud, or cloud[indices]) as cloud indices, with
/// their positions in the input; checks the indices.
struct FiniteInput {
  std::vector<std::uint32_t> ids;        ///< cloud index of each finite input point
  std::vector<std::uint32_t> positions;  ///< its position in the input (empty: = ids)
  std::size_t input_size = 0;
  std::size_t skipped_nonfinite = 0;

  [[nodiscard]] std::uint32_t position(std::size_t k) const {
    return positions.empty() ? ids[k] : positions[k];
  }

  /// The finite points of the whole cloud (reuses this object's capacity).
  template <point_cloud Cloud>
  void assign(const Cloud& cloud, const char* who) {
    const std::size_t n = point_count(cloud);
    if (n > std::numeric_limits<std::uint32_t>::max()) {
      throw std::invalid_argument(std::string(who) +
                                  ": clouds of more than 2^32 - 1 points are not supported");
    }
    input_size = n;
    positions.clear();
    ids.clear();
    ids.reserve(n);
    // No branch on the holes of a depth image, which come and go at random along its rows.
    for (std::size_t c0 = 0; c0 < n; c0 += kept_chunk) {
      append_kept(
          ids, std::min(kept_chunk, n - c0), [&](std::size_t j) { return c0 + j; },
          [&](std::size_t j) {
            const auto q = point_at(cloud, c0 + j);
            const auto x = q[0] - q[0], y = q[1] - q[1], z = q[2] - q[2];  // 0 unless NaN or inf
            return (x == 0) & (y == 0) & (z == 0);
          });
    }
    skipped_nonfinite = n - ids.size();
  }

  /// The finite points of cloud[indices].
  /// @throws std::invalid_argument for an index out of range
  template <point_cloud Cloud>
  void assign(const Cloud& cloud, std::span<const std::uint32_t> indices, const char* who) {
    const std::size_t n = point_count(cloud);
    if (indices.size() > std::numeric_limits<std::uint32_t>::max())
      throw std::invalid_argument(std::string(who) + ": too many indices");
    for (const std::uint32_t i : indices) {  // checked first: nothing changes on a throw
      if (i >= n) {
        throw std::invalid_argument(std::string(who) + ": index " + std::to_string(i) +
                                    " is out of range for a cloud of " + std::to_string(n) +
                                    " points");
      }
    }
    input_size = indices.size();
    ids.clear();
    positions.clear();
    ids.reserve(indices.size());
    positions.reserve(indices.size());
    for (std::size_t k = 0; k < indices.size(); ++k) {
      const std::uint32_t i = indices[k];
      if (is_finite_point(point_at(cloud, i))) {
        ids.push_back(i);
        positions.push_back(static_cast<std::uint32_t>(k));
      }
    }
    skipped_nonfinite = indices.size() - ids.size();
  }

  template <point_cloud Cloud>
  static FiniteInput of(const Cloud& cloud, const char* who) {
    FiniteInput f;
    f.assign(cloud, who);
    return f;
  }
  template <point_cloud Cloud>
  static FiniteInput of(const Cloud& cloud, std::span<const std::uint32_t> indices,
                        const char* who) {
    FiniteInput f;
    f.assign(cloud, indices, who);
    return f;
  }
};

/// Turns component labels (any ids >= 0, -1 = noise) per input position into the Clustering
/// convention: ids by size, descending, ties by the smallest position; sizes and centroids.
template <point_cloud Cloud>
void finish_clustering(Clustering& c, const Cloud& cloud, const FiniteInput& in) {
  const std::size_t n = c.labels.size();
  std::int32_t max_label = -1;
  for (const std::int32_t l : c.labels)
    max_label = std::max(max_label, l);
  const auto m = static_cast<std::size_t>(max_label + 1);
  std::vector<std::uint32_t> size(m, 0);
  std::vector<std::uint32_t> first(m, std::numeric_limits<std::uint32_t>::max());
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t l = c.labels[i];
    if (l < 0)
      continue;
    const auto li = static_cast<std::size_t>(l);
    if (size[li]++ == 0)
      first[li] = static_cast<std::uint32_t>(i);
  }
  std::vector<std::uint32_t> order;
  for (std::size_t l = 0; l < m; ++l) {
    if (size[l] > 0)
      order.push_back(static_cast<std::uint32_t>(l));
  }
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return size[a] != size[b] ? size[a] > size[b] : first[a] < first[b];
  });
  std::vector<std::int32_t> rename(m, -1);
  for (std::size_t k = 0; k < order.size(); ++k)
    rename[order[k]] = static_cast<std::int32_t>(k);
  for (auto& l : c.labels) {
    if (l >= 0)
      l = rename[static_cast<std::size_t>(l)];
  }
  c.cluster_count = static_cast<std::int32_t>(order.size());
  c.sizes.resize(order.size());
  for (std::size_t k = 0; k < order.size(); ++k)
    c.sizes[k] = size[order[k]];
  // Centroids, shifted by a reference point against cancellation far from the origin.
  c.centroids.assign(order.size(), Eigen::Vector3d::Zero());
  const Eigen::Vector3d ref = in.ids.empty() ? Eigen::Vector3d::Zero() : point3d(cloud, in.ids[0]);
  for (std::size_t k = 0; k < in.ids.size(); ++k) {
    const std::int32_t l = c.labels[in.position(k)];
    if (l >= 0)
      c.centroids[static_cast<std::size_t>(l)] += point3d(cloud, in.ids[k]) - ref;
  }
  for (std::size_t k = 0; k < order.size(); ++k)
    c.centroids[k] = c.centroids[k] / static_cast<double>(c.sizes[k]) + ref;
  c.skipped_nonfinite = in.skipped_nonfinite;
  c.status = in.ids.empty() ? Status::too_few_points : Status::ok;
}

}  // namespace detail
}  // namespace handpose
