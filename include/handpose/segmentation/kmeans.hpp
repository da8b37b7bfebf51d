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

#include <Eigen/Core>
#include <handpose/cloud/concept.hpp>
#include <handpose/core/random.hpp>
#include <handpose/core/status.hpp>
#include <handpose/detail/parallel.hpp>
#include <handpose/segmentation/common.hpp>

namespace handpose {

/// Parameters of kmeans().
struct KMeansParams {
  int k = 2;                 ///< clusters
  int max_iterations = 100;  ///< Lloyd iterations at most
  /// [m] stop when no centre moves farther than this (or no assignment changes).
  double tolerance = 1e-6;
  std::uint64_t seed = 0;
  int num_threads = 1;  ///< 0 = all cores; the result does not depend on it

  void validate() const {
    if (k < 1)
      throw std::invalid_argument("KMeansParams: k must be >= 1");
    if (max_iterations < 0)
      throw std::invalid_argument("KMeansParams: max_iterations must be >= 0");
    if (!(tolerance >= 0.0))
      throw std::invalid_argument("KMeansParams: tolerance must be >= 0");
    if (num_threads < 0)
      throw std::invalid_argument("KMeansParams: num_threads must be >= 0");
  }
};

namespace detail {

/// Points per block of k-means' passes (the same work split for every thread count).
inline constexpr std::size_t kmeans_block = 4096;

/// The centre nearest to q (ties: the lower centre) and its squared distance in d2.
[[nodiscard]] inline std::int32_t nearest_centre(const Eigen::Vector3d& q,
                                                 const std::vector<Eigen::Vector3d>& centres,
                                                 double& d2) {
  std::int32_t best = 0;
  d2 = (q - centres[0]).squaredNorm();
  for (std::size_t c = 1; c < centres.size(); ++c) {
    const double e = (q - centres[c]).squaredNorm();
    if (e < d2) {
      d2 = e;
      best = static_cast<std::int32_t>(c);
    }
  }
  return best;
}

/// The point where the running sum of the weights passes u in [0, total) (blocks first, then
/// points); past the end through rounding, the last positive weight.
[[nodiscard]] inline std::size_t pick_weighted(const std::vector<double>& w,
                                               const std::vector<double>& block_sum, double u) {
  const std::size_t n = w.size();
  const std::size_t blocks = block_sum.size();
  constexpr std::size_t none = std::numeric_limits<std::size_t>::max();
  std::size_t b = 0;
  while (b + 1 < blocks && u >= block_sum[b]) {
    u -= block_sum[b];
    ++b;
  }
  std::size_t pick = none;
  std::size_t last_positive = none;
  for (std::size_t i = b * kmeans_block; i < std::min(n, (b + 1) * kmeans_block); ++i) {
    if (w[i] > 0.0)
      last_positive = i;
    if (u < w[i]) {
      pick = i;
      break;
    }
    u -= w[i];
  }
  if (pick == none)
    pick = last_positive;  // rounding ran past the end of the block
  if (pick == none) {
    for (std::size_t i = n; i-- > 0;) {  // an empty last block after rounding
      if (w[i] > 0.0)
        return i;
    }
  }
  return pick;
}

/// k-means++ seeding (Arthur & Vassilvitskii 2007): the first centre uniform, each next one
/// drawn with probability proportional to the squared distance to the nearest centre, left in
/// d2. False when there are fewer than k distinct points.
[[nodiscard]] inline bool seed_centres(const std::vector<Eigen::Vector3d>& pts, std::size_t k,
                                       Rng& rng, std::vector<double>& d2,
                                       std::vector<Eigen::Vector3d>& centres) {
  const std::size_t n = pts.size();
  const std::size_t blocks = (n + kmeans_block - 1) / kmeans_block;
  centres.reserve(k);
  centres.push_back(pts[rng.below(n)]);
  d2.resize(n);
  std::vector<double> block_sum(blocks);
  for (std::size_t i = 0; i < n; ++i)
    d2[i] = (pts[i] - centres[0]).squaredNorm();
  while (centres.size() < k) {
    double total = 0.0;
    for (std::size_t b = 0; b < blocks; ++b) {
      double s = 0.0;
      for (std::size_t i = b * kmeans_block; i < std::min(n, (b + 1) * kmeans_block); ++i)
        s += d2[i];
      block_sum[b] = s;
      total += s;
    }
    if (!(total > 0.0))
      return false;
    centres.push_back(pts[pick_weighted(d2, block_sum, rng.unit() * total)]);
    const Eigen::Vector3d c = centres.back();
    for (std::size_t i = 0; i < n; ++i)
      d2[i] = std::min(d2[i], (pts[i] - c).squaredNorm());
  }
  return true;
}

/// Lloyd's iterations (assign to the nearest centre, move each centre to its points' mean)
/// over points in blocks, with per-block sums so the result does not depend on the threads.
class Lloyd {
 public:
  Lloyd(const std::vector<Eigen::Vector3d>& pts, std::vector<Eigen::Vector3d>& centres,
        std::vector<double>& d2, int num_threads)
      : pts_(pts),
        centres_(centres),
        d2_(d2),
        num_threads_(num_threads),
        n_(pts.size()),
        k_(centres.size()),
        blocks_((n_ + kmeans_block - 1) / kmeans_block),
        assign_(n_, -1),
        sums_(blocks_ * k_),
        counts_(blocks_ * k_),
        changed_(blocks_) {}

