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
#include <handpose/core/status.hpp>
#include <handpose/detail/eps_grid.hpp>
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

namespace detail {

/// Disjoint sets over slots, with path halving; the root of a set is its smallest slot.
class DisjointSets {
 public:
  explicit DisjointSets(std::size_t n) : parent_(n) {
    for (std::size_t i = 0; i < n; ++i)
      parent_[i] = static_cast<std::uint32_t>(i);
  }
  std::uint32_t find(std::uint32_t a) {
    while (parent_[a] != a) {
      parent_[a] = parent_[parent_[a]];
      a = parent_[a];
    }
    return a;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a == b)
      return;
    if (b < a)
      std::swap(a, b);
    parent_[b] = a;
  }

 private:
  std::vector<std::uint32_t> parent_;
};

/// Exact DBSCAN on the grid; labels per position in the input, -1 noise (components keyed by
/// their root slot; finish_clustering orders them).
template <point_cloud Cloud>
Clustering dbscan(const Cloud& cloud, const FiniteInput& in, double eps, std::size_t min_points,
                  int num_threads) {
  Clustering out;
  out.labels.assign(in.input_size, -1);
  const std::size_t n = in.ids.size();
  if (n == 0) {
    finish_clustering(out, cloud, in);
    return out;
  }
  const EpsGrid grid(cloud, in.ids, eps);
  const double eps2 = eps * eps;
  const auto& X = grid.xs();
  const auto& Y = grid.ys();
  const auto& Z = grid.zs();
  const std::size_t cells = grid.cell_count();
  // Cells are processed in fixed chunks (the same work split for every thread count).
  constexpr std::size_t chunk = 256;
  const auto chunks = [&](const auto& fn) {
    for_each_block(cells, chunk, num_threads,
                   [&](std::size_t first, std::size_t last, std::size_t) {
                     grid.for_each_cell(first, last, fn);
                   });
  };
  // Points of slots [a, b) within eps of slot s (a loop the compiler vectorises).
  const auto count_within = [&](std::uint32_t s, std::uint32_t a, std::uint32_t b) {
    const double px = X[s], py = Y[s], pz = Z[s];
    std::uint32_t c = 0;
    for (std::uint32_t j = a; j < b; ++j) {
      const double dx = X[j] - px;
      const double dy = Y[j] - py;
      const double dz = Z[j] - pz;
      c += dx * dx + dy * dy + dz * dz <= eps2 ? 1u : 0u;
    }
    return c;
  };
  const auto within = [&](std::uint32_t s, std::uint32_t j) {
    const double dx = X[j] - X[s];
    const double dy = Y[j] - Y[s];
    const double dz = Z[j] - Z[s];
    return dx * dx + dy * dy + dz * dz <= eps2;
  };
  // 1. Core points: a clique cell with min_points points is core at once; otherwise count
  //    the neighbourhood, stopping once min_points is reached.
  std::vector<std::uint8_t> core(n, 0);
  chunks([&](std::size_t c, std::span<const EpsGrid::Run> runs) {
    const std::uint32_t a = grid.cell_begin(c);
    const std::uint32_t b = grid.cell_end(c);
    if (grid.clique_cells() && b - a >= min_points) {
      std::fill(core.begin() + a, core.begin() + b, std::uint8_t{1});
      return;
    }
    for (std::uint32_t s = a; s < b; ++s) {
      std::size_t count = 0;
      for (const auto& r : runs) {
        count += count_within(s, r.first_slot, r.last_slot);
        if (count >= min_points)
          break;
      }
      core[s] = count >= min_points ? 1 : 0;
    }
  });
  // 2. Clusters: connected components of core points linked within eps. Core points of one
  //    clique cell are linked already; two cells are linked by any close pair of core points.
  DisjointSets sets(n);
  std::vector<std::uint32_t> first_core(cells, std::numeric_limits<std::uint32_t>::max());
  for (std::size_t c = 0; c < cells; ++c) {
    for (std::uint32_t s = grid.cell_begin(c); s < grid.cell_end(c); ++s) {
      if (core[s] == 0)
        continue;
      if (first_core[c] == std::numeric_limits<std::uint32_t>::max()) {
        first_core[c] = s;
      } else if (grid.clique_cells()) {
        sets.unite(first_core[c], s);
      }
    }
  }
  grid.for_each_cell(0, cells, [&](std::size_t c, std::span<const EpsGrid::Run> runs) {
    if (first_core[c] == std::numeric_limits<std::uint32_t>::max())
      return;
    const std::uint32_t a = grid.cell_begin(c);
    const std::uint32_t b = grid.cell_end(c);
    for (const auto& r : runs) {
      for (std::uint32_t o = std::max<std::uint32_t>(r.first_cell, static_cast<std::uint32_t>(c));
           o < r.last_cell; ++o) {
        if (first_core[o] == std::numeric_limits<std::uint32_t>::max())
          continue;
        const bool same = o == c;
        if (grid.clique_cells()) {
          if (same || sets.find(first_core[c]) == sets.find(first_core[o]))
            continue;
          // Any close pair of core points links the two cells.
          bool linked = false;
          for (std::uint32_t s = a; s < b && !linked; ++s) {
            if (core[s] == 0)
              continue;
            for (std::uint32_t t = grid.cell_begin(o); t < grid.cell_end(o); ++t) {
              if (core[t] != 0 && within(s, t)) {
                linked = true;
                break;
              }
            }
          }
          if (linked)
            sets.unite(first_core[c], first_core[o]);
        } else {
          // A coarse grid (a huge extent for eps): link core points pair by pair.
          for (std::uint32_t s = a; s < b; ++s) {
            if (core[s] == 0)
              continue;
            for (std::uint32_t t = same ? s + 1 : grid.cell_begin(o); t < grid.cell_end(o); ++t) {
              if (core[t] != 0 && within(s, t))
                sets.unite(s, t);
            }
          }
        }
      }
    }
  });
  // 3. Labels: a core point takes its component; a border point (not core, within eps of a
  //    core point) takes the component of its nearest core point within eps, ties broken by
  //    the smaller input position; the rest is noise.
  std::vector<std::int32_t> component(n, -1);
  for (std::uint32_t s = 0; s < n; ++s) {
    if (core[s] != 0)
      component[s] = static_cast<std::int32_t>(sets.find(s));
  }
  chunks([&](std::size_t c, std::span<const EpsGrid::Run> runs) {
    for (std::uint32_t s = grid.cell_begin(c); s < grid.cell_end(c); ++s) {
      if (core[s] != 0)
        continue;
      double best = std::numeric_limits<double>::infinity();
      std::uint32_t best_pos = std::numeric_limits<std::uint32_t>::max();
      std::int32_t label = -1;
      for (const auto& r : runs) {
        for (std::uint32_t t = r.first_slot; t < r.last_slot; ++t) {
          if (core[t] == 0)
            continue;
          const double dx = X[t] - X[s];
          const double dy = Y[t] - Y[s];
          const double dz = Z[t] - Z[s];
          const double d2 = dx * dx + dy * dy + dz * dz;
          const std::uint32_t pos = in.position(grid.id_position(t));
          if (d2 <= eps2 && (d2 < best || (d2 == best && pos < best_pos))) {
            best = d2;
            best_pos = pos;
            label = component[t];
          }
        }
      }
      component[s] = label;
    }
  });
  for (std::uint32_t s = 0; s < n; ++s)
    out.labels[in.position(grid.id_position(s))] = component[s];
  finish_clustering(out, cloud, in);
  return out;
}

}  // namespace detail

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
[[nodiscard]] Clustering cluster_dbscan(const Cloud& cloud, const DbscanParams& params = {}) {
  params.validate();
  return detail::dbscan(cloud, detail::FiniteInput::of(cloud, "cluster_dbscan"), params.eps,
                        params.min_points, params.num_threads);
}

