// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

// Exact DBSCAN on an EpsGrid, in its four steps: core points, the components of linked core
// points, border points, labels. cluster_dbscan() and euclidean_clusters() (dbscan.hpp) are
// built on it.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include <handpose/cloud/concept.hpp>
#include <handpose/detail/parallel.hpp>
#include <handpose/segmentation/common.hpp>
#include <handpose/segmentation/disjoint_sets.hpp>
#include <handpose/segmentation/eps_grid.hpp>

namespace handpose::detail {

/// DBSCAN's buffers, kept between calls by a ClusterWorkspace.
struct DbscanScratch {
  EpsGrid grid;
  DisjointSets sets;
  std::vector<std::uint8_t> core, cell_core;
  std::vector<std::uint32_t> cell_of, joined, near_cells;
};

/// One DBSCAN over the points of a built grid (slots in grid order), on a scratch's buffers.
class DbscanRun {
 public:
  DbscanRun(const FiniteInput& in, double eps, std::size_t min_points, int num_threads,
            DbscanScratch& w)
      : in_(in),
        grid_(w.grid),
        w_(w),
        eps2_(eps * eps),
        min_points_(min_points),
        num_threads_(num_threads),
        n_(in.ids.size()),
        cells_(w.grid.cell_count()),
        clique_(w.grid.clique_cells()) {}

  /// Core points: a clique cell with min_points points is core at once; a cell whose whole
  /// neighbourhood holds fewer than min_points points has none; otherwise count, nearest rows
  /// first, stopping once min_points is reached.
  void mark_core_points() {
    std::vector<std::uint8_t>& core = w_.core;
    core.assign(n_, 0);
    const auto dense = [&](std::size_t c) {
      return clique_ && grid_.cell_end(c) - grid_.cell_begin(c) >= min_points_;
    };
    for (std::size_t c = 0; c < cells_; ++c) {
      if (dense(c))
        std::fill(core.begin() + grid_.cell_begin(c), core.begin() + grid_.cell_end(c), 1);
    }
    // Cells are processed in fixed chunks (the same work split for every thread count).
    constexpr std::size_t chunk = 256;
    for_each_block(cells_, chunk, num_threads_,
                   [&](std::size_t first, std::size_t last, std::size_t) {
                     for (std::size_t c = first; c < last; ++c) {
                       if (!dense(c))
                         count_core(c, grid_.runs(c));
                     }
                   });
  }

  /// Clusters: the connected components of core points linked within eps (the core points of
  /// a clique cell are linked already, so its cell is the node; two cells are linked by any
  /// close pair of their core points).
  void link_core_points() {
    index_core_cells();
    if (clique_)  // cells without a core point are never linked
      w_.sets.reset(cells_, [&](std::size_t c) { return w_.cell_core[c] != 0; });
    else
      w_.sets.reset(n_);
    for (std::size_t c = 0; c < cells_; ++c) {
      if (w_.cell_core[c] == 0)
        continue;
      if (clique_)
        link_cell(static_cast<std::uint32_t>(c));
      else
        link_core_pairs(static_cast<std::uint32_t>(c));
    }
  }

  /// Border points: each non-core point joins the component of its nearest core point within
  /// eps (ties: the smaller input position). When every core cell around a group of cells
  /// belongs to one component, that component is the answer for all the group's non-core
  /// points within eps of any core point, and no nearest one is looked for.
  void join_border_points() {
    w_.joined.assign(n_, none);  // a non-core point's component root
    for (std::size_t g0 = 0; g0 < cells_;) {
      const std::size_t g1 = grid_.group_end(g0);
      join_group(g0, g1);
      g0 = g1;
    }
  }

  /// Labels: a core point takes its component, a border point the one it joined, the rest
  /// is noise (components keyed by their root; finish_clustering() orders them).
  void write_labels(std::vector<std::int32_t>& labels) {
    for (std::uint32_t s = 0; s < n_; ++s) {
      const std::uint32_t at = in_.position(grid_.id_position(s));
      if (w_.core[s] != 0)
        labels[at] = static_cast<std::int32_t>(root_of(s));
      else if (w_.joined[s] != none)
        labels[at] = static_cast<std::int32_t>(w_.joined[s]);
    }
  }

 private:
  static constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();

  [[nodiscard]] std::pair<std::uint32_t, std::uint32_t> slots(const EpsGrid::Run& r) const {
    return {grid_.cell_begin(r.first_cell), grid_.cell_begin(r.last_cell)};
  }
  [[nodiscard]] bool within(std::uint32_t s, std::uint32_t t) const { return grid_.within(s, t); }
  std::uint32_t root_of(std::uint32_t s) {
    return clique_ ? w_.sets.find(w_.cell_of[s]) : w_.sets.find(s);
  }

