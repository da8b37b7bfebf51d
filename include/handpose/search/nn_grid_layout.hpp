// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

// The storage of NnGrid (nn_grid.hpp): the points in cells, and each cell corner's block of
// the 2 x 2 x 2 cells around it, stored contiguously; NnGrid adds the search.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/cloud/concept.hpp>
#include <handpose/search/nn_scan.hpp>

namespace handpose::detail {

/// NnGrid's layout: a dense voxel grid of cell size c over a float copy of the points
/// (relative to the grid origin) and, for every cell corner, the block of the 8 cells around
/// it (each point copied into the 8 blocks of its cell's corners).
class NnGridLayout {
 public:
  /// A point in grid-local coordinates (point - origin()).
  struct Point {
    float x, y, z;
    std::uint32_t id;  ///< index into the cloud
  };

  /// Rebuilds over cloud[ids], reusing this grid's memory: a caller that builds frame after
  /// frame (or recycles a grid, as IcpTarget does through IcpTargetMemory) allocates only
  /// when a cloud outgrows the last one. Cells are a few typical point spacings wide, the
  /// spacing estimated from how many cells of a coarse grid the points occupy. `wide` = false
  /// keeps the baseline scan even on a CPU with AVX2 (tests compare the two).
  template <point_cloud Cloud>
  void build(const Cloud& cloud, std::span<const std::uint32_t> ids, bool wide = true) {
#if HANDPOSE_NN_GRID_DISPATCH
    __builtin_cpu_init();
    wide_ = wide && __builtin_cpu_supports("avx2");
#else
    (void)wide;
#endif
    start_.clear();
    by_block_.clear();
    by_cell_.clear();
    cells_ = {0, 0, 0};
    corners_ = {0, 0, 0};
    if (ids.empty())
      return;
    Eigen::AlignedBox3d box;
    for (const std::uint32_t id : ids)
      box.extend(point3d(cloud, id));
    choose_cells(cloud, ids, box);
    sort_by_cell(cloud, ids);
    copy_blocks();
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

 protected:
  using Slots = NnSlots;
  static constexpr std::uint32_t pad = 16;    // points per scan step (at most), and far sentinels
  static constexpr float far_away = 3.0e18f;  // the sentinels' coordinate: they never win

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
  // clamped so that far-away queries cannot overflow the int, and NaN taken as far below.
  [[nodiscard]] static int floor_int(float v) {
    const float c = v > -1e8f ? std::min(v, 1e8f) : -1e8f;
    const int i = static_cast<int>(c);
    return i - (c < static_cast<float>(i) ? 1 : 0);
  }
  [[nodiscard]] std::size_t corner_index(int x, int y, int z) const {
    return (static_cast<std::size_t>(z) * static_cast<std::size_t>(corners_[1]) +
            static_cast<std::size_t>(y)) *
               static_cast<std::size_t>(corners_[0]) +
           static_cast<std::size_t>(x);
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

 private:
  // Cells are this many typical spacings wide; a wide query may visit this many blocks.
  // (Larger cells scan more points per query but leave fewer queries to the rows of cells.)
  static constexpr double cells_per_spacing = 4.5;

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

  /// The cell size (a few spacings, the dense corner table kept O(n)), origin and dimensions.
  template <point_cloud Cloud>
  void choose_cells(const Cloud& cloud, std::span<const std::uint32_t> ids,
                    const Eigen::AlignedBox3d& box) {
    const std::size_t n = ids.size();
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
  }

  /// A counting sort of the points by cell (cells x-fastest), into by_cell_.
  template <point_cloud Cloud>
  void sort_by_cell(const Cloud& cloud, std::span<const std::uint32_t> ids) {
    const std::size_t n = ids.size();
    const Eigen::Vector3d lo = origin_;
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
    by_cell_.xs.assign(n + pad, far_away);
    by_cell_.ys.assign(n + pad, far_away);
    by_cell_.zs.assign(n + pad, far_away);
    by_cell_.ids.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      const Point& pt = sorted[static_cast<std::ptrdiff_t>(k)];
      by_cell_.xs[k] = pt.x;
      by_cell_.ys[k] = pt.y;
      by_cell_.zs[k] = pt.z;
      by_cell_.ids[k] = pt.id;
    }
  }

  /// The slots of cells x - 1 .. x of row (y, z) (contiguous in cell order); none outside.
  [[nodiscard]] std::pair<std::uint32_t, std::uint32_t> cell_run(int x, int y, int z) const {
    if (y < 0 || z < 0 || y >= cells_[1] || z >= cells_[2])
      return {0, 0};
    const std::size_t row = (static_cast<std::size_t>(z) * static_cast<std::size_t>(cells_[1]) +
                             static_cast<std::size_t>(y)) *
                            static_cast<std::size_t>(cells_[0]);
    const int lo_cell = std::max(x - 1, 0);
    const int hi_cell = std::min(x, cells_[0] - 1);
    return {cell_start_[row + static_cast<std::size_t>(lo_cell)],
            cell_start_[row + static_cast<std::size_t>(hi_cell) + 1]};
  }

  /// Calls fn(corner, first, last) for the 4 runs of every corner's block, in storage order.
  template <class Fn>
  void for_each_block_run(const Fn& fn) const {
    for (int z = 0; z < corners_[2]; ++z) {
      for (int y = 0; y < corners_[1]; ++y) {
        for (int x = 0; x < corners_[0]; ++x) {
          for (int d = 0; d < 4; ++d) {
            const auto [a, b] = cell_run(x, y - (d & 1), z - (d >> 1));
            fn(corner_index(x, y, z), a, b);
          }
        }
      }
    }
  }

  /// Every corner's block: the cells (x-1..x, y-1..y, z-1..z). Cells x-1 and x of one (y, z)
  /// row are contiguous in the sorted order, so a block is 4 runs, copied in corner order
  /// (sequential writes).
  void copy_blocks() {
    const std::size_t corner_count = static_cast<std::size_t>(corners_[0]) *
                                     static_cast<std::size_t>(corners_[1]) *
                                     static_cast<std::size_t>(corners_[2]);
    start_.assign(corner_count + 1, 0);
    std::uint32_t total = 0;
    for_each_block_run([&](std::size_t corner, std::uint32_t a, std::uint32_t b) {
      total += b - a;
      start_[corner + 1] = total;
    });
    by_block_.xs.assign(total + pad, far_away);
    by_block_.ys.assign(total + pad, far_away);
    by_block_.zs.assign(total + pad, far_away);
    by_block_.ids.assign(total, 0);
    std::uint32_t slot = 0;
    for_each_block_run([&](std::size_t, std::uint32_t a, std::uint32_t b) {
      for (std::uint32_t k = a; k < b; ++k, ++slot) {  // runs are short: no memcpy calls
        by_block_.xs[slot] = by_cell_.xs[k];
        by_block_.ys[slot] = by_cell_.ys[k];
        by_block_.zs[slot] = by_cell_.zs[k];
        by_block_.ids[slot] = by_cell_.ids[k];
      }
    });
  }
};

}  // namespace handpose::detail
