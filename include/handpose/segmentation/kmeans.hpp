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
  constexpr std::size_t block = 4096;
  const std::size_t blocks = (n + block - 1) / block;
  // 1. k-means++ seeding (Arthur & Vassilvitskii 2007): the first centre uniform, each next
  //    one drawn with probability proportional to the squared distance to the nearest centre.
  Rng rng(p.seed);
  std::vector<Eigen::Vector3d> centres;
  centres.reserve(k);
  centres.push_back(pts[rng.below(n)]);
  std::vector<double> d2(n);
  std::vector<double> block_sum(blocks);
  for (std::size_t i = 0; i < n; ++i)
    d2[i] = (pts[i] - centres[0]).squaredNorm();
  while (centres.size() < k) {
    double total = 0.0;
    for (std::size_t b = 0; b < blocks; ++b) {
      double s = 0.0;
      for (std::size_t i = b * block; i < std::min(n, (b + 1) * block); ++i)
        s += d2[i];
      block_sum[b] = s;
      total += s;
    }
    if (!(total > 0.0)) {  // fewer than k distinct points
      finish_clustering(out, cloud, in);
      out.status = Status::degenerate;
      return out;
    }
    // The point where the running sum of d2 passes u (blocks first, then points).
    double u = rng.unit() * total;
    std::size_t b = 0;
    while (b + 1 < blocks && u >= block_sum[b]) {
      u -= block_sum[b];
      ++b;
    }
    std::size_t pick = std::numeric_limits<std::size_t>::max();
    std::size_t last_positive = pick;
    for (std::size_t i = b * block; i < std::min(n, (b + 1) * block); ++i) {
      if (d2[i] > 0.0)
        last_positive = i;
      if (u < d2[i]) {
        pick = i;
        break;
      }
      u -= d2[i];
    }
    if (pick == std::numeric_limits<std::size_t>::max())
      pick = last_positive;  // rounding ran past the end of the block
    if (pick == std::numeric_limits<std::size_t>::max()) {
      for (std::size_t i = n; i-- > 0;) {  // an empty last block after rounding
        if (d2[i] > 0.0) {
          pick = i;
          break;
        }
      }
    }
    centres.push_back(pts[pick]);
    const Eigen::Vector3d c = centres.back();
    for (std::size_t i = 0; i < n; ++i)
      d2[i] = std::min(d2[i], (pts[i] - c).squaredNorm());
  }
  // 2. Lloyd iterations: assign to the nearest centre (ties: the lower centre), move each
  //    centre to its points' mean; an empty cluster takes the point farthest from its centre.
  std::vector<std::int32_t> assign(n, -1);
  std::vector<Eigen::Vector3d> sums(blocks * k);
  std::vector<std::uint32_t> counts(blocks * k);
  std::vector<std::uint8_t> changed(blocks);
  int iterations = 0;
  for (;;) {
    for_each_block(n, block, p.num_threads,
                   [&](std::size_t first, std::size_t last, std::size_t b) {
                     std::fill(sums.begin() + static_cast<std::ptrdiff_t>(b * k),
                               sums.begin() + static_cast<std::ptrdiff_t>((b + 1) * k),
                               Eigen::Vector3d::Zero());
                     std::fill(counts.begin() + static_cast<std::ptrdiff_t>(b * k),
                               counts.begin() + static_cast<std::ptrdiff_t>((b + 1) * k), 0u);
                     changed[b] = 0;
                     for (std::size_t i = first; i < last; ++i) {
                       std::int32_t best = 0;
                       double best_d2 = (pts[i] - centres[0]).squaredNorm();
                       for (std::size_t c = 1; c < k; ++c) {
                         const double e = (pts[i] - centres[c]).squaredNorm();
                         if (e < best_d2) {
                           best_d2 = e;
                           best = static_cast<std::int32_t>(c);
                         }
                       }
                       changed[b] |= assign[i] != best ? 1 : 0;
                       assign[i] = best;
                       d2[i] = best_d2;
                       sums[b * k + static_cast<std::size_t>(best)] += pts[i];
                       ++counts[b * k + static_cast<std::size_t>(best)];
                     }
                   });
    bool any_changed = false;
    for (std::size_t b = 0; b < blocks; ++b)
      any_changed = any_changed || changed[b] != 0;
    if (!any_changed || iterations == p.max_iterations)
      break;
    ++iterations;
    double max_shift = 0.0;
    std::vector<std::uint8_t> taken(n, 0);
    for (std::size_t c = 0; c < k; ++c) {
      Eigen::Vector3d s = Eigen::Vector3d::Zero();
      std::uint32_t cnt = 0;
      for (std::size_t b = 0; b < blocks; ++b) {
        s += sums[b * k + c];
        cnt += counts[b * k + c];
      }
      Eigen::Vector3d next;
      if (cnt > 0) {
        next = s / static_cast<double>(cnt);
      } else {
        std::size_t far = 0;
        double far_d2 = -1.0;
        for (std::size_t i = 0; i < n; ++i) {
          if (taken[i] == 0 && d2[i] > far_d2) {
            far_d2 = d2[i];
            far = i;
          }
        }
        taken[far] = 1;
        next = pts[far];
      }
      max_shift = std::max(max_shift, (next - centres[c]).norm());
      centres[c] = next;
    }
    if (max_shift <= p.tolerance) {
      // Centres settled: one more assignment pass makes labels match them.
      for_each_block(n, block, p.num_threads,
                     [&](std::size_t first, std::size_t last, std::size_t) {
                       for (std::size_t i = first; i < last; ++i) {
                         std::int32_t best = 0;
                         double best_d2 = (pts[i] - centres[0]).squaredNorm();
                         for (std::size_t c = 1; c < k; ++c) {
                           const double e = (pts[i] - centres[c]).squaredNorm();
                           if (e < best_d2) {
                             best_d2 = e;
                             best = static_cast<std::int32_t>(c);
                           }
                         }
                         assign[i] = best;
                       }
                     });
      break;
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    out.labels[in.position(i)] = assign[i];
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