  /// Assigns every point to its nearest centre, summing each centre's points; whether any
  /// assignment changed.
  bool assign() {
    for_each_block(
        n_, kmeans_block, num_threads_, [&](std::size_t first, std::size_t last, std::size_t b) {
          const auto at = [&](std::size_t c) { return static_cast<std::ptrdiff_t>(b * k_ + c); };
          std::fill(sums_.begin() + at(0), sums_.begin() + at(k_), Eigen::Vector3d::Zero());
          std::fill(counts_.begin() + at(0), counts_.begin() + at(k_), 0u);
          changed_[b] = 0;
          for (std::size_t i = first; i < last; ++i) {
            const std::int32_t best = nearest_centre(pts_[i], centres_, d2_[i]);
            changed_[b] |= assign_[i] != best ? 1 : 0;
            assign_[i] = best;
            sums_[b * k_ + static_cast<std::size_t>(best)] += pts_[i];
            ++counts_[b * k_ + static_cast<std::size_t>(best)];
          }
        });
    return std::any_of(changed_.begin(), changed_.end(), [](std::uint8_t c) { return c != 0; });
  }

  /// Moves each centre to its points' mean; an empty cluster takes the point farthest from
  /// its centre (each point once). The largest move [m].
  double move_centres() {
    double max_shift = 0.0;
    std::vector<std::uint8_t> taken(n_, 0);
    for (std::size_t c = 0; c < k_; ++c) {
      Eigen::Vector3d s = Eigen::Vector3d::Zero();
      std::uint32_t cnt = 0;
      for (std::size_t b = 0; b < blocks_; ++b) {
        s += sums_[b * k_ + c];
        cnt += counts_[b * k_ + c];
      }
      const Eigen::Vector3d next =
          cnt > 0 ? Eigen::Vector3d(s / static_cast<double>(cnt)) : pts_[take_farthest(taken)];
      max_shift = std::max(max_shift, (next - centres_[c]).norm());
      centres_[c] = next;
    }
    return max_shift;
  }

  /// Labels every point by its nearest centre (once the centres have settled).
  void relabel() {
    for_each_block(n_, kmeans_block, num_threads_,
                   [&](std::size_t first, std::size_t last, std::size_t) {
                     double d2 = 0.0;
                     for (std::size_t i = first; i < last; ++i)
                       assign_[i] = nearest_centre(pts_[i], centres_, d2);
                   });
  }

  [[nodiscard]] const std::vector<std::int32_t>& labels() const { return assign_; }

 private:
  std::size_t take_farthest(std::vector<std::uint8_t>& taken) const {
    std::size_t far = 0;
    double far_d2 = -1.0;
    for (std::size_t i = 0; i < n_; ++i) {
      if (taken[i] == 0 && d2_[i] > far_d2) {
        far_d2 = d2_[i];
        far = i;
      }
    }
    taken[far] = 1;
    return far;
  }

  const std::vector<Eigen::Vector3d>& pts_;
  std::vector<Eigen::Vector3d>& centres_;
  std::vector<double>& d2_;
  int num_threads_;
  std::size_t n_, k_, blocks_;
  std::vector<std::int32_t> assign_;
  std::vector<Eigen::Vector3d> sums_;
  std::vector<std::uint32_t> counts_;
  std::vector<std::uint8_t> changed_;
};

template <point_cloud Cloud>
Clustering kmeans(const Cloud& cloud, const FiniteInput& in, const KMeansParams& p) {
  Clustering out;
  out.labels.assign(in.input_size, -1);
  const std::size_t n = in.ids.size();
  const auto k = static_cast<std::size_t>(p.k);
  if (n < k) {
    finish_clustering(out, cloud, in);
    out.status = Status::too_few_points;
    return out;
  }
  // Points relative to the first one (against cancellation far from the origin).
  const Eigen::Vector3d ref = point3d(cloud, in.ids[0]);
  std::vector<Eigen::Vector3d> pts(n);
  for (std::size_t i = 0; i < n; ++i)
    pts[i] = point3d(cloud, in.ids[i]) - ref;
  Rng rng(p.seed);
  std::vector<Eigen::Vector3d> centres;
  std::vector<double> d2;
  if (!seed_centres(pts, k, rng, d2, centres)) {
    finish_clustering(out, cloud, in);
    out.status = Status::degenerate;
    return out;
  }
  Lloyd lloyd(pts, centres, d2, p.num_threads);
  int iterations = 0;
  while (lloyd.assign() && iterations != p.max_iterations) {
    ++iterations;
    if (lloyd.move_centres() <= p.tolerance) {
      lloyd.relabel();  // the labels match the settled centres
      break;
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    out.labels[in.position(i)] = lloyd.labels()[i];
  finish_clustering(out, cloud, in);
  out.iterations = iterations;
  return out;
}

}  // namespace detail

/// k-means (Lloyd) with k-means++ seeding, seeded: the same input and seed give the same
/// labels for every num_threads. Every finite point gets a cluster; clusters are numbered by
/// size, largest first, and `centroids` are their means.
/// @return  Status::too_few_points (fewer finite points than k), Status::degenerate (fewer
///          than k distinct points).
template <point_cloud Cloud>
[[nodiscard]] Clustering kmeans(const Cloud& cloud, const KMeansParams& params = {}) {
  params.validate();
  return detail::kmeans(cloud, detail::FiniteInput::of(cloud, "kmeans"), params);
}

/// The same on cloud[indices]: one label per entry of `indices`.
template <point_cloud Cloud>
[[nodiscard]] Clustering kmeans(const Cloud& cloud, std::span<const std::uint32_t> indices,
                                const KMeansParams& params = {}) {
  params.validate();
  return detail::kmeans(cloud, detail::FiniteInput::of(cloud, indices, "kmeans"), params);
}

}  // namespace handpose