  /// The core test of cell c's points against the points of its runs.
  void count_core(std::size_t c, std::span<const EpsGrid::Run> runs) {
    std::size_t around = 0;
    for (const auto& r : runs)
      around += slots(r).second - slots(r).first;
    const std::size_t min_points = min_points_;  // locals: a byte store may alias any member
    if (around < min_points)
      return;
    const EpsGrid& grid = grid_;
    std::uint8_t* core = w_.core.data();
    for (std::uint32_t s = grid.cell_begin(c); s < grid.cell_end(c); ++s)
      core[s] = grid.count_within(s, runs, min_points) >= min_points ? 1 : 0;
  }

  /// Which cells hold a core point, and (clique cells) each slot's cell.
  void index_core_cells() {
    w_.cell_of.resize(clique_ ? n_ : 0);
    w_.cell_core.assign(cells_, 0);
    for (std::size_t c = 0; c < cells_; ++c) {
      for (std::uint32_t s = grid_.cell_begin(c); s < grid_.cell_end(c); ++s) {
        w_.cell_core[c] |= w_.core[s];
        if (clique_)
          w_.cell_of[s] = static_cast<std::uint32_t>(c);
      }
    }
  }

  /// Links clique cell c to cell o when any pair of their core points is within eps; returns
  /// c's root after.
  std::uint32_t link_if_close(std::uint32_t c, std::uint32_t o, std::uint32_t root) {
    for (std::uint32_t s = grid_.cell_begin(c); s < grid_.cell_end(c); ++s) {
      if (w_.core[s] == 0)
        continue;
      for (std::uint32_t t = grid_.cell_begin(o); t < grid_.cell_end(o); ++t) {
        if (w_.core[t] != 0 && within(s, t)) {
          w_.sets.unite(root, o);
          return w_.sets.find(root);
        }
      }
    }
    return root;
  }

  /// Links core clique cell c to the cells of its runs. Adjacent cells (within one cell on
  /// every axis) are linked forwards, farther ones backwards: by then the adjacent links that
  /// join most far pairs are made, so most far pairs are found joined already and need no
  /// distance test.
  void link_cell(std::uint32_t c) {
    DisjointSets& sets = w_.sets;
    std::uint32_t root = sets.find(c);
    // A run's super-row lies wholly before or after c's in the sweep, or is c's own. One after
    // c's holds adjacent cells only when the parity of c's row allows (the super-row above an
    // odd y holds y + 1, not y - 1), and only within one cell along x.
    const auto adjacent_possible = [](int d2, std::int32_t v) {
      return d2 == 0 || (d2 > 0 ? (v & 1) == 1 : (v & 1) == 0);
    };
    const std::int32_t cx = grid_.cell_x(c);
    for (const auto& r : grid_.runs(c)) {
      const int order = r.dz2 != 0 ? r.dz2 : r.dy2;  // < 0 before c's super-row, > 0 after
      if (order > 0) {
        if (!adjacent_possible(r.dy2, grid_.cell_y(c)) ||
            !adjacent_possible(r.dz2, grid_.cell_z(c)))
          continue;
        for (std::uint32_t o = r.first_cell; o < r.last_cell; ++o) {
          const std::int32_t ox = grid_.cell_x(o);
          if (ox > cx + 1)
            break;
          if (ox >= cx - 1 && sets.apart(o, root) && grid_.cell_reach(c, o) == 0)
            root = link_if_close(c, o, root);
        }
        continue;
      }
      // Most neighbours are joined already: they are passed over four at a time, before their
      // reach is computed.
      sets.for_each_apart(r.first_cell, r.last_cell, root, [&](std::uint32_t o) {
        const int reach = grid_.cell_reach(c, o);  // 0 adjacent, 1 farther, 2 out of eps
        if (reach == (o > c ? 0 : 1))
          root = link_if_close(c, o, root);
        return root;
      });
    }
  }

  /// A coarse grid (a huge extent for eps): links cell c's core points to those of its runs
  /// pair by pair.
  void link_core_pairs(std::uint32_t c) {
    const std::uint32_t a = grid_.cell_begin(c);
    const std::uint32_t b = grid_.cell_end(c);
    for (const auto& r : grid_.runs(c)) {
      for (std::uint32_t o = std::max<std::uint32_t>(r.first_cell, c); o < r.last_cell; ++o) {
        for (std::uint32_t s = a; s < b; ++s) {
          if (w_.core[s] == 0)
            continue;
          for (std::uint32_t t = o == c ? s + 1 : grid_.cell_begin(o); t < grid_.cell_end(o); ++t) {
            if (w_.core[t] != 0 && within(s, t))
              w_.sets.unite(s, t);
          }
        }
      }
    }
  }

