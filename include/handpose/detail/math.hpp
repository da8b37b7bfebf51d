// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace handpose::detail {

/// Rank test of a 3x3 cross-covariance: the second singular value must exceed this share of
/// the first. Exactly collinear data gives ~1e-16; real thin structures (a pencil seen from
/// the side) stay above 1e-4, so 1e-9 separates "undetermined" from "poorly conditioned".
inline constexpr double rank_tolerance = 1e-9;

/// Rotation angle [rad] of a rotation matrix, robust near 0 and pi.
[[nodiscard]] inline double rotation_angle(const Eigen::Matrix3d& R) {
  const double c = std::clamp((R.trace() - 1.0) * 0.5, -1.0, 1.0);
  const double s =
      0.5 * Eigen::Vector3d(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1)).norm();
  return std::atan2(s, c);
}

}  // namespace handpose::detail
