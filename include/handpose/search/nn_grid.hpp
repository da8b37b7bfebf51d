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

// x86-64 builds for the baseline ISA also carry an AVX2 scan, chosen at run time.
#if !defined(HANDPOSE_NN_GRID_DISPATCH)
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(__AVX2__)
#define HANDPOSE_NN_GRID_DISPATCH 1
#else
#define HANDPOSE_NN_GRID_DISPATCH 0
#endif
#endif

namespace handpose::detail {

// W float lanes and their masks (detail/simd.hpp).
template <int W>
struct NnGridLanes;
template <>
struct NnGridLanes<4> {
  using f = simd::f4;
  using i = simd::i4;
};
template <>
struct NnGridLanes<8> {
  using f = simd::f8;
  using i = simd::i8;
};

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
class NnGrid {
 public:
  struct Point {
    float x, y, z;
    std::uint32_t id;  ///< index into the cloud
  };

  NnGrid() = default;

  /// Builds over cloud[ids] (all finite). Cells are a few typical point spacings wide, the
  /// spacing estimated from how many cells of a coarse grid the points occupy.
  /// `wide` = false keeps the baseline scan even on a CPU with AVX2 (tests compare the two).
  template <point_cloud Cloud>
  NnGrid(const Cloud& cloud, std::span<const std::uint32_t> ids, bool wide = true) {
    build(cloud, ids, wide);
  }