/// The same on cloud[indices]: one label per entry of `indices`.
/// @throws std::invalid_argument for an index out of range
template <point_cloud Cloud>
[[nodiscard]] Clustering cluster_dbscan(const Cloud& cloud, std::span<const std::uint32_t> indices,
                                        const DbscanParams& params = {}) {
  params.validate();
  return detail::dbscan(cloud, detail::FiniteInput::of(cloud, indices, "cluster_dbscan"),
                        params.eps, params.min_points, params.num_threads);
}

namespace detail {

template <point_cloud Cloud>
Clustering euclidean(const Cloud& cloud, const FiniteInput& in, const EuclideanClusterParams& p) {
  // Connected components of the tolerance graph: DBSCAN with every point core.
  Clustering c = dbscan(cloud, in, p.tolerance, 1, p.num_threads);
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
                                            const EuclideanClusterParams& params = {}) {
  params.validate();
  return detail::euclidean(cloud, detail::FiniteInput::of(cloud, "euclidean_clusters"), params);
}

/// The same on cloud[indices]: one label per entry of `indices`.
template <point_cloud Cloud>
[[nodiscard]] Clustering euclidean_clusters(const Cloud& cloud,
                                            std::span<const std::uint32_t> indices,
                                            const EuclideanClusterParams& params = {}) {
  params.validate();
  return detail::euclidean(cloud, detail::FiniteInput::of(cloud, indices, "euclidean_clusters"),
                           params);
}

}  // namespace handpose
