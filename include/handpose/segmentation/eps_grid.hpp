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
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/detail/simd.hpp>
#include <handpose/cloud/concept.hpp>
#include <handpose/segmentation/radix_sort.hpp>

namespace handpose::detail {

/// Points sorted into cubic cells for fixed-radius (eps) neighbourhoods: DBSCAN and Euclidean
/// clustering. Cells are eps / sqrt(3) wide, so any two points of one cell lie within eps of
/// each other (a cell is a clique); the cells within eps of a cell are the 5 x 5 x 5 around
/// it, which for each of the 25 (y, z) rows is one contiguous run of points (cells are sorted
/// x-fastest). Coordinates stay in double, as in the cloud; memory is O(n).
class EpsGrid {
 public:
  /// Builds over cloud[ids] (all finite).
  EpsGrid() = default;
  template <point_cloud Cloud>
  EpsGrid(const Cloud& cloud, std::span<const std::uint32_t> ids, double eps) {
    build(cloud, ids, eps);
  }

  /// Builds over cloud[ids] (all finite), reusing this grid's memory.
  template <point_cloud Cloud>
  void build(const Cloud& cloud, std::span<const std::uint32_t> ids, double eps) {
    Eigen::AlignedBox3d box;
    for (const std::uint32_t id : ids)
      box.extend(point3d(cloud, id));
    if (ids.empty())
      box = Eigen::AlignedBox3d(Eigen::Vector3d::Zero());
    set_geometry(box, eps);
    sort_into_cells(cloud, ids);
    find_runs();
  }

  [[nodiscard]] std::size_t size() const noexcept { return x_.size(); }

  /// A run of whole cells [first_cell, last_cell), contiguous, so their points are the
  /// slots [cell_begin(first_cell), cell_begin(last_cell)).
  struct Run {
    std::uint32_t first_cell, last_cell;
    std::int8_t dy2, dz2;  ///< its super-row's offset from the cell's (each -1, 0 or 1)
  };
  /// Points within eps of slot s (distance exactly eps counts) among the runs' slots, counted
  /// run by run until at least `stop` are found (the count so far is returned then). Four
  /// float lanes: those below eps^2 less the rounding band are within eps, those above it
  /// plus the band outside; if any fell between, the runs are counted again in double.
  [[nodiscard]] std::size_t count_within(std::uint32_t s, std::span<const Run> runs,
                                         std::size_t stop) const {
    const f4 px = f4{} + fx_[s], py = f4{} + fy_[s], pz = f4{} + fz_[s];
    const f4 lo = f4{} + (feps2_ - band_), hi = f4{} + (feps2_ + band_);
    i4 sure{}, maybe{};
    const auto sum = [](i4 v) { return static_cast<std::size_t>(v[0] + v[1] + v[2] + v[3]); };
    for (const Run& r : runs) {
      const std::uint32_t a = cell_begin(r.first_cell), b = cell_begin(r.last_cell);
      std::uint32_t j = a;
      for (; j + lanes <= b; j += lanes) {
        const f4 d2 = d2_lanes(j, px, py, pz);
        sure -= d2 < lo;
        maybe -= d2 <= hi;
      }
      if (j < b) {
        const f4 d2 = d2_lanes(j, px, py, pz);
        const i4 live = (i4{} + static_cast<std::int32_t>(j)) + i4{0, 1, 2, 3} <
                        (i4{} + static_cast<std::int32_t>(b));  // lanes before b
        sure -= (d2 < lo) & live;
        maybe -= (d2 <= hi) & live;
      }
      if (sum(sure) >= stop)
        return sum(sure);
    }
    if (sum(maybe) == sum(sure))
      return sum(sure);
    std::size_t count = 0;  // a lane within rounding of eps: every lane decided again
    for (const Run& r : runs) {
      for (std::uint32_t t = cell_begin(r.first_cell); t < cell_begin(r.last_cell); ++t)
        count += within(s, t) ? 1 : 0;
    }
    return count;
  }