  /// Rebuilds over cloud[ids], reusing this grid's memory: a caller that builds frame after
  /// frame (or recycles a grid, as IcpTarget does through IcpTargetMemory) allocates only
  /// when a cloud outgrows the last one.
  template <point_cloud Cloud>
  void build(const Cloud& cloud, std::span<const std::uint32_t> ids, bool wide = true) {
#if HANDPOSE_NN_GRID_DISPATCH
    __builtin_cpu_init();
    wide_ = wide && __builtin_cpu_supports("avx2");
#else
    (void)wide;
#endif
    const std::size_t n = ids.size();
    // `pad` far sentinels at the ends keep the wide scans in bounds; they never win.
    constexpr float far = 3.0e18f;
    start_.clear();
    by_block_.clear();
    by_cell_.clear();
    cells_ = {0, 0, 0};
    corners_ = {0, 0, 0};
    if (n == 0)
      return;
    Eigen::AlignedBox3d box;
    for (const std::uint32_t id : ids)
      box.extend(point3d(cloud, id));
    const Eigen::Vector3d lo = box.min(), hi = box.max();
    const Eigen::Vector3d extent = (hi - lo).cwiseMax(Eigen::Vector3d::Constant(1e-9));
    const double spacing = estimate_spacing(cloud, ids, lo, extent);
    double cell = std::max(spacing * cells_per_spacing, 1e-6 * extent.maxCoeff());
    // Keep the dense corner table O(n): at most max(2 n, 4096) corners.
    const double max_corners = std::max(2.0 * static_cast<double>(n), 4096.0);
    for (;;) {
      const double corners = (std::floor(extent.x() / cell) + 2.0) *
                             (std::floor(extent.y() / cell) + 2.0) *
                             (std::floor(extent.z() / cell) + 2.0);
      if (corners <= max_corners)
        break;
      cell *= std::cbrt(corners / max_corners) * 1.01;
    }
    origin_ = lo;
    extent_ = {static_cast<float>(hi.x() - lo.x()), static_cast<float>(hi.y() - lo.y()),
               static_cast<float>(hi.z() - lo.z())};
    cell_ = static_cast<float>(cell);
    inv_cell_ = 1.0f / cell_;
    cells_ = {static_cast<int>(extent.x() / cell) + 1, static_cast<int>(extent.y() / cell) + 1,
              static_cast<int>(extent.z() / cell) + 1};
    corners_ = {cells_[0] + 1, cells_[1] + 1, cells_[2] + 1};
    // 1. Counting sort of the points by cell (cells x-fastest).
    const std::size_t cell_count = static_cast<std::size_t>(cells_[0]) *
                                   static_cast<std::size_t>(cells_[1]) *
                                   static_cast<std::size_t>(cells_[2]);
    auto& key = key_;
    auto& cell_start = cell_start_;
    auto& local = points_;  // each point's grid-local copy, then (below) in cell order
    key.resize(n);
    local.resize(2 * n);
    cell_start.assign(cell_count + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d p = point3d(cloud, ids[i]) - lo;
      local[i] = Point{static_cast<float>(p.x()), static_cast<float>(p.y()),
                       static_cast<float>(p.z()), ids[i]};
      const int cx = std::clamp(floor_int(local[i].x * inv_cell_), 0, cells_[0] - 1);
      const int cy = std::clamp(floor_int(local[i].y * inv_cell_), 0, cells_[1] - 1);
      const int cz = std::clamp(floor_int(local[i].z * inv_cell_), 0, cells_[2] - 1);
      key[i] = static_cast<std::uint32_t>(
          (static_cast<std::size_t>(cz) * static_cast<std::size_t>(cells_[1]) +
           static_cast<std::size_t>(cy)) *
              static_cast<std::size_t>(cells_[0]) +
          static_cast<std::size_t>(cx));
      ++cell_start[key[i] + 1];
    }
    for (std::size_t c = 0; c < cell_count; ++c)
      cell_start[c + 1] += cell_start[c];
    // The points in cell order go into the second half of the same buffer.
    const auto sorted = local.begin() + static_cast<std::ptrdiff_t>(n);
    fill_.assign(cell_start.begin(), cell_start.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      sorted[fill_[key[i]]++] = local[i];
    // The points in cell order, kept for the few queries the nearest corner's block cannot
    // answer: a row of cells along x is one run.
    by_cell_.xs.assign(n + pad, far);
    by_cell_.ys.assign(n + pad, far);
    by_cell_.zs.assign(n + pad, far);
    by_cell_.ids.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      const Point& pt = sorted[static_cast<std::ptrdiff_t>(k)];
      by_cell_.xs[k] = pt.x;
      by_cell_.ys[k] = pt.y;
      by_cell_.zs[k] = pt.z;
      by_cell_.ids[k] = pt.id;
    }
    // 2. Every corner's block: the cells (x-1..x, y-1..y, z-1..z). Cells x-1 and x of one
    //    (y, z) row are contiguous in the sorted order, so a block is 4 runs, copied in corner
    //    order (sequential writes).
    const std::size_t corner_count = static_cast<std::size_t>(corners_[0]) *
                                     static_cast<std::size_t>(corners_[1]) *
                                     static_cast<std::size_t>(corners_[2]);
    start_.assign(corner_count + 1, 0);
    const auto run = [&](int x, int y, int z) -> std::pair<std::uint32_t, std::uint32_t> {
      if (y < 0 || z < 0 || y >= cells_[1] || z >= cells_[2])
        return {0, 0};
      const std::size_t row = (static_cast<std::size_t>(z) * static_cast<std::size_t>(cells_[1]) +
                               static_cast<std::size_t>(y)) *
                              static_cast<std::size_t>(cells_[0]);
      const int lo_cell = std::max(x - 1, 0);
      const int hi_cell = std::min(x, cells_[0] - 1);
      return {cell_start[row + static_cast<std::size_t>(lo_cell)],
              cell_start[row + static_cast<std::size_t>(hi_cell) + 1]};
    };
    // Visits every corner in storage order with the runs of its block.
    const auto for_each_run = [&](const auto& fn) {
      for (int z = 0; z < corners_[2]; ++z) {
        for (int y = 0; y < corners_[1]; ++y) {
          for (int x = 0; x < corners_[0]; ++x) {
            for (int d = 0; d < 4; ++d) {
              const auto [a, b] = run(x, y - (d & 1), z - (d >> 1));
              fn(corner_index(x, y, z), a, b);
            }
          }
        }
      }
    };
    std::uint32_t total = 0;
    for_each_run([&](std::size_t corner, std::uint32_t a, std::uint32_t b) {
      total += b - a;
      start_[corner + 1] = total;
    });
    by_block_.xs.assign(total + pad, far);
    by_block_.ys.assign(total + pad, far);
    by_block_.zs.assign(total + pad, far);
    by_block_.ids.assign(total, 0);
    std::uint32_t slot = 0;
    for_each_run([&](std::size_t, std::uint32_t a, std::uint32_t b) {
      for (std::uint32_t k = a; k < b; ++k, ++slot) {  // runs are short: no memcpy calls
        by_block_.xs[slot] = by_cell_.xs[k];
        by_block_.ys[slot] = by_cell_.ys[k];
        by_block_.zs[slot] = by_cell_.zs[k];
        by_block_.ids[slot] = by_cell_.ids[k];
      }
    });
  }