  /// The border points of the group of cells [g0, g1), which share their runs: their core
  /// cells are gathered once.
  void join_group(std::size_t g0, std::size_t g1) {
    const std::uint32_t a = grid_.cell_begin(g0);
    const std::uint32_t b = grid_.cell_end(g1 - 1);
    const auto& core = w_.core;
    if (std::all_of(core.begin() + a, core.begin() + b, [](std::uint8_t v) { return v != 0; }))
      return;
    // The core cells of the runs (all within reach, a few beyond), and whether they are all
    // of one component.
    std::vector<std::uint32_t>& near_cells = w_.near_cells;
    near_cells.clear();
    std::uint32_t one_root = none;
    bool one = clique_;
    for (const auto& r : grid_.runs(g0)) {
      for (std::uint32_t o = r.first_cell; o < r.last_cell; ++o) {
        if (w_.cell_core[o] == 0)
          continue;
        near_cells.push_back(o);
        if (one) {
          const std::uint32_t root = w_.sets.find(o);
          one = one_root == none || root == one_root;
          one_root = root;
        }
      }
    }
    if (near_cells.empty())
      return;  // noise
    for (std::uint32_t s = a; s < b; ++s) {
      if (core[s] != 0)
        continue;
      if (one) {
        if (any_core_within(s))
          w_.joined[s] = one_root;
        continue;
      }
      const std::uint32_t slot = nearest_core(s);
      if (slot != none)
        w_.joined[s] = root_of(slot);
    }
  }

  /// Whether any core point lies within eps of slot s (a core point in s's own clique cell
  /// does), among the gathered near cells.
  [[nodiscard]] bool any_core_within(std::uint32_t s) const {
    const float limit = static_cast<float>(eps2_) + grid_.band();
    bool any = w_.cell_core[w_.cell_of[s]] != 0;
    for (std::size_t k = 0; k < w_.near_cells.size() && !any; ++k) {
      const std::uint32_t o = w_.near_cells[k];
      if (grid_.cell_gap2(s, o) > limit)
        continue;
      for (std::uint32_t t = grid_.cell_begin(o); t < grid_.cell_end(o) && !any; ++t)
        any = w_.core[t] != 0 && within(s, t);
    }
    return any;
  }

  /// The slot of the core point nearest to slot s within eps, or none. Candidates are ranked
  /// in float; a float result near the best or near eps is decided in double (ties in double
  /// go to the smaller input position).
  [[nodiscard]] std::uint32_t nearest_core(std::uint32_t s) const {
    const float limit = static_cast<float>(eps2_) + grid_.band();
    double best = std::numeric_limits<double>::infinity();
    float best_f = std::numeric_limits<float>::infinity();
    std::uint32_t best_pos = none, best_slot = none;
    for (const std::uint32_t o : w_.near_cells) {
      // Cells farther than eps or the best so far are skipped.
      if (grid_.cell_gap2(s, o) > std::min(limit, best_f + grid_.band()))
        continue;
      for (std::uint32_t t = grid_.cell_begin(o); t < grid_.cell_end(o); ++t) {
        if (w_.core[t] == 0)
          continue;
        const float f = grid_.approx_d2(s, t);
        if (f > limit || f > best_f + grid_.band())
          continue;
        const double d2 = grid_.exact_d2(s, t);
        if (d2 > eps2_ || d2 > best)
          continue;
        const std::uint32_t pos = in_.position(grid_.id_position(t));
        if (d2 < best || pos < best_pos) {
          best = d2;
          best_f = f;
          best_pos = pos;
          best_slot = t;
        }
      }
    }
    return best_slot;
  }

  const FiniteInput& in_;
  const EpsGrid& grid_;
  DbscanScratch& w_;
  double eps2_;
  std::size_t min_points_;
  int num_threads_;
  std::size_t n_, cells_;
  bool clique_;
};

/// Exact DBSCAN on the grid; labels per position in the input, -1 noise.
template <point_cloud Cloud>
Clustering dbscan(const Cloud& cloud, const FiniteInput& in, double eps, std::size_t min_points,
                  int num_threads, DbscanScratch& w) {
  Clustering out;
  out.labels.assign(in.input_size, -1);
  if (!in.ids.empty()) {
    w.grid.build(cloud, in.ids, eps);
    DbscanRun run(in, eps, min_points, num_threads, w);
    run.mark_core_points();
    run.link_core_points();
    run.join_border_points();
    run.write_labels(out.labels);
  }
  finish_clustering(out, cloud, in);
  return out;
}

}  // namespace handpose::detail