  /// Squared distance between two slots in double (the cloud's own coordinates).
  [[nodiscard]] double exact_d2(std::uint32_t s, std::uint32_t t) const {
    const double dx = x_[t] - x_[s];
    const double dy = y_[t] - y_[s];
    const double dz = z_[t] - z_[s];
    return dx * dx + dy * dy + dz * dz;
  }
  /// Whether slot t is within eps of slot s: float, unless within its rounding of eps.
  [[nodiscard]] bool within(std::uint32_t s, std::uint32_t t) const {
    const float dx = fx_[t] - fx_[s];
    const float dy = fy_[t] - fy_[s];
    const float dz = fz_[t] - fz_[s];
    const float d2 = dx * dx + dy * dy + dz * dz;
    if (d2 < feps2_ - band_)
      return true;
    if (d2 > feps2_ + band_)
      return false;
    return exact_d2(s, t) <= eps2_;
  }
  /// A float squared distance, for ranking (exact_d2 for ties and the threshold).
  [[nodiscard]] float approx_d2(std::uint32_t s, std::uint32_t t) const {
    const float dx = fx_[t] - fx_[s];
    const float dy = fy_[t] - fy_[s];
    const float dz = fz_[t] - fz_[s];
    return dx * dx + dy * dy + dz * dz;
  }
  [[nodiscard]] float band() const noexcept { return band_; }
  /// A lower bound of the float squared distance from slot s to any point of cell c (its box
  /// widened by a rounding margin, as a cell is assigned in double).
  [[nodiscard]] float cell_gap2(std::uint32_t s, std::size_t c) const {
    const auto gap = [&](float v, std::int32_t cell) {
      const float lo = static_cast<float>(cell) * fside_ - fmargin_;
      const float hi = lo + fside_ + 2.0f * fmargin_;
      return v < lo ? lo - v : (v > hi ? v - hi : 0.0f);
    };
    const CellPos& q = cell_pos_[c];
    const float gx = gap(fx_[s], q.x);
    const float gy = gap(fy_[s], q.y);
    const float gz = gap(fz_[s], q.z);
    return gx * gx + gy * gy + gz * gz;
  }
  /// Cell c's coordinates on the grid.
  [[nodiscard]] std::int32_t cell_x(std::size_t c) const { return cell_pos_[c].x; }
  [[nodiscard]] std::int32_t cell_y(std::size_t c) const { return cell_pos_[c].y; }
  [[nodiscard]] std::int32_t cell_z(std::size_t c) const { return cell_pos_[c].z; }
  /// 0 when cells a and b are within one cell of each other on every axis; 1 when farther
  /// but their boxes are within eps; 2 when no point of one is within eps of the other.
  [[nodiscard]] int cell_reach(std::size_t a, std::size_t b) const {
    // Offsets -reach_table .. reach_side - 1 - reach_table map to 0 .. reach_side - 1 (a power
    // of two), so one test of the OR catches every offset off the table, negative ones too.
    const CellPos &pa = cell_pos_[a], &pb = cell_pos_[b];
    const auto ux = static_cast<std::uint32_t>(pb.x - pa.x + reach_table);
    const auto uy = static_cast<std::uint32_t>(pb.y - pa.y + reach_table);
    const auto uz = static_cast<std::uint32_t>(pb.z - pa.z + reach_table);
    if ((ux | uy | uz) >= static_cast<std::uint32_t>(reach_side))
      return 2;
    return reach_code_[(uz * reach_side + uy) * reach_side + ux];
  }
  [[nodiscard]] std::size_t cell_count() const noexcept { return cell_key_.size() - key_pad; }
  [[nodiscard]] bool clique_cells() const noexcept { return clique_; }
  /// Slots [cell_begin(c), cell_end(c)) are cell c's points.
  [[nodiscard]] std::uint32_t cell_begin(std::size_t c) const { return cell_start_[c]; }
  [[nodiscard]] std::uint32_t cell_end(std::size_t c) const { return cell_start_[c + 1]; }
  /// The position in `ids` of the point in a slot.
  [[nodiscard]] std::uint32_t id_position(std::size_t slot) const { return order_[slot]; }

  /// The end of cell c's group: cells c .. group_end(c) - 1 (at most 4) lie in one
  /// super-row at one x and share their runs.
  [[nodiscard]] std::size_t group_end(std::size_t c) const {
    std::size_t e = c + 1;
    while (same_group(c, e))  // the sentinel ends it
      ++e;
    return e;
  }
  /// Whether cells a and b (or a sentinel) lie in one super-row at one x.
  [[nodiscard]] bool same_group(std::size_t a, std::size_t b) const {
    return (cell_key_[a] >> 2) == (cell_key_[b] >> 2);
  }
  /// The runs of cells that hold every point within eps of any point of cell c (c's own run
  /// first; a few cells farther than eps come along).
  [[nodiscard]] std::span<const Run> runs(std::size_t c) const {
    return {runs_.data() + run_range_[c][0], runs_.data() + run_range_[c][1]};
  }