  [[nodiscard]] bool empty() const noexcept {
    return by_block_.ids.empty();
  }
  /// Bytes this grid holds (its storage and build scratch).
  [[nodiscard]] std::size_t capacity_bytes() const noexcept {
    return by_block_.capacity_bytes() + by_cell_.capacity_bytes() +
           (start_.capacity() + key_.capacity() + cell_start_.capacity() + fill_.capacity()) *
               sizeof(std::uint32_t) +
           points_.capacity() * sizeof(Point) + occupied_.capacity();
  }
  [[nodiscard]] const Eigen::Vector3d& origin() const noexcept {
    return origin_;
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
      scan<2>(by_block_, q, start_[c], start_[c + 1], best_d2, best);
      if (best_d2 <= reach * reach)
        return Outcome::found;
      // Just beyond the block's reach (the usual miss): the rows of cells the ball around
      // the best so far touches, leaving out the block's own cells.
      if (scan_cells(q, best_d2, best, kx, ky, kz))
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
      scan_blocks(q, block_of(q.x - r), block_of(q.x + r), block_of(q.y - r), block_of(q.y + r),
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
      scan_blocks(q, hx - R, hx + R, hy - R, hy + R, hz - R, hz + R, best_d2, best, hx, hy, hz,
                  inner);
      inner = R;
      const float covered = static_cast<float>(2 * R - 1) * cell_;
      if (best_d2 <= covered * covered)
        return Outcome::found;
    }
    return Outcome::too_wide;
  }

 private:
  // A typical nearest-neighbour distance: the points occupy K cells of a coarse grid (64 along
  // the longest side); spread over them, each point has an area of K c^2 / n, so the spacing
  // is about c sqrt(K / n). Right for sampled surfaces (what depth cameras give), within a
  // small factor for curves and volumes, which only changes the cell size, never a result.
  template <point_cloud Cloud>
  double estimate_spacing(const Cloud& cloud, std::span<const std::uint32_t> ids,
                          const Eigen::Vector3d& lo, const Eigen::Vector3d& extent) {
    const double c = extent.maxCoeff() / 64.0;
    std::array<int, 3> dims{};
    for (int a = 0; a < 3; ++a) {
      dims[static_cast<std::size_t>(a)] = std::min(64, static_cast<int>(extent[a] / c) + 1);
    }
    auto& occupied = occupied_;
    occupied.assign(static_cast<std::size_t>(dims[0]) * dims[1] * dims[2], 0);
    std::size_t k = 0;
    for (const std::uint32_t id : ids) {
      const Eigen::Vector3d p = (point3d(cloud, id) - lo) / c;
      const int x = std::min(dims[0] - 1, static_cast<int>(p.x()));
      const int y = std::min(dims[1] - 1, static_cast<int>(p.y()));
      const int z = std::min(dims[2] - 1, static_cast<int>(p.z()));
      auto& o = occupied[(static_cast<std::size_t>(z) * static_cast<std::size_t>(dims[1]) +
                          static_cast<std::size_t>(y)) *
                             static_cast<std::size_t>(dims[0]) +
                         static_cast<std::size_t>(x)];
      k += o == 0 ? 1 : 0;
      o = 1;
    }
    return c * std::sqrt(static_cast<double>(k) / static_cast<double>(ids.size()));
  }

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
  static constexpr std::uint32_t pad = 16;  // points per scan step (at most), and far sentinels

