// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/detail/simd.hpp>
#include <handpose/cloud/concept.hpp>
#include <handpose/search/nn_grid_layout.hpp>
#include <handpose/search/nn_scan.hpp>

namespace handpose::detail {

/// An exact bounded nearest-neighbour structure for the many queries of ICP: a dense voxel grid
/// of cell size c over a float copy of the points, in which every cell corner owns a block,
/// the 2 x 2 x 2 cells around it, stored contiguously (each point is copied into the 8 blocks
/// of its cell's corners).
///
/// A query at q lies within c/2 of its nearest corner on every axis, so that corner's block
/// holds every point within c/2 of q: a query whose answer lies that close (the common case
/// once ICP is under way) scans one contiguous run of points, with no per-cell work. A larger
/// bound (the previous correspondence moved with the model) visits the blocks of even corners,
/// which tile space; a query with no bound, or a loose one, grows a cube of such blocks; only
/// a query far off every point is left to the kd-tree. Points are stored relative to the grid
/// origin, so precision does not depend on where the cloud sits.
class NnGrid : public NnGridLayout {
 public:
  NnGrid() = default;

  /// Builds over cloud[ids] (all finite). Cells are a few typical point spacings wide, the
  /// spacing estimated from how many cells of a coarse grid the points occupy.
  /// `wide` = false keeps the baseline scan even on a CPU with AVX2 (tests compare the two).
  template <point_cloud Cloud>
  NnGrid(const Cloud& cloud, std::span<const std::uint32_t> ids, bool wide = true) {
    build(cloud, ids, wide);
  }

  /// Query in grid-local coordinates (point - origin()), in float.
  struct Query {
    float x, y, z;
  };

  enum class Outcome : std::uint8_t {
    found,     ///< best holds the nearest point strictly inside the bound, or the bound stays
    too_wide,  ///< the bound reaches too far (or there is none): use the kd-tree
  };

  /// Nearest point strictly closer than best_d2 (in/out, squared, grid-local units).
  /// On `found`, best_d2/best are updated only when a closer point exists.
  /// `seed_ring` caps the growing cube (in blocks) before the kd-tree is asked: small when the
  /// kd-tree index exists anyway, larger when asking it would mean building it.
  Outcome nearest_within(const Query& q, float& best_d2, Point& best,
                         int seed_ring = max_seed_ring) const {
#if HANDPOSE_NN_GRID_DISPATCH
    if (wide_)
      return search_avx2(q, best_d2, best, seed_ring);
#endif
    return search<simd_lanes>(q, best_d2, best, seed_ring);
  }

 private:
  // Cells are this many typical spacings wide; a wide query may visit this many blocks.
  // (Larger cells scan more points per query but leave fewer queries to the rows of cells.)
  static constexpr double cells_per_spacing = 4.5;
  // A bound within max_ring blocks (and 2 seed_ring) is searched directly; otherwise the search
  // grows a cube up to seed_ring blocks; beyond that the kd-tree answers.
  static constexpr int max_seed_ring = 4;
  static constexpr int max_ring = 4;
  // A ball spanning at most this many cells along every axis is searched by rows of cells.
  static constexpr int max_cell_span = 4;
#if defined(__AVX2__)
  static constexpr int simd_lanes = 8;
#else
  static constexpr int simd_lanes = 4;
#endif

#if HANDPOSE_NN_GRID_DISPATCH
  // The whole search compiled for AVX2, its scans inlined (flatten): chosen at run time, the
  // library itself being built for the baseline ISA.
  [[gnu::target("avx2"), gnu::noinline, gnu::flatten]] Outcome search_avx2(const Query& q,
                                                                           float& best_d2,
                                                                           Point& best,
                                                                           int seed_ring) const {
    return search<8>(q, best_d2, best, seed_ring);
  }
#endif