 private:
  /// The cell side, the reach and its table, the grid's extent and the float bands, for a
  /// box of points and eps.
  void set_geometry(const Eigen::AlignedBox3d& box, double eps) {
    eps_ = eps;
    const Eigen::Vector3d lo = box.min(), hi = box.max();
    // Slightly under eps / sqrt(3): rounding in the cell assignment cannot break the clique.
    const double extent = (hi - lo).maxCoeff();
    side_ = eps / std::sqrt(3.0) * (1.0 - 1e-9);
    // At most 2^21 cells a side (the 64-bit key); a coarser grid has no clique cells.
    side_ = std::max(side_, extent / static_cast<double>((1 << 21) - 2));
    clique_ = side_ * std::sqrt(3.0) < eps;
    reach_ = 1 + static_cast<int>(std::floor(eps / side_ * (1.0 + 1e-9)));
    for (int a = 0; a < 3; ++a) {
      dims_[static_cast<std::size_t>(a)] =
          static_cast<std::int64_t>(std::floor((hi[a] - lo[a]) / side_)) + 1;
    }
    origin_ = lo;
    dy2_ = (dims_[1] + 1) / 2 + 2;  // an empty super-row before and after the cells
    // Float squared distances are off by at most ~4 ulp of the coordinates times the
    // distance: a float result this close to eps^2 is decided again in double.
    eps2_ = eps * eps;
    feps2_ = static_cast<float>(eps2_);
    band_ = static_cast<float>(1e-6 * eps * (extent + eps) + 1e-6 * eps2_);
    fside_ = static_cast<float>(side_);
    inv_side_ = 1.0 / side_;
    fmargin_ = static_cast<float>(1e-6 * (extent + side_));
    fill_reach_codes(eps);
  }

  /// Cells whose gap is g cells on the axes (sum of squares) can hold points within eps when
  /// g side^2 <= eps^2 (with a margin for rounding in the cell assignment).
  void fill_reach_codes(double eps) {
    for (int dz = -reach_table; dz < reach_side - reach_table; ++dz) {
      for (int dy = -reach_table; dy < reach_side - reach_table; ++dy) {
        for (int dx = -reach_table; dx < reach_side - reach_table; ++dx) {
          const auto gap = [](int d) { return static_cast<double>(std::max(std::abs(d) - 1, 0)); };
          const double g2 =
              (gap(dx) * gap(dx) + gap(dy) * gap(dy) + gap(dz) * gap(dz)) * side_ * side_;
          std::uint8_t code = 2;
          if (std::abs(dx) <= 1 && std::abs(dy) <= 1 && std::abs(dz) <= 1)
            code = 0;
          else if (g2 <= eps * eps * (1.0 + 1e-9))
            code = 1;
          reach_code_[static_cast<std::size_t>(
              ((dz + reach_table) * reach_side + dy + reach_table) * reach_side + dx +
              reach_table)] = code;
        }
      }
    }
  }

