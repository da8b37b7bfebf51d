// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <handpose/cloud/concept.hpp>

namespace handpose::detail {

/// A dense voxel grid over a copy of the indexed points, for the exact bounded nearest-neighbour
/// queries of ICP. Points are stored in float, relative to the grid's origin (so precision does
/// not depend on where the cloud sits), sorted by cell with cells in x-fastest order: the cells
/// of one (y, z) row are contiguous in memory, so a ball query scans a few contiguous runs.
///
/// A query starts from an upper bound on the nearest distance (the previous correspondence,
/// moved with the model), visits only the cells the bound's ball touches, and returns the
/// exact nearest point inside it. When the ball would touch too many cells, it reports so and
/// the caller falls back to the kd-tree with the same bound.
class NnGrid {
 public:
  struct Point {
    float x, y, z;
    std::uint32_t id;  ///< index into the cloud
  };

  NnGrid() = default;

  /// Builds over cloud[ids] (all finite). `spacing` is a typical nearest-neighbour distance
  /// of the points [m]; cells are a few spacings wide.
  template <point_cloud Cloud>
  NnGrid(const Cloud& cloud, std::span<const std::uint32_t> ids, double spacing) {
    const std::size_t n = ids.size();
    if (n == 0) return;
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d hi = -lo;
    for (const std::uint32_t id : ids) {
      const Eigen::Vector3d p = point3d(cloud, id);
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    const Eigen::Vector3d extent = (hi - lo).cwiseMax(Eigen::Vector3d::Constant(1e-9));
    double cell = std::max(spacing * cells_per_spacing, 1e-6 * extent.maxCoeff());
    // Keep the dense table O(n): at most max(8 n, 4096) cells.
    const double max_cells = std::max(8.0 * static_cast<double>(n), 4096.0);
    for (;;) {
      const double cells = std::floor(extent.x() / cell + 1.0) *
                           std::floor(extent.y() / cell + 1.0) *
                           std::floor(extent.z() / cell + 1.0);
      if (cells <= max_cells) break;
      cell *= std::cbrt(cells / max_cells) * 1.01;
    }
    origin_ = lo;
    cell_ = static_cast<float>(cell);
    inv_cell_ = 1.0f / cell_;
    dims_ = {static_cast<int>(extent.x() / cell) + 1, static_cast<int>(extent.y() / cell) + 1,
             static_cast<int>(extent.z() / cell) + 1};
    const std::size_t cells = static_cast<std::size_t>(dims_[0]) *
                              static_cast<std::size_t>(dims_[1]) *
                              static_cast<std::size_t>(dims_[2]);
    std::vector<Point> local(n);
    std::vector<std::uint32_t> key(n);
    start_.assign(cells + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d p = point3d(cloud, ids[i]) - lo;
      local[i] = Point{static_cast<float>(p.x()), static_cast<float>(p.y()),
                       static_cast<float>(p.z()), ids[i]};
      const int cx = clamp_cell(local[i].x, 0);
      const int cy = clamp_cell(local[i].y, 1);
      const int cz = clamp_cell(local[i].z, 2);
      key[i] = static_cast<std::uint32_t>(cell_index(cx, cy, cz));
      ++start_[key[i] + 1];
    }
    for (std::size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
    points_.resize(n);
    std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) points_[fill[key[i]]++] = local[i];
  }

  [[nodiscard]] bool empty() const noexcept { return points_.empty(); }
  [[nodiscard]] const Eigen::Vector3d& origin() const noexcept { return origin_; }

  /// Query in grid-local coordinates (point - origin()), in float.
  struct Query {
    float x, y, z;
  };

  enum class Outcome : std::uint8_t {
    found,     ///< best holds the nearest point strictly inside the bound, or the bound stays
    too_wide,  ///< the bound's ball touches more than max_cells cells: use the kd-tree
  };

  /// Nearest point strictly closer than best_d2 (in/out, squared, grid-local units).
  /// On `found`, best_d2/best are updated only when a closer point exists.
  Outcome nearest_within(const Query& q, float& best_d2, Point& best,
                         int max_cells = 27) const {
    if (points_.empty()) return Outcome::found;
    if (!(best_d2 < std::numeric_limits<float>::infinity())) {
      // No bound: seed from the query's own cell, if it has points.
      const int cx = cell_of(q.x);
      const int cy = cell_of(q.y);
      const int cz = cell_of(q.z);
      if (cx < 0 || cy < 0 || cz < 0 || cx >= dims_[0] || cy >= dims_[1] || cz >= dims_[2]) {
        return Outcome::too_wide;
      }
      const std::size_t c = cell_index(cx, cy, cz);
      if (start_[c] == start_[c + 1]) return Outcome::too_wide;
      scan(q, start_[c], start_[c + 1], best_d2, best);
    }
    const float r = std::sqrt(best_d2);
    const int x0 = std::max(0, cell_of(q.x - r));
    const int x1 = std::min(dims_[0] - 1, cell_of(q.x + r));
    const int y0 = std::max(0, cell_of(q.y - r));
    const int y1 = std::min(dims_[1] - 1, cell_of(q.y + r));
    const int z0 = std::max(0, cell_of(q.z - r));
    const int z1 = std::min(dims_[2] - 1, cell_of(q.z + r));
    if (x0 > x1 || y0 > y1 || z0 > z1) return Outcome::found;  // the ball misses the grid
    if ((x1 - x0 + 1) * (y1 - y0 + 1) * (z1 - z0 + 1) > max_cells) return Outcome::too_wide;
    for (int z = z0; z <= z1; ++z) {
      const float dz = axis_gap(q.z, z);
      for (int y = y0; y <= y1; ++y) {
        const float dy = axis_gap(q.y, y);
        if (dz * dz + dy * dy >= best_d2) continue;
        const std::size_t row = cell_index(0, y, z);
        scan(q, start_[row + static_cast<std::size_t>(x0)],
             start_[row + static_cast<std::size_t>(x1) + 1], best_d2, best);
      }
    }
    return Outcome::found;
  }

 private:
  // Cells are this many typical spacings wide: on a sampled surface a cell holds about
  // (2.5)^2 ~ 6 points, and a query near the surface touches 1 to 8 cells.
  static constexpr double cells_per_spacing = 2.5;

  [[nodiscard]] int cell_of(float v) const {
    return static_cast<int>(std::floor(v * inv_cell_));
  }
  [[nodiscard]] int clamp_cell(float v, int axis) const {
    return std::clamp(cell_of(v), 0, dims_[static_cast<std::size_t>(axis)] - 1);
  }
  [[nodiscard]] std::size_t cell_index(int x, int y, int z) const {
    return (static_cast<std::size_t>(z) * static_cast<std::size_t>(dims_[1]) +
            static_cast<std::size_t>(y)) *
               static_cast<std::size_t>(dims_[0]) +
           static_cast<std::size_t>(x);
  }
  // Distance along one axis from v to the slab of cell c (0 inside).
  [[nodiscard]] float axis_gap(float v, int c) const {
    const float lo = static_cast<float>(c) * cell_;
    const float hi = lo + cell_;
    return v < lo ? lo - v : (v > hi ? v - hi : 0.0f);
  }
  void scan(const Query& q, std::uint32_t first, std::uint32_t last, float& best_d2,
            Point& best) const {
    const Point* p = points_.data();
    for (std::uint32_t j = first; j < last; ++j) {
      const float dx = p[j].x - q.x;
      const float dy = p[j].y - q.y;
      const float dz = p[j].z - q.z;
      const float d2 = dx * dx + dy * dy + dz * dz;
      if (d2 < best_d2) {
        best_d2 = d2;
        best = p[j];
      }
    }
  }

  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  float cell_ = 1.0f;
  float inv_cell_ = 1.0f;
  std::array<int, 3> dims_{0, 0, 0};
  std::vector<std::uint32_t> start_;  // cell c holds points_[start_[c], start_[c + 1])
  std::vector<Point> points_;
};

}  // namespace handpose::detail