  // Scans the blocks in [x0, x1] x [y0, y1] x [z0, z1] (clipped to the grid) that can hold a
  // point closer than the current best, leaving out the cube of radius `skip` blocks around
  // block (cx, cy, cz) when skip >= 0 (already scanned by a smaller cube).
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
            scan<2>(by_block_, q, start_[c], start_[c + 1], best_d2, best);
        }
      }
    }
  }

  // Scans, row by row, the cells within sqrt(best_d2) of q except those of corner (kx, ky,
  // kz)'s block (already scanned). False, having scanned nothing, when the ball spans more
  // than max_cell_span cells along an axis: the block search is cheaper then.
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
            scan<1>(by_cell_, q, first, last, best_d2, best);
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
  // Distance along an axis from v to cell i (the outer cells reach on past the grid: points
  // are clamped into them).
  [[nodiscard]] float cell_gap(float v, int i, int axis) const {
    const float lo = static_cast<float>(i) * cell_;
    const float hi = lo + cell_;
    if (v < lo && i > 0)
      return lo - v;
    if (v > hi && i < cells_[static_cast<std::size_t>(axis)] - 1)
      return v - hi;
    return 0.0f;
  }

  // floor without a libm call (std::floor is one on baseline x86-64, which lacks SSE4.1);
  // clamped so that far-away queries cannot overflow the int.
  [[nodiscard]] static int floor_int(float v) {
    const float c = std::clamp(v, -1e8f, 1e8f);
    const int i = static_cast<int>(c);
    return i - (c < static_cast<float>(i) ? 1 : 0);
  }
  [[nodiscard]] std::size_t corner_index(int x, int y, int z) const {
    return (static_cast<std::size_t>(z) * static_cast<std::size_t>(corners_[1]) +
            static_cast<std::size_t>(y)) *
               static_cast<std::size_t>(corners_[0]) +
           static_cast<std::size_t>(x);
  }
  // The 8 corners of a cell, as offsets from its lowest corner.
  [[nodiscard]] std::array<std::size_t, 8> offsets() const {
    const std::size_t sx = 1;
    const std::size_t sy = static_cast<std::size_t>(corners_[0]);
    const std::size_t sz = sy * static_cast<std::size_t>(corners_[1]);
    return {0, sx, sy, sx + sy, sz, sz + sx, sz + sy, sz + sx + sy};
  }
  // Block b (the even corner 2b) spans [(2b - 1) c, (2b + 1) c) along an axis.
  [[nodiscard]] int block_of(float v) const {
    return floor_int((v * inv_cell_ + 1.0f) * 0.5f);
  }
  [[nodiscard]] int last_block(int axis) const {
    return (corners_[static_cast<std::size_t>(axis)] - 1) / 2;
  }
  [[nodiscard]] float block_gap(float v, int b) const {
    const float lo = static_cast<float>(2 * b - 1) * cell_;
    const float hi = lo + 2.0f * cell_;
    return v < lo ? lo - v : (v > hi ? v - hi : 0.0f);
  }

  // Points by slot, structure of arrays, ending in `pad` far sentinels.
  struct Slots {
    std::vector<float> xs, ys, zs;
    std::vector<std::uint32_t> ids;  // cloud index
    void clear() {
      xs.clear();
      ys.clear();
      zs.clear();
      ids.clear();
    }
    [[nodiscard]] std::size_t capacity_bytes() const noexcept {
      return (xs.capacity() + ys.capacity() + zs.capacity()) * sizeof(float) +
             ids.capacity() * sizeof(std::uint32_t);
    }
  };

  // Scans slots [first, last) of `s` `A W` at a time (W lanes, A accumulators: two for the
  // long block runs, one for the short cell runs). Reading past `last` is harmless: those are
  // real points, and a real point can only be a correct, closer candidate; the arrays end with
  // `pad` far sentinels. The index is looked for only at the end, from the lane minima; ties go
  // to the lowest slot.
  template <int A>
  void scan(const Slots& s, const Query& q, std::uint32_t first, std::uint32_t last, float& best_d2,
            Point& best) const {
#if HANDPOSE_NN_GRID_DISPATCH
    if (wide_) {
      scan_avx2<A>(s, q, first, last, best_d2, best);
      return;
    }
#endif
    scan_lanes<simd_lanes, A>(s, q, first, last, best_d2, best);
  }

#if HANDPOSE_NN_GRID_DISPATCH
  // The same scan compiled for AVX2 (8 lanes), chosen at run time when the CPU has it: the
  // library itself is built for the baseline ISA.
  template <int A>
  __attribute__((target("avx2"), noinline)) void scan_avx2(const Slots& s, const Query& q,
                                                           std::uint32_t first, std::uint32_t last,
                                                           float& best_d2, Point& best) const {
    scan_lanes<8, A>(s, q, first, last, best_d2, best);
  }