  /// The points sorted by cell key (z, y, x), x fastest, in double and in float relative to
  /// the origin, and the cells' keys, first slots and positions.
  template <point_cloud Cloud>
  void sort_into_cells(const Cloud& cloud, std::span<const std::uint32_t> ids) {
    const std::size_t n = ids.size();
    const Eigen::Vector3d lo = origin_;
    std::vector<std::uint64_t>& keys = keys_;
    std::vector<std::uint32_t>& order = order_;
    keys.resize(n);
    order.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d p = point3d(cloud, ids[k]);
      keys[k] = key(coord(p.x(), 0), coord(p.y(), 1), coord(p.z(), 2));
      order[k] = static_cast<std::uint32_t>(k);
    }
    radix_sort(keys, order, sort_keys_, sort_values_);
    cell_key_.clear();
    cell_start_.clear();
    cell_pos_.clear();
    runs_.clear();
    x_.resize(n);
    y_.resize(n);
    z_.resize(n);
    // Float copies relative to the origin, padded with far points to whole lanes.
    fx_.assign(n + lanes, 3.0e18f);
    fy_.assign(n + lanes, 3.0e18f);
    fz_.assign(n + lanes, 3.0e18f);
    for (std::size_t s = 0; s < n; ++s) {
      const Eigen::Vector3d p = point3d(cloud, ids[order[s]]);
      x_[s] = p.x();
      y_[s] = p.y();
      z_[s] = p.z();
      fx_[s] = static_cast<float>(p.x() - lo.x());
      fy_[s] = static_cast<float>(p.y() - lo.y());
      fz_[s] = static_cast<float>(p.z() - lo.z());
      if (s == 0 || keys[s] != keys[s - 1]) {
        cell_key_.push_back(keys[s]);
        cell_start_.push_back(static_cast<std::uint32_t>(s));
        cell_pos_.push_back({static_cast<std::int32_t>(coord(p.x(), 0)),
                             static_cast<std::int32_t>(coord(p.y(), 1)),
                             static_cast<std::int32_t>(coord(p.z(), 2))});
      }
    }
    cell_start_.push_back(static_cast<std::uint32_t>(n));
    // Sentinels: a key no bound passes, one per lane of advance() below.
    cell_key_.insert(cell_key_.end(), key_pad, std::numeric_limits<std::uint64_t>::max());
  }

  /// Every cell's runs.
  void find_runs() {
    // The 3 x 3 super-rows around a cell's super-row hold every cell within reach (2 cells:
    // the 5 rows y - 2 .. y + 2 lie in 3 super-rows, whatever the parity of y); each gives
    // one run, the window x - reach .. x + reach. One sweep with a pointer per super-row
    // (keys only grow along it) stores every cell's runs: O(9 cells) memory and time.
    const std::size_t cells = cell_key_.size() - key_pad;
    struct Row {
      std::int64_t dy2, dz2, offset;
    };
    std::array<Row, 9> rows{};
    std::size_t r9 = 0;
    for (std::int64_t dz2 = -1; dz2 <= 1; ++dz2) {
      for (std::int64_t dy2 = -1; dy2 <= 1; ++dy2)
        rows[r9++] = {dy2, dz2, (dz2 * dy2_ + dy2) * dims_[0] * 4};
    }
    // The nearest super-row first: a core test that stops at min_points stops sooner.
    std::swap(rows[0], rows[4]);
    std::array<std::size_t, 9> at{}, end{};
    // The first cell from p on with a key >= bound (the sentinels stop it). Keys ascend, so
    // the steps are the keys below bound among the next four, compared independently of each
    // other and without a branch; a longer move (to the next super-row) repeats it.
    const auto advance = [&](std::size_t p, std::uint64_t bound) {
      const std::uint64_t* k = cell_key_.data();
      for (;;) {
        static_assert(key_pad == 4, "four keys compared a step, four sentinels");
        const std::size_t steps = std::size_t{k[p] < bound} + std::size_t{k[p + 1] < bound} +
                                  std::size_t{k[p + 2] < bound} + std::size_t{k[p + 3] < bound};
        p += steps;
        if (steps < key_pad)
          return p;
      }
    };
    run_range_.resize(cells);
    runs_.reserve(cells * 4);
    for (std::size_t c = 0; c < cells; ++c) {
      // The cells of one group share their runs.
      if (c > 0 && same_group(c - 1, c)) {
        run_range_[c] = run_range_[c - 1];
        continue;
      }
      const auto first_run = static_cast<std::uint32_t>(runs_.size());
      const std::int64_t cx = cell_pos_[c].x;
      // Super-rows are numbered from 1: the one before the first and after the last hold no
      // cell, so every cell has its 3 x 3 around it without a bounds test.
      const std::int64_t sy = (cell_pos_[c].y >> 1) + 1, sz = (cell_pos_[c].z >> 1) + 1;
      // The key of this cell's super-row at x = 0, sub-cell 0.
      const std::uint64_t base =
          (static_cast<std::uint64_t>(sz) * static_cast<std::uint64_t>(dy2_) +
           static_cast<std::uint64_t>(sy)) *
          static_cast<std::uint64_t>(dims_[0]) * 4;
      const auto lo_x = static_cast<std::uint64_t>(std::max<std::int64_t>(cx - reach_, 0));
      const auto hi_x =
          static_cast<std::uint64_t>(std::min<std::int64_t>(cx + reach_, dims_[0] - 1));
      for (std::size_t r = 0; r < 9; ++r) {
        const Row& row = rows[r];
        const std::uint64_t b = base + static_cast<std::uint64_t>(row.offset);
        const std::uint64_t lo = b + lo_x * 4;
        const std::uint64_t hi = b + hi_x * 4 + 3;
        const std::size_t p = advance(at[r], lo);
        at[r] = p;
        const std::size_t q = advance(std::max(end[r], p), hi + 1);
        end[r] = q;
        if (q > p)
          runs_.push_back({static_cast<std::uint32_t>(p), static_cast<std::uint32_t>(q),
                           static_cast<std::int8_t>(row.dy2), static_cast<std::int8_t>(row.dz2)});
      }
      run_range_[c] = {first_run, static_cast<std::uint32_t>(runs_.size())};
    }
  }

