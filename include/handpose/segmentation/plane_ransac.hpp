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
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <handpose/cloud/concept.hpp>
#include <handpose/core/random.hpp>
#include <handpose/core/status.hpp>
#include <handpose/segmentation/plane_fit.hpp>
#include <handpose/segmentation/plane_hypotheses.hpp>
#include <handpose/segmentation/plane_kernels.hpp>

namespace handpose {

/// RANSAC plane fit (Fischler & Bolles 1981), the paper's background subtraction.
///
/// Minimal samples of 3 distinct finite points (collinear samples are drawn but give no
/// hypothesis); each hypothesis is scored by its consensus (points within distance_threshold)
/// on `scoring_points` random points; sampling stops adaptively at `confidence` or at
/// max_iterations. The best `verify_candidates` hypotheses are counted on every point, the best
/// is refit by least squares (PCA of its inliers) and its inliers are collected again (and
/// refit again while that grows the set). `inliers` are always exactly the points within the
/// threshold of `plane`.
///
/// @return  Status::too_few_points (fewer than 3 finite points), Status::degenerate (every
///          sample was collinear: all points on a line, or coincident).
/// @note    Seeded: the same input and seed give the same plane for every num_threads.
///          O(max_iterations * scoring_points + n).
/// @code
///   const auto wall = handpose::fit_plane_ransac(cloud, {.distance_threshold = 0.01});
///   if (wall.ok()) remove(wall.inliers);
/// @endcode
template <point_cloud Cloud>
[[nodiscard]] PlaneFit fit_plane_ransac(const Cloud& cloud, const PlaneRansacParams& params = {});

/// The same on cloud[indices] (an index subset, without copying); `inliers` are cloud indices.
/// @throws std::invalid_argument for an index out of range
template <point_cloud Cloud>
[[nodiscard]] PlaneFit fit_plane_ransac(const Cloud& cloud, std::span<const std::uint32_t> indices,
                                        const PlaneRansacParams& params = {});

namespace detail {

/// The RANSAC fit of fit_plane_ransac() into `fit` (whose inliers' capacity is reused), with
/// `s`'s buffers. `rest` (optional) receives, when the fit is ok, the index of every finite
/// input point that is not an inlier, in input order (found in the same pass as the inliers).
template <point_cloud Cloud>
void plane_ransac(const PlaneInput<Cloud>& in, const PlaneRansacParams& p, PlaneScratch& s,
                  PlaneFit& fit, std::vector<std::uint32_t>* rest = nullptr) {
  std::vector<std::uint32_t> inliers = std::move(fit.inliers);
  fit = PlaneFit{};
  fit.inliers = std::move(inliers);
  fit.inliers.clear();
  if (in.n < 3 || !has_three_finite(in)) {
    fit.skipped_nonfinite = count_nonfinite(in);
    return;  // too_few_points
  }
  Rng rng(p.seed);
  FiniteDraw<Cloud> draw(in, rng, s.finite);
  const Eigen::Vector3d ref = in.point(draw());  // against cancellation far from the origin
  draw_scoring_points(in, p, ref, rng, draw, s.pick, s.scoring);
  fit.iterations = search_hypotheses(in, p, ref, draw, s);
  if (s.top.empty()) {
    fit.skipped_nonfinite = count_nonfinite(in);
    fit.status = Status::degenerate;
    return;
  }
  // Each of the best hypotheses is refit on the scoring points (cheap); then one pass over
  // every point picks among them and the winner is refit on all its points.
  std::vector<std::pair<Eigen::Vector4d, std::size_t>> candidates;  // plane, scoring count
  const auto fthr = static_cast<float>(p.distance_threshold);
  for (const auto& h : s.top) {
    candidates.push_back(p.refinements > 0 && !scores_every_point(p, in.n)
                             ? refine_on_scoring_points(s.scoring, h, fthr)
                             : std::pair<Eigen::Vector4d, std::size_t>{h.plane, h.score});
  }
  const Eigen::Vector4d plane =
      refine_on_all_points(in, ref, distinct_planes(candidates, p.distance_threshold), p);
  const Eigen::Vector3d normal = plane.head<3>();
  fit.plane = oriented_plane(normal, ref - normal * plane[3]);
  double sum_d2 = 0.0;
  plane_collect(in, ref, plane, p.distance_threshold, p.num_threads, fit.inliers, sum_d2,
                fit.skipped_nonfinite, rest);
  if (!in.indices.empty() && !std::is_sorted(fit.inliers.begin(), fit.inliers.end()))
    std::sort(fit.inliers.begin(), fit.inliers.end());
  fit.rms_distance =
      fit.inliers.empty() ? 0.0 : std::sqrt(sum_d2 / static_cast<double>(fit.inliers.size()));
  fit.status = Status::ok;
}

}  // namespace detail

/// fit_plane_ransac()'s buffers kept between calls: pass the same workspace frame after frame
/// and, once it has grown to the largest input, a fit on one thread allocates nothing of O(n)
/// (a fresh call on a VGA frame maps megabytes of scratch anew: benchmarks/README.md; with
/// several threads the inliers are still collected per block). `result` is the last call's
/// fit; not for two threads at once.
struct PlaneRansacWorkspace {
  PlaneFit result;
  detail::PlaneScratch scratch;
};

/// fit_plane_ransac() reusing `workspace`'s buffers; the same fit as without it. The result
/// stays valid until the next call with that workspace. Invalid params (or an index out of
/// range) throw before anything changes.
template <point_cloud Cloud>
const PlaneFit& fit_plane_ransac(const Cloud& cloud, const PlaneRansacParams& params,
                                 PlaneRansacWorkspace& workspace);

/// The same on cloud[indices], reusing `workspace`.
template <point_cloud Cloud>
const PlaneFit& fit_plane_ransac(const Cloud& cloud, std::span<const std::uint32_t> indices,
                                 const PlaneRansacParams& params, PlaneRansacWorkspace& workspace);

namespace detail {

/// The checks every fit_plane_ransac() makes before it changes anything.
template <point_cloud Cloud>
void check_plane_input(const Cloud& cloud, std::span<const std::uint32_t> indices,
                       const PlaneRansacParams& params, bool whole) {
  params.validate();
  const std::size_t n = point_count(cloud);
  if (whole && n > std::numeric_limits<std::uint32_t>::max()) {
    throw std::invalid_argument(
        "fit_plane_ransac: clouds of more than 2^32 - 1 points are not supported");
  }
  for (const std::uint32_t i : indices) {
    if (i >= n) {
      throw std::invalid_argument("fit_plane_ransac: index " + std::to_string(i) +
                                  " is out of range for a cloud of " + std::to_string(n) +
                                  " points");
    }
  }
}

}  // namespace detail

template <point_cloud Cloud>
const PlaneFit& fit_plane_ransac(const Cloud& cloud, const PlaneRansacParams& params,
                                 PlaneRansacWorkspace& workspace) {
  detail::check_plane_input(cloud, {}, params, true);
  detail::plane_ransac(detail::PlaneInput<Cloud>{cloud, {}, point_count(cloud)}, params,
                       workspace.scratch, workspace.result);
  return workspace.result;
}

template <point_cloud Cloud>
const PlaneFit& fit_plane_ransac(const Cloud& cloud, std::span<const std::uint32_t> indices,
                                 const PlaneRansacParams& params, PlaneRansacWorkspace& workspace) {
  detail::check_plane_input(cloud, indices, params, false);
  detail::plane_ransac(detail::PlaneInput<Cloud>{cloud, indices, indices.size()}, params,
                       workspace.scratch, workspace.result);
  return workspace.result;
}

template <point_cloud Cloud>
PlaneFit fit_plane_ransac(const Cloud& cloud, const PlaneRansacParams& params) {
  PlaneRansacWorkspace workspace;
  (void)fit_plane_ransac(cloud, params, workspace);
  return std::move(workspace.result);
}

template <point_cloud Cloud>
PlaneFit fit_plane_ransac(const Cloud& cloud, std::span<const std::uint32_t> indices,
                          const PlaneRansacParams& params) {
  PlaneRansacWorkspace workspace;
  (void)fit_plane_ransac(cloud, indices, params, workspace);
  return std::move(workspace.result);
}

}  // namespace handpose