#endif

  template <int W, int A>
  [[gnu::always_inline]] inline void scan_lanes(const Slots& s, const Query& q, std::uint32_t first,
                                                std::uint32_t last, float& best_d2,
                                                Point& best) const {
    using vf = typename NnGridLanes<W>::f;
    using vi = typename NnGridLanes<W>::i;
    static constexpr std::int32_t iota[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
    vi lane;
    std::memcpy(&lane, iota, sizeof lane);
    const vf qx = vf{} + q.x;  // broadcasts
    const vf qy = vf{} + q.y;
    const vf qz = vf{} + q.z;
    static_assert(A == 1 || A == 2);
    vf vmin[A];
    vi slot[A];
    vi cur[A];
    for (int h = 0; h < A; ++h) {
      vmin[h] = vf{} + best_d2;
      slot[h] = vi{} - 1;
      cur[h] = lane + static_cast<std::int32_t>(first + static_cast<std::uint32_t>(h * W));
    }
    const vi step = vi{} + A * W;
    for (std::uint32_t a = first; a < last; a += A * W) {
      for (int h = 0; h < A; ++h) {
        vf x, y, z;
        std::memcpy(&x, s.xs.data() + a + static_cast<std::uint32_t>(h * W), sizeof x);
        std::memcpy(&y, s.ys.data() + a + static_cast<std::uint32_t>(h * W), sizeof y);
        std::memcpy(&z, s.zs.data() + a + static_cast<std::uint32_t>(h * W), sizeof z);
        x -= qx;
        y -= qy;
        z -= qz;
        const vf d2 = x * x + y * y + z * z;
        const vi lt = d2 < vmin[h];  // all ones where closer
        vmin[h] = reinterpret_cast<vf>((reinterpret_cast<vi>(d2) & lt) |
                                       (reinterpret_cast<vi>(vmin[h]) & ~lt));
        slot[h] = (cur[h] & lt) | (slot[h] & ~lt);
        cur[h] += step;
      }
    }
    // The lane minima, reduced in registers (a scalar pass over the lanes, with a branch
    // each, cost a third of the scan). A lane that found nothing still holds the bound, so
    // the minimum is below best_d2 only when some point is; ties go to the lowest slot.
    vf m = vmin[0];
    vi sl = slot[0];
    for (int h = 1; h < A; ++h) {
      const vi take = (vmin[h] < m) | ((vmin[h] == m) & (slot[h] < sl));
      m = reinterpret_cast<vf>((reinterpret_cast<vi>(vmin[h]) & take) |
                               (reinterpret_cast<vi>(m) & ~take));
      sl = (slot[h] & take) | (sl & ~take);
    }
    vf all = m;
    lanes_min(all);
    if (!(all[0] < best_d2))
      return;
    const vi at = m == all;
    vi lowest = (sl & at) | ((vi{} + std::numeric_limits<std::int32_t>::max()) & ~at);
    lanes_min(lowest);
    const auto k = static_cast<std::size_t>(lowest[0]);
    best_d2 = all[0];
    best = Point{s.xs[k], s.ys[k], s.zs[k], s.ids[k]};
  }

  // Sets every lane of v to the minimum of its lanes (float or int32 lanes, 4 or 8 of them).
  // In place: a vector passed by value would change the ABI of this baseline-ISA function.
  template <class V>
  [[gnu::always_inline]] static inline void lanes_min(V& v) {
    constexpr std::size_t lanes = sizeof(V) / 4;
    static_assert(lanes == 4 || lanes == 8);
    V b;
    const auto take_min = [&v, &b] {
      const auto lt = b < v;
      using M = decltype(lt);
      v = reinterpret_cast<V>((reinterpret_cast<const M&>(b) & lt) |
                              (reinterpret_cast<const M&>(v) & ~lt));
    };
    if constexpr (lanes == 8) {
      shuffled<4, 5, 6, 7, 0, 1, 2, 3>(v, b);
      take_min();
      shuffled<2, 3, 0, 1, 6, 7, 4, 5>(v, b);
      take_min();
      shuffled<1, 0, 3, 2, 5, 4, 7, 6>(v, b);
      take_min();
    } else {
      shuffled<2, 3, 0, 1>(v, b);
      take_min();
      shuffled<1, 0, 3, 2>(v, b);
      take_min();
    }
  }
  // out = v with its lanes in the order I... (GCC before 12 lacks __builtin_shufflevector).
  template <int... I, class V>
  [[gnu::always_inline]] static inline void shuffled(const V& v, V& out) {
#if defined(__clang__) || (defined(__GNUC__) && __GNUC__ >= 12)
    out = __builtin_shufflevector(v, v, I...);
#else
    using Mask = typename NnGridLanes<static_cast<int>(sizeof(V) / 4)>::i;
    out = __builtin_shuffle(v, Mask{I...});
#endif
  }

  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  float cell_ = 1.0f;
  float inv_cell_ = 1.0f;
  [[maybe_unused]] bool wide_ = false;  // scan with AVX2 (read only where dispatching)
  std::array<int, 3> cells_{0, 0, 0};
  std::array<float, 3> extent_{0.0f, 0.0f, 0.0f};  // bounding box of the points, grid-local
  std::array<int, 3> corners_{0, 0, 0};
  std::vector<std::uint32_t> start_;  // corner k's block holds slots [start_[k], start_[k + 1])
  Slots by_block_;                    // grid-local points, by block
  Slots
      by_cell_;  // the same, each once, by cell: cell k holds [cell_start_[k], cell_start_[k + 1])
  // Build scratch, kept for the next build (fresh pages cost more than the build itself).
  std::vector<Point> points_;
  std::vector<std::uint32_t> key_, cell_start_, fill_;
  std::vector<std::uint8_t> occupied_;
};

}  // namespace handpose::detail
