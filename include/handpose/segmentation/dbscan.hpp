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

namespace detail {

/// Disjoint sets over slots, with path halving; the root of a set is its smallest slot.
class DisjointSets {
 public:
  DisjointSets() = default;
  explicit DisjointSets(std::size_t n) { reset(n); }
  /// n singletons, reusing the memory.
  void reset(std::size_t n) {
    reset(n, [](std::size_t) { return true; });
  }
  std::uint32_t find(std::uint32_t a) {
    while (parent_[a] != a) {
      parent_[a] = parent_[parent_[a]];
      a = parent_[a];
    }
    return a;
  }
  /// n slots, member(i) of them singletons, the others absent (never in a set).
  template <class Member>
  void reset(std::size_t n, const Member& member) {
    parent_.resize(n + lanes);  // absent past the end: whole quads can be read
    for (std::size_t i = 0; i < n; ++i)
      parent_[i] = member(i) ? static_cast<std::uint32_t>(i) : absent;
    std::fill(parent_.begin() + static_cast<std::ptrdiff_t>(n), parent_.end(), absent);
  }
  /// Whether a is a member not in the set whose root is `root`: one load decides when a is
  /// absent or hangs from the root directly.
  bool apart(std::uint32_t a, std::uint32_t root) {
    const std::uint32_t p = parent_[a];
    return p != root && p != absent && find(a) != root;
  }
  /// Calls f(a) for every a in [first, last) apart from `root` (see apart()), in order, four
  /// slots a time: a quad whose slots are all absent or hang from the root directly costs one
  /// test. f may unite sets; it returns the root the slots after a are tested against.
  template <class F>
  void for_each_apart(std::uint32_t first, std::uint32_t last, std::uint32_t root, F&& f) {
    using u4 = simd::u4;
    for (std::uint32_t a = first; a < last; a += lanes) {
      u4 p;
      std::memcpy(&p, parent_.data() + a, sizeof p);
      const auto skip = (p == root) | (p == absent) |
                        ((u4{} + a) + u4{0, 1, 2, 3} >= (u4{} + last));  // lanes past last
      std::uint64_t halves[2];
      std::memcpy(halves, &skip, sizeof halves);
      if ((halves[0] & halves[1]) == ~std::uint64_t{0})
        continue;
      for (std::uint32_t b = a; b < std::min(a + lanes, last); ++b) {
        if (apart(b, root))
          root = f(b);
      }
    }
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
  static constexpr std::uint32_t absent = std::numeric_limits<std::uint32_t>::max();
  static constexpr std::uint32_t lanes = 4;
  std::vector<std::uint32_t> parent_;
};

/// DBSCAN's buffers, kept between calls by a ClusterWorkspace.
struct DbscanScratch {
  EpsGrid grid;
  DisjointSets sets;
  std::vector<std::uint8_t> core, cell_core;
  std::vector<std::uint32_t> cell_of, joined, near_cells;
};

/// Exact DBSCAN on the grid; labels per position in the input, -1 noise (components keyed by
/// their root slot; finish_clustering orders them).
template <point_cloud Cloud>
Clustering dbscan(const Cloud& cloud, const FiniteInput& in, double eps, std::size_t min_points,
                  int num_threads, DbscanScratch& w) {
  Clustering out;
  out.labels.assign(in.input_size, -1);
  const std::size_t n = in.ids.size();
  if (n == 0) {
    finish_clustering(out, cloud, in);
    return out;
  }
  w.grid.build(cloud, in.ids, eps);
  const EpsGrid& grid = w.grid;
  const double eps2 = eps * eps;
  const std::size_t cells = grid.cell_count();
  // Cells are processed in fixed chunks (the same work split for every thread count).
  constexpr std::size_t chunk = 256;
  const auto chunks = [&](const auto& need, const auto& fn) {
    for_each_block(cells, chunk, num_threads,
                   [&](std::size_t first, std::size_t last, std::size_t) {
                     for (std::size_t c = first; c < last; ++c) {
                       if (need(c))
                         fn(c, grid.runs(c));
                     }
                   });
  };
  const auto slots = [&](const EpsGrid::Run& r) {
    return std::pair{grid.cell_begin(r.first_cell), grid.cell_begin(r.last_cell)};
  };
  const auto within = [&](std::uint32_t s, std::uint32_t t) { return grid.within(s, t); };
  // 1. Core points: a clique cell with min_points points is core at once; a cell whose whole
  //    neighbourhood holds fewer than min_points points has none; otherwise count, nearest
  //    rows first, stopping once min_points is reached.
  std::vector<std::uint8_t>& core = w.core;
  core.assign(n, 0);
  const auto dense = [&](std::size_t c) {
    return grid.clique_cells() && grid.cell_end(c) - grid.cell_begin(c) >= min_points;
  };
  for (std::size_t c = 0; c < cells; ++c) {
    if (dense(c))
      std::fill(core.begin() + grid.cell_begin(c), core.begin() + grid.cell_end(c), 1);
  }
  chunks([&](std::size_t c) { return !dense(c); },
         [&](std::size_t c, std::span<const EpsGrid::Run> runs) {
           std::size_t around = 0;
           for (const auto& r : runs)
             around += slots(r).second - slots(r).first;
           if (around < min_points)
             return;
           for (std::uint32_t s = grid.cell_begin(c); s < grid.cell_end(c); ++s)
             core[s] = grid.count_within(s, runs, min_points) >= min_points ? 1 : 0;
         });
  // 2. Clusters: the connected components of core points linked within eps (the core points
  //    of a clique cell are linked already, so its cell is the node; two cells are linked by
  //    any close pair of their core points).
  constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
  const bool clique = grid.clique_cells();
  std::vector<std::uint32_t>& cell_of = w.cell_of;
  cell_of.resize(clique ? n : 0);
  std::vector<std::uint8_t>& cell_core = w.cell_core;
  cell_core.assign(cells, 0);
  for (std::size_t c = 0; c < cells; ++c) {
    for (std::uint32_t s = grid.cell_begin(c); s < grid.cell_end(c); ++s) {
      cell_core[c] |= core[s];
      if (clique)
        cell_of[s] = static_cast<std::uint32_t>(c);
    }
  }
  DisjointSets& sets = w.sets;
  if (clique)  // cells without a core point are never linked
    sets.reset(cells, [&](std::size_t c) { return cell_core[c] != 0; });
  else
    sets.reset(n);
  for (std::size_t c = 0; c < cells; ++c) {
    const auto runs = grid.runs(c);
    const std::uint32_t a = grid.cell_begin(c);
    const std::uint32_t b = grid.cell_end(c);
    if (cell_core[c] != 0 && clique) {
      // Adjacent cells (within one cell on every axis) are linked forwards, farther ones
      // backwards: by then the adjacent links that join most far pairs are made, so most
      // far pairs are found joined already and need no distance test.
      std::uint32_t root = sets.find(static_cast<std::uint32_t>(c));
      const auto link = [&](std::uint32_t o) {   // o is not joined to c yet
        for (std::uint32_t s = a; s < b; ++s) {  // any close pair of core points links them
          if (core[s] == 0)
            continue;
          for (std::uint32_t t = grid.cell_begin(o); t < grid.cell_end(o); ++t) {
            if (core[t] != 0 && within(s, t)) {
              sets.unite(root, o);
              root = sets.find(root);
              return;
            }
          }
        }
      };
      // A run's super-row lies wholly before or after c's in the sweep, or is c's own. One
      // after c's holds adjacent cells only when the parity of c's row allows (the super-row
      // above an odd y holds y + 1, not y - 1), and only within one cell along x.
      const auto adjacent_possible = [](int d2, std::int32_t v) {
        return d2 == 0 || (d2 > 0 ? (v & 1) == 1 : (v & 1) == 0);
      };
      const std::int32_t cx = grid.cell_x(c);
      for (const auto& r : runs) {
        const int order = r.dz2 != 0 ? r.dz2 : r.dy2;  // < 0 before c's super-row, > 0 after
        if (order > 0) {
          if (!adjacent_possible(r.dy2, grid.cell_y(c)) ||
              !adjacent_possible(r.dz2, grid.cell_z(c)))
            continue;
          for (std::uint32_t o = r.first_cell; o < r.last_cell; ++o) {
            const std::int32_t ox = grid.cell_x(o);
            if (ox > cx + 1)
              break;
            if (ox >= cx - 1 && sets.apart(o, root) && grid.cell_reach(c, o) == 0)
              link(o);
          }
          continue;
        }
        // Most neighbours are joined already: they are passed over four at a time, before
        // their reach is computed.
        sets.for_each_apart(r.first_cell, r.last_cell, root, [&](std::uint32_t o) {
          const int reach = grid.cell_reach(c, o);  // 0 adjacent, 1 farther, 2 out of eps
          if (reach == (o > c ? 0 : 1))
            link(o);
          return root;
        });
      }
    } else if (cell_core[c] != 0) {
      // A coarse grid (a huge extent for eps): link core points pair by pair.
      for (const auto& r : runs) {
        for (std::uint32_t o = std::max<std::uint32_t>(r.first_cell, static_cast<std::uint32_t>(c));
             o < r.last_cell; ++o) {
          for (std::uint32_t s = a; s < b; ++s) {
            if (core[s] == 0)
              continue;
            for (std::uint32_t t = o == c ? s + 1 : grid.cell_begin(o); t < grid.cell_end(o); ++t) {
              if (core[t] != 0 && within(s, t))
                sets.unite(s, t);
            }
          }
        }
      }
    }
  }
  // 3. Border points: each non-core point joins the component of its nearest core point
  //    within eps (ties: the smaller input position). When every core cell around a group
  //    of cells belongs to one component, that component is the answer for all the group's
  //    non-core points within eps of any core point, and no nearest one is looked for.
  const auto root_of = [&](std::uint32_t s) {
    return clique ? sets.find(cell_of[s]) : sets.find(s);
  };
  std::vector<std::uint32_t>& joined = w.joined;
  joined.assign(n, none);  // a non-core point's component root
  std::vector<std::uint32_t>& near_cells = w.near_cells;
  for (std::size_t g0 = 0; g0 < cells;) {
    // The cells of one group share their runs: their candidates are gathered once.
    const std::size_t g1 = grid.group_end(g0);
    const std::uint32_t a = grid.cell_begin(g0);
    const std::uint32_t b = grid.cell_end(g1 - 1);
    const std::size_t c0 = g0;
    g0 = g1;
    if (std::all_of(core.begin() + a, core.begin() + b, [](std::uint8_t v) { return v != 0; }))
      continue;
    // The core cells of the runs (all within reach, a few beyond), and whether they are
    // all of one component.
    near_cells.clear();
    std::uint32_t one_root = none;
    bool one = clique;
    for (const auto& r : grid.runs(c0)) {
      for (std::uint32_t o = r.first_cell; o < r.last_cell; ++o) {
        if (cell_core[o] == 0)
          continue;
        near_cells.push_back(o);
        if (one) {
          const std::uint32_t root = sets.find(o);
          one = one_root == none || root == one_root;
          one_root = root;
        }
      }
    }
    if (near_cells.empty())
      continue;  // noise
    const float limit = static_cast<float>(eps2) + grid.band();
    for (std::uint32_t s = a; s < b; ++s) {
      if (core[s] != 0)
        continue;
      if (one) {
        // Of one component: is any core point within eps? (A core point in the point's own
        // clique cell is.)
        bool any = cell_core[cell_of[s]] != 0;
        for (std::size_t k = 0; k < near_cells.size() && !any; ++k) {
          const std::uint32_t o = near_cells[k];
          if (grid.cell_gap2(s, o) > limit)
            continue;
          for (std::uint32_t t = grid.cell_begin(o); t < grid.cell_end(o) && !any; ++t)
            any = core[t] != 0 && within(s, t);
        }
        if (any)
          joined[s] = one_root;
        continue;
      }
      // Candidates ranked in float; a float result near the best or near eps is decided in
      // double (ties in double go to the smaller input position).
      double best = std::numeric_limits<double>::infinity();
      float best_f = std::numeric_limits<float>::infinity();
      std::uint32_t best_pos = none, best_slot = none;
      for (const std::uint32_t o : near_cells) {
        // Cells farther than eps or the best so far are skipped.
        if (grid.cell_gap2(s, o) > std::min(limit, best_f + grid.band()))
          continue;
        for (std::uint32_t t = grid.cell_begin(o); t < grid.cell_end(o); ++t) {
          if (core[t] == 0)
            continue;
          const float f = grid.approx_d2(s, t);
          if (f > limit || f > best_f + grid.band())
            continue;
          const double d2 = grid.exact_d2(s, t);
          if (d2 > eps2 || d2 > best)
            continue;
          const std::uint32_t pos = in.position(grid.id_position(t));
          if (d2 < best || pos < best_pos) {
            best = d2;
            best_f = f;
            best_pos = pos;
            best_slot = t;
          }
        }
      }
      if (best_slot != none)
        joined[s] = root_of(best_slot);
    }
  }
  // 4. Labels: a core point takes its component, a border point the one it joined, the rest
  //    is noise.
  for (std::uint32_t s = 0; s < n; ++s) {
    const std::uint32_t at = in.position(grid.id_position(s));
    if (core[s] != 0)
      out.labels[at] = static_cast<std::int32_t>(root_of(s));
    else if (joined[s] != none)
      out.labels[at] = static_cast<std::int32_t>(joined[s]);
  }
  finish_clustering(out, cloud, in);
  return out;
}

}  // namespace detail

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