  // nearest_within() with scans of W float lanes.
  template <int W>
  Outcome search(const Query& q, float& best_d2, Point& best, int seed_ring) const {
    if (by_block_.ids.empty())
      return Outcome::found;
    // The nearest corner and how far the query sits from it (<= c/2 inside the grid).
    const int kx = floor_int(q.x * inv_cell_ + 0.5f);
    const int ky = floor_int(q.y * inv_cell_ + 0.5f);
    const int kz = floor_int(q.z * inv_cell_ + 0.5f);
    const bool inside =
        kx >= 0 && ky >= 0 && kz >= 0 && kx < corners_[0] && ky < corners_[1] && kz < corners_[2];
    if (inside) {
      // Scan the nearest corner's block first: it often holds a point within its reach even
      // when the bound passed in is loose, and then the answer is exact at once.
      const float off = std::max({std::abs(q.x - static_cast<float>(kx) * cell_),
                                  std::abs(q.y - static_cast<float>(ky) * cell_),
                                  std::abs(q.z - static_cast<float>(kz) * cell_)});
      const float reach = cell_ - off;  // the block holds every point within `reach` of q
      const std::size_t c = corner_index(kx, ky, kz);
      scan<W, 2>(by_block_, q, start_[c], start_[c + 1], best_d2, best);
      if (best_d2 <= reach * reach)
        return Outcome::found;
      // Just beyond the block's reach (the usual miss): the rows of cells the ball around
      // the best so far touches, leaving out the block's own cells.
      if (scan_cells<W>(q, best_d2, best, kx, ky, kz))
        return Outcome::found;
    }
    // A wider bound: the blocks of even corners tile space (corner 2b covers cells 2b-1, 2b).
    const int hx = block_of(q.x);
    const int hy = block_of(q.y);
    const int hz = block_of(q.z);
    const float r = std::sqrt(best_d2);
    const int span = 2 * std::min(max_ring, 2 * seed_ring);
    if (std::isfinite(r) && block_of(q.x + r) - block_of(q.x - r) <= span &&
        block_of(q.y + r) - block_of(q.y - r) <= span &&
        block_of(q.z + r) - block_of(q.z - r) <= span) {
      scan_blocks<W>(q, block_of(q.x - r), block_of(q.x + r), block_of(q.y - r), block_of(q.y + r),
                     block_of(q.z - r), block_of(q.z + r), best_d2, best);
      return Outcome::found;
    }
    // No candidate, or a loose one: grow a cube of blocks around the query's block until the
    // best point found lies inside the ball the cube contains (a cube of radius R blocks holds
    // the ball of radius (2R - 1) c around the query); the loose bound still prunes. A query
    // farther than that from every point's bounding box goes to the kd-tree at once.
    const float widest = static_cast<float>(2 * seed_ring - 1) * cell_;
    const auto outside = [](float v, float hi) { return v < 0.0f ? -v : (v > hi ? v - hi : 0.0f); };
    const float ox = outside(q.x, extent_[0]);
    const float oy = outside(q.y, extent_[1]);
    const float oz = outside(q.z, extent_[2]);
    if (ox * ox + oy * oy + oz * oz > widest * widest)
      return Outcome::too_wide;
    int inner = -1;  // the cube already scanned: radius `inner` blocks (none yet)
    for (int R = 1; R <= seed_ring; R *= 2) {
      scan_blocks<W>(q, hx - R, hx + R, hy - R, hy + R, hz - R, hz + R, best_d2, best, hx, hy, hz,
                     inner);
      inner = R;
      const float covered = static_cast<float>(2 * R - 1) * cell_;
      if (best_d2 <= covered * covered)
        return Outcome::found;
    }
    return Outcome::too_wide;
  }

  // Scans the blocks in [x0, x1] x [y0, y1] x [z0, z1] (clipped to the grid) that can hold a
  // point closer than the current best, leaving out the cube of radius `skip` blocks around
  // block (cx, cy, cz) when skip >= 0 (already scanned by a smaller cube).
  template <int W>
  void scan_blocks(const Query& q, int x0, int x1, int y0, int y1, int z0, int z1, float& best_d2,
                   Point& best, int cx = 0, int cy = 0, int cz = 0, int skip = -1) const {
    x0 = std::max(x0, 0);
    y0 = std::max(y0, 0);
    z0 = std::max(z0, 0);
    x1 = std::min(x1, last_block(0));
    y1 = std::min(y1, last_block(1));
    z1 = std::min(z1, last_block(2));
    for (int bz = z0; bz <= z1; ++bz) {
      const float dz = block_gap(q.z, bz);
      if (dz * dz >= best_d2)
        continue;
      for (int by = y0; by <= y1; ++by) {
        const float dy = block_gap(q.y, by);
        if (dz * dz + dy * dy >= best_d2)
          continue;
        const bool row_inside = skip >= 0 && std::abs(by - cy) <= skip && std::abs(bz - cz) <= skip;
        for (int bx = x0; bx <= x1; ++bx) {
          if (row_inside && std::abs(bx - cx) <= skip) {
            bx = cx + skip;  // jump over the scanned cube
            continue;
          }
          const float dx = block_gap(q.x, bx);
          if (dx * dx + dy * dy + dz * dz >= best_d2)
            continue;
          const std::size_t c = corner_index(2 * bx, 2 * by, 2 * bz);
          if (start_[c] != start_[c + 1])
            scan<W, 2>(by_block_, q, start_[c], start_[c + 1], best_d2, best);
        }
      }
    }
  }

