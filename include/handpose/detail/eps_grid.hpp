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

/// Stable LSD radix sort of (key, value) pairs by key, 11 bits a pass, only as many passes as
/// the largest key needs.
inline void radix_sort(std::vector<std::uint64_t>& keys, std::vector<std::uint32_t>& values) {
  const std::size_t n = keys.size();
  std::uint64_t max_key = 0;
  for (const std::uint64_t k : keys)
    max_key = std::max(max_key, k);
  std::vector<std::uint64_t> k2(n);
  std::vector<std::uint32_t> v2(n);
  constexpr int bits = 11;
  constexpr std::size_t buckets = std::size_t{1} << bits;
  std::vector<std::uint32_t> count(buckets);
  for (int shift = 0; shift < 64 && (max_key >> shift) != 0; shift += bits) {
    std::fill(count.begin(), count.end(), 0u);
    for (const std::uint64_t k : keys)
      ++count[(k >> shift) & (buckets - 1)];
    std::uint32_t sum = 0;
    for (auto& c : count) {
      const std::uint32_t t = c;
      c = sum;
      sum += t;
    }
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t at = count[(keys[i] >> shift) & (buckets - 1)]++;
      k2[at] = keys[i];
      v2[at] = values[i];
    }
    keys.swap(k2);
    values.swap(v2);
  }
}

/// Points sorted into cubic cells for fixed-radius (eps) neighbourhoods: DBSCAN and Euclidean
/// clustering. Cells are eps / sqrt(3) wide, so any two points of one cell lie within eps of
/// each other (a cell is a clique); the cells within eps of a cell are the 5 x 5 x 5 around
/// it, which for each of the 25 (y, z) rows is one contiguous run of points (cells are sorted
/// x-fastest). Coordinates stay in double, as in the cloud; memory is O(n).
class EpsGrid {
 public:
  /// Builds over cloud[ids] (all finite).
  template <point_cloud Cloud>
  EpsGrid(const Cloud& cloud, std::span<const std::uint32_t> ids, double eps) : eps_(eps) {
    const std::size_t n = ids.size();
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d hi = -lo;
    for (const std::uint32_t id : ids) {
      const Eigen::Vector3d p = point3d(cloud, id);
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    if (n == 0)
      lo = hi = Eigen::Vector3d::Zero();
    // Slightly under eps / sqrt(3): rounding in the cell assignment cannot break the clique.
    const double extent = (hi - lo).maxCoeff();
    side_ = eps / std::sqrt(3.0) * (1.0 - 1e-9);
    // At most 2^21 cells a side (the 63-bit key); a coarser grid has no clique cells.
    side_ = std::max(side_, extent / static_cast<double>((1 << 21) - 2));
    clique_ = side_ * std::sqrt(3.0) < eps;
    reach_ = 1 + static_cast<int>(std::floor(eps / side_ * (1.0 + 1e-9)));
    for (int a = 0; a < 3; ++a) {
      dims_[static_cast<std::size_t>(a)] =
          static_cast<std::int64_t>(std::floor((hi[a] - lo[a]) / side_)) + 1;
    }
    origin_ = lo;
    // Sort by cell key (z, y, x), x fastest.
    std::vector<std::uint64_t> keys(n);
    std::vector<std::uint32_t> order(n);
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d p = point3d(cloud, ids[k]);
      keys[k] = key(coord(p.x(), 0), coord(p.y(), 1), coord(p.z(), 2));
      order[k] = static_cast<std::uint32_t>(k);
    }
    radix_sort(keys, order);
    x_.resize(n);
    y_.resize(n);
    z_.resize(n);
    for (std::size_t s = 0; s < n; ++s) {
      const Eigen::Vector3d p = point3d(cloud, ids[order[s]]);
      x_[s] = p.x();
      y_[s] = p.y();
      z_[s] = p.z();
      if (s == 0 || keys[s] != keys[s - 1]) {
        cell_key_.push_back(keys[s]);
        cell_start_.push_back(static_cast<std::uint32_t>(s));
      }
    }
    cell_start_.push_back(static_cast<std::uint32_t>(n));
    order_ = std::move(order);
    // The (dy, dz) rows within eps of a cell and how far along x each reaches.
    for (int dz = -reach_; dz <= reach_; ++dz) {
      for (int dy = -reach_; dy <= reach_; ++dy) {
        const double gy = std::max(0, std::abs(dy) - 1) * side_;
        const double gz = std::max(0, std::abs(dz) - 1) * side_;
        const double rem = eps * eps * (1.0 + 1e-9) - gy * gy - gz * gz;
        if (rem < 0.0)
          continue;
        const int rx = std::min(reach_, 1 + static_cast<int>(std::floor(std::sqrt(rem) / side_)));
        rows_.push_back({dy, dz, rx});
      }
    }
  }