  [[nodiscard]] std::int64_t coord(double v, int axis) const {
    // v >= origin (the bounding box's corner): truncation is floor, without a libm call.
    const auto c = static_cast<std::int64_t>((v - origin_[axis]) * inv_side_);
    return std::clamp<std::int64_t>(c, 0, dims_[static_cast<std::size_t>(axis)] - 1);
  }
  // Cells sorted by super-row (pairs of y and z rows), then x, then the 2 x 2 position in the
  // super-row: the cells of one super-row with x in a window are one contiguous run.
  [[nodiscard]] std::uint64_t key(std::int64_t x, std::int64_t y, std::int64_t z) const {
    const auto super = static_cast<std::uint64_t>((z >> 1) + 1) * static_cast<std::uint64_t>(dy2_) +
                       static_cast<std::uint64_t>((y >> 1) + 1);
    return (super * static_cast<std::uint64_t>(dims_[0]) + static_cast<std::uint64_t>(x)) * 4 +
           static_cast<std::uint64_t>((z & 1) * 2 + (y & 1));
  }
  using f4 = simd::f4;
  using i4 = simd::i4;
  static constexpr int lanes = 4;
  // Float squared distances from (px, py, pz) to slots j .. j + 3.
  [[nodiscard]] f4 d2_lanes(std::uint32_t j, f4 px, f4 py, f4 pz) const {
    const auto load = [](const float* p) {
      f4 v;
      std::memcpy(&v, p, sizeof v);
      return v;
    };
    const f4 dx = load(fx_.data() + j) - px;
    const f4 dy = load(fy_.data() + j) - py;
    const f4 dz = load(fz_.data() + j) - pz;
    return dx * dx + dy * dy + dz * dz;
  }
  double eps_ = 0.0;
  double eps2_ = 0.0;
  float feps2_ = 0.0f;
  float band_ = 0.0f;
  float fside_ = 1.0f, fmargin_ = 0.0f;  // cell side and a rounding margin, in float
  std::vector<float> fx_, fy_, fz_;      // by slot, relative to origin_, padded
  double side_ = 1.0;
  double inv_side_ = 1.0;
  bool clique_ = true;
  int reach_ = 2;
  std::array<std::int64_t, 3> dims_{1, 1, 1};
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  std::vector<double> x_, y_, z_;                // by slot
  std::vector<std::uint32_t> order_;             // slot -> position in ids
  std::vector<std::uint64_t> keys_, sort_keys_;  // build scratch
  std::vector<std::uint32_t> sort_values_;
  static constexpr std::size_t key_pad = 4;
  std::vector<std::uint64_t> cell_key_;    // per cell, ascending, then key_pad sentinels
  std::vector<std::uint32_t> cell_start_;  // per cell + 1
  struct CellPos {
    std::int32_t x, y, z;
  };
  std::vector<CellPos> cell_pos_;                        // per cell: its coordinates on the grid
  std::vector<std::array<std::uint32_t, 2>> run_range_;  // per cell: its runs in runs_
  std::vector<Run> runs_;
  std::int64_t dy2_ = 1;  // super-rows along y
  // cell_reach() by offset (dx, dy, dz), each in [-reach_table, reach_side - 1 - reach_table].
  static constexpr int reach_table = 3;
  static constexpr int reach_side = 8;  // offsets -3 .. 4
  std::array<std::uint8_t, reach_side * reach_side * reach_side> reach_code_{};
};

}  // namespace handpose::detail