  // Scans, row by row, the cells within sqrt(best_d2) of q except those of corner (kx, ky,
  // kz)'s block (already scanned). False, having scanned nothing, when the ball spans more
  // than max_cell_span cells along an axis: the block search is cheaper then.
  template <int W>
  bool scan_cells(const Query& q, float& best_d2, Point& best, int kx, int ky, int kz) const {
    const float r = std::sqrt(best_d2);
    const int x0 = std::max(floor_int((q.x - r) * inv_cell_), 0);
    const int x1 = std::min(floor_int((q.x + r) * inv_cell_), cells_[0] - 1);
    const int y0 = std::max(floor_int((q.y - r) * inv_cell_), 0);
    const int y1 = std::min(floor_int((q.y + r) * inv_cell_), cells_[1] - 1);
    const int z0 = std::max(floor_int((q.z - r) * inv_cell_), 0);
    const int z1 = std::min(floor_int((q.z + r) * inv_cell_), cells_[2] - 1);
    if (!(r < 1e30f) || x1 - x0 >= max_cell_span || y1 - y0 >= max_cell_span ||
        z1 - z0 >= max_cell_span) {
      return false;
    }
    std::array<float, max_cell_span> gx{};
    std::array<float, max_cell_span> gy{};
    for (int x = x0; x <= x1; ++x) {
      const float g = cell_gap(q.x, x, 0);
      gx[static_cast<std::size_t>(x - x0)] = g * g;
    }
    for (int y = y0; y <= y1; ++y) {
      const float g = cell_gap(q.y, y, 1);
      gy[static_cast<std::size_t>(y - y0)] = g * g;
    }
    const auto sx = static_cast<std::size_t>(cells_[0]);
    const auto sy = static_cast<std::size_t>(cells_[1]);
    for (int z = z0; z <= z1; ++z) {
      const float gz = cell_gap(q.z, z, 2);
      const float dz2 = gz * gz;
      if (dz2 >= best_d2)
        continue;
      const bool block_z = z >= kz - 1 && z <= kz;
      for (int y = y0; y <= y1; ++y) {
        const float dyz = dz2 + gy[static_cast<std::size_t>(y - y0)];
        if (dyz >= best_d2)
          continue;
        // The row's cells the ball still reaches, leaving out the block's (kx-1, kx).
        const bool block_row = block_z && y >= ky - 1 && y <= ky;
        const std::size_t row =
            (static_cast<std::size_t>(z) * sy + static_cast<std::size_t>(y)) * sx;
        int a = x0;
        while (a <= x1 && dyz + gx[static_cast<std::size_t>(a - x0)] >= best_d2)
          ++a;
        int b = x1;
        while (b >= a && dyz + gx[static_cast<std::size_t>(b - x0)] >= best_d2)
          --b;
        if (a > b)
          continue;
        const auto run = [&](int from, int to) {
          const std::uint32_t first = cell_start_[row + static_cast<std::size_t>(from)];
          const std::uint32_t last = cell_start_[row + static_cast<std::size_t>(to) + 1];
          if (first != last)
            scan<W, 1>(by_cell_, q, first, last, best_d2, best);
        };
        if (!block_row) {
          run(a, b);
        } else {
          if (a <= kx - 2)
            run(a, std::min(b, kx - 2));
          if (b >= kx + 1)
            run(std::max(a, kx + 1), b);
        }
      }
    }
    return true;
  }

  // The nearest of slots [first, last) of `s` strictly closer than best_d2 (nn_scan.hpp).
  template <int W, int A>
  void scan(const Slots& s, const Query& q, std::uint32_t first, std::uint32_t last, float& best_d2,
            Point& best) const {
    std::size_t k = 0;
    if (nn_scan_lanes<W, A>(s, q, first, last, best_d2, k))
      best = Point{s.xs[k], s.ys[k], s.zs[k], s.ids[k]};
  }
};

}  // namespace handpose::detail
