// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// ICP's parameters and result.

#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>

#include <Eigen/Geometry>
#include <handpose/core/status.hpp>

namespace handpose {

/// Parameters of point-to-point ICP. Defaults are the paper's (30 iterations, 1e-5) with a
/// stopping rule that also watches the pose (see icp()).
struct IcpParams {
  int max_iterations = 30;  ///< closed-form updates at most (paper: 30)
  /// Stop when the relative change of the RMSE falls below this and the pose has stopped
  /// moving (see motion_tolerance). 0 = run every iteration.
  double tolerance = 1e-5;
  /// [m] a model point farther than this from its nearest data point has no correspondence.
  double max_correspondence_distance = std::numeric_limits<double>::infinity();
  /// Share of correspondences, the farthest ones, left out of each update (trimmed ICP).
  double trim_fraction = 0.0;
  /// [m] bound on how far any model point may still move when convergence is declared.
  double motion_tolerance = 1e-5;
  /// Extrapolate along runs of aligned steps (Besl & McKay's accelerated ICP), keeping only
  /// extrapolations that lower the error. Off by default: plain ICP, as in the paper.
  bool acceleration = false;
  /// 0 = all cores; the result does not depend on it. Models under 16,384 points run on the
  /// calling thread (spawning threads per pass would cost more than it saves).
  int num_threads = 1;

  void validate() const {
    if (max_iterations < 0)
      throw std::invalid_argument("IcpParams: max_iterations must be >= 0");
    if (!(tolerance >= 0.0) || !std::isfinite(tolerance))
      throw std::invalid_argument("IcpParams: tolerance must be >= 0 and finite");
    if (!(max_correspondence_distance > 0.0)) {
      throw std::invalid_argument("IcpParams: max_correspondence_distance must be > 0");
    }
    if (!(trim_fraction >= 0.0 && trim_fraction < 1.0)) {
      throw std::invalid_argument("IcpParams: trim_fraction must be in [0, 1)");
    }
    if (!(motion_tolerance >= 0.0) || !std::isfinite(motion_tolerance)) {
      throw std::invalid_argument("IcpParams: motion_tolerance must be >= 0 and finite");
    }
    if (num_threads < 0)
      throw std::invalid_argument("IcpParams: num_threads must be >= 0");
  }
};

/// Result of icp() and stochastic_icp().
struct IcpResult {
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();  ///< model -> data
  double rmse = std::numeric_limits<double>::infinity();              ///< [m] at T_target_source
  double fitness = 0.0;    ///< share of finite model points with a correspondence at the end
  int iterations = 0;      ///< closed-form updates applied
  bool converged = false;  ///< the stopping rule fired before max_iterations
  Status status = Status::too_few_points;
  std::size_t correspondences = 0;    ///< model points with a correspondence at the end
  std::size_t skipped_nonfinite = 0;  ///< non-finite model points
  int best_restart = -1;              ///< stochastic_icp: the restart that was refined
  [[nodiscard]] bool ok() const noexcept { return status == Status::ok; }
};

}  // namespace handpose