  [[nodiscard]] std::size_t size() const noexcept { return x_.size(); }
  [[nodiscard]] std::size_t cell_count() const noexcept { return cell_key_.size(); }
  [[nodiscard]] bool clique_cells() const noexcept { return clique_; }
  /// Slots [cell_begin(c), cell_end(c)) are cell c's points.
  [[nodiscard]] std::uint32_t cell_begin(std::size_t c) const { return cell_start_[c]; }
  [[nodiscard]] std::uint32_t cell_end(std::size_t c) const { return cell_start_[c + 1]; }
  /// The position in `ids` of the point in a slot.
  [[nodiscard]] std::uint32_t id_position(std::size_t slot) const { return order_[slot]; }
  [[nodiscard]] const std::vector<double>& xs() const noexcept { return x_; }
  [[nodiscard]] const std::vector<double>& ys() const noexcept { return y_; }
  [[nodiscard]] const std::vector<double>& zs() const noexcept { return z_; }

  /// A run of slots (whole cells, contiguous) near a cell, and the cells it spans.
  struct Run {
    std::uint32_t first_slot, last_slot;  ///< slots [first_slot, last_slot)
    std::uint32_t first_cell, last_cell;  ///< cells [first_cell, last_cell)
  };
  static constexpr std::size_t max_runs = 128;

  /// Calls fn(cell, std::span<const Run>) for every cell in [first, last), in order, with the
  /// runs of every cell that may hold a point within eps of a point of `cell` (its own cell
  /// included). One pointer per row sweeps forward: O(cells * rows) in all.
  template <class Fn>
  void for_each_cell(std::size_t first, std::size_t last, const Fn& fn) const {
    if (first >= last)
      return;
    const std::size_t rows = rows_.size();
    std::array<std::size_t, max_runs> at{};
    std::array<Run, max_runs> runs{};
    // Each row's pointer starts at the smallest key that row can ask for from here on.
    {
      const auto [cx, cy, cz] = coords_of(cell_key_[first]);
      for (std::size_t r = 0; r < rows; ++r) {
        const Row& row = rows_[r];
        const std::int64_t y = cy + row.dy;
        const std::int64_t z = cz + row.dz;
        std::uint64_t k0 = 0;
        if (z >= 0) {
          k0 = key(
              y >= 0 && y < dims_[1] && z < dims_[2] ? std::max<std::int64_t>(cx - row.rx, 0) : 0,
              std::clamp<std::int64_t>(y, 0, dims_[1] - 1), std::min(z, dims_[2] - 1));
        }
        at[r] = static_cast<std::size_t>(std::lower_bound(cell_key_.begin(), cell_key_.end(), k0) -
                                         cell_key_.begin());
      }
    }
    for (std::size_t c = first; c < last; ++c) {
      const auto [cx, cy, cz] = coords_of(cell_key_[c]);
      std::size_t count = 0;
      for (std::size_t r = 0; r < rows; ++r) {
        const Row& row = rows_[r];
        const std::int64_t y = cy + row.dy;
        const std::int64_t z = cz + row.dz;
        if (y < 0 || z < 0 || y >= dims_[1] || z >= dims_[2])
          continue;
        // Keys only grow along the sweep, for every row: the pointer never moves back.
        const std::uint64_t lo = key(std::max<std::int64_t>(cx - row.rx, 0), y, z);
        const std::uint64_t hi = key(std::min<std::int64_t>(cx + row.rx, dims_[0] - 1), y, z);
        std::size_t& p = at[r];
        while (p < cell_key_.size() && cell_key_[p] < lo)
          ++p;
        std::size_t q = p;
        while (q < cell_key_.size() && cell_key_[q] <= hi)
          ++q;
        if (q > p) {
          runs[count++] = Run{cell_start_[p], cell_start_[q], static_cast<std::uint32_t>(p),
                              static_cast<std::uint32_t>(q)};
        }
      }
      fn(c, std::span<const Run>(runs.data(), count));
    }
  }

 private:
  struct Row {
    int dy, dz, rx;
  };

  [[nodiscard]] std::int64_t coord(double v, int axis) const {
    const auto c = static_cast<std::int64_t>(std::floor((v - origin_[axis]) / side_));
    return std::clamp<std::int64_t>(c, 0, dims_[static_cast<std::size_t>(axis)] - 1);
  }
  [[nodiscard]] std::uint64_t key(std::int64_t x, std::int64_t y, std::int64_t z) const {
    return (static_cast<std::uint64_t>(z) * static_cast<std::uint64_t>(dims_[1]) +
            static_cast<std::uint64_t>(y)) *
               static_cast<std::uint64_t>(dims_[0]) +
           static_cast<std::uint64_t>(x);
  }
  [[nodiscard]] std::array<std::int64_t, 3> coords_of(std::uint64_t k) const {
    const auto dx = static_cast<std::uint64_t>(dims_[0]);
    const auto dy = static_cast<std::uint64_t>(dims_[1]);
    return {static_cast<std::int64_t>(k % dx), static_cast<std::int64_t>((k / dx) % dy),
            static_cast<std::int64_t>(k / dx / dy)};
  }

  double eps_ = 0.0;
  double side_ = 1.0;
  bool clique_ = true;
  int reach_ = 2;
  std::array<std::int64_t, 3> dims_{1, 1, 1};
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  std::vector<double> x_, y_, z_;          // by slot
  std::vector<std::uint32_t> order_;       // slot -> position in ids
  std::vector<std::uint64_t> cell_key_;    // per cell, ascending
  std::vector<std::uint32_t> cell_start_;  // per cell + 1
  std::vector<Row> rows_;
};

}  // namespace handpose::detail
