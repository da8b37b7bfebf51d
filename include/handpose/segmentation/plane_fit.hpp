// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>
#include <handpose/core/status.hpp>

namespace handpose {

/// Parameters of fit_plane_ransac(). Defaults suit Kinect-like depth data in metres.
struct PlaneRansacParams {
  /// [m] a point within this distance of a plane is in its consensus set. The paper used
  /// 0.1 m (its figure also shows 0.16 and 0.01); 0.02 m keeps a hand resting near a wall.
  double distance_threshold = 0.02;
  int max_iterations = 1000;  ///< minimal samples drawn at most (paper: 1000)
  /// Stop once a sample free of outliers has been drawn with this probability:
  /// k = log(1 - confidence) / log(1 - w^3), w the best inlier share so far. 1 = always draw
  /// max_iterations samples.
  double confidence = 0.99;
  std::uint64_t seed = 0;
  int num_threads = 1;  ///< 0 = all cores; the result does not depend on it
  /// Hypotheses are scored on this many randomly drawn points; the best `verify_candidates`
  /// of them are then counted on every point. 0 = score every hypothesis on every point.
  std::size_t scoring_points = 4096;
  int verify_candidates = 4;
  /// Least-squares (PCA) refits of the best consensus set on all its points, the inliers
  /// collected again after each: the first always, further ones while they grow the set
  /// (before them, the refit is iterated on the scoring points). 0 = report the best
  /// minimal-sample plane.
  int refinements = 1;

  void validate() const {
    if (!(distance_threshold > 0.0) || !std::isfinite(distance_threshold)) {
      throw std::invalid_argument("PlaneRansacParams: distance_threshold must be > 0 and finite");
    }
    if (max_iterations < 1)
      throw std::invalid_argument("PlaneRansacParams: max_iterations must be >= 1");
    if (!(confidence > 0.0 && confidence <= 1.0)) {
      throw std::invalid_argument("PlaneRansacParams: confidence must be in (0, 1]");
    }
    if (num_threads < 0)
      throw std::invalid_argument("PlaneRansacParams: num_threads must be >= 0");
    if (verify_candidates < 1)
      throw std::invalid_argument("PlaneRansacParams: verify_candidates must be >= 1");
    if (refinements < 0)
      throw std::invalid_argument("PlaneRansacParams: refinements must be >= 0");
  }
};

/// Result of fit_plane_ransac().
struct PlaneFit {
  /// (n, d) with |n| = 1 and n.p + d = 0 on the plane; the sign makes d >= 0, so n points to
  /// the side of the origin (towards the sensor, for points in camera coordinates).
  Eigen::Vector4d plane = Eigen::Vector4d::Zero();
  /// Cloud indices of the points within distance_threshold of `plane`, ascending.
  std::vector<std::uint32_t> inliers;
  int iterations = 0;                 ///< minimal samples drawn
  double rms_distance = 0.0;          ///< [m] RMS distance of the inliers to the plane
  std::size_t skipped_nonfinite = 0;  ///< non-finite input points
  Status status = Status::too_few_points;
  [[nodiscard]] bool ok() const noexcept { return status == Status::ok; }
  /// Signed distance [m] of p to the plane (positive on the origin's side).
  [[nodiscard]] double signed_distance(const Eigen::Vector3d& p) const {
    return plane.head<3>().dot(p) + plane[3];
  }
};

}  // namespace handpose
