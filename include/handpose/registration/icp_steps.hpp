// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

// The steps of an ICP run on an IcpTarget (icp_target.hpp): the score of a pass's matches,
// the convergence test, trimming, the closed-form update and its acceleration.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/core/status.hpp>
#include <handpose/detail/math.hpp>
#include <handpose/registration/icp_model.hpp>
#include <handpose/registration/icp_params.hpp>
#include <handpose/registration/rigid.hpp>
#include <handpose/search/nn_grid.hpp>

namespace handpose {

/// A run's scratch: the correspondence state per model point, reused across iterations, runs
/// and restarts (one per thread).
struct IcpWorkspace {
  std::vector<detail::NnGrid::Point> match;  // current correspondence (grid-local) per model point
  std::vector<float> d2;                     // its squared distance; +inf = none
  std::vector<std::uint8_t> changed;
  std::vector<float> sorted;  // for trimming
  void reset(std::size_t n) {
    match.assign(
        n, detail::NnGrid::Point{0.0f, 0.0f, 0.0f, std::numeric_limits<std::uint32_t>::max()});
    d2.assign(n, std::numeric_limits<float>::infinity());
    changed.assign(n, 0);
  }
};

namespace detail {

/// Largest displacement of any model point between two poses: 2 sin(angle/2) radius plus the
/// centroid's displacement.
[[nodiscard]] inline double pose_motion(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                                        const IcpModel& m) {
  const double angle = rotation_angle(b.linear() * a.linear().transpose());
  return 2.0 * std::sin(0.5 * angle) * m.radius + (b * m.centroid - a * m.centroid).norm();
}

using Vector6 = Eigen::Matrix<double, 6, 1>;

// Acceleration: steps count as aligned within 40 deg (Besl & McKay use 10 deg), and the factor
// doubles up to 2^5; why 40: benchmarks/README.md ("lab notes", stochastic_success).
inline constexpr double accel_alignment = 0.6981;  // [rad]

/// A pose step a -> b as (radius * rotation vector, centroid displacement), both in metres.
[[nodiscard]] inline Vector6 step_vector(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                                         const IcpModel& m) {
  const Eigen::AngleAxisd dR(b.linear() * a.linear().transpose());
  Vector6 v;
  v.head<3>() = (std::max(m.radius, 1e-9) * dR.angle()) * dR.axis();
  v.tail<3>() = b * m.centroid - a * m.centroid;
  return v;
}

/// The pose a moved by `factor` times a step_vector: the centroid moves factor times as far,
/// and the rotation about it is factor times as large.
[[nodiscard]] inline Eigen::Isometry3d extrapolate(const Eigen::Isometry3d& a, const Vector6& step,
                                                   double factor, const IcpModel& m) {
  const Eigen::Vector3d w = step.head<3>() * (factor / std::max(m.radius, 1e-9));
  const double angle = w.norm();
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = (angle > 0.0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix()
                              : Eigen::Matrix3d::Identity()) *
                 a.linear();
  const Eigen::Vector3d c = a * m.centroid + factor * step.tail<3>();
  out.translation() = c - out.linear() * m.centroid;
  return out;
}

/// A pass's correspondences summed: how many lie within the maximum distance, their squared
/// distances, whether any changed, and the truncated mean square (a point without a
/// correspondence counts at the maximum) that acceleration compares.
struct PassScore {
  std::size_t count = 0;
  double sum_d2 = 0.0;
  bool any_changed = false;
  double score = 0.0;
};

[[nodiscard]] inline PassScore score_pass(const IcpWorkspace& ws, float max_d2, double max_d) {
  const std::size_t n = ws.d2.size();
  PassScore s;
  for (std::size_t i = 0; i < n; ++i) {
    if (ws.d2[i] <= max_d2) {
      ++s.count;
      s.sum_d2 += static_cast<double>(ws.d2[i]);
    }
    s.any_changed = s.any_changed || ws.changed[i] != 0;
  }
  s.score = std::isfinite(max_d) ? (s.sum_d2 + static_cast<double>(n - s.count) * max_d * max_d) /
                                       static_cast<double>(n)
                                 : s.sum_d2 / static_cast<double>(n);
  return s;
}

/// The squared distance under which the (1 - trim_fraction) closest correspondences lie (at
/// least 3 of them); max_d2 without trimming.
[[nodiscard]] inline float trimmed_bound(IcpWorkspace& ws, float max_d2, double trim_fraction) {
  if (!(trim_fraction > 0.0))
    return max_d2;
  ws.sorted.clear();
  for (const float d2 : ws.d2) {
    if (d2 <= max_d2)
      ws.sorted.push_back(d2);
  }
  const auto keep = static_cast<std::size_t>(
      std::ceil((1.0 - trim_fraction) * static_cast<double>(ws.sorted.size())));
  const std::size_t kth = std::clamp<std::size_t>(keep, 3, ws.sorted.size()) - 1;
  std::nth_element(ws.sorted.begin(), ws.sorted.begin() + static_cast<std::ptrdiff_t>(kth),
                   ws.sorted.end());
  return ws.sorted[kth];
}

/// The closed-form rigid fit (Umeyama, no scale) of the model's points to their matches
/// within keep_d2, in grid-local coordinates.
[[nodiscard]] inline RigidFit fit_matches(const IcpModel& model, const IcpWorkspace& ws,
                                          float keep_d2) {
  RigidMoments m;
  for (std::size_t i = 0; i < ws.d2.size(); ++i) {
    if (ws.d2[i] <= keep_d2) {
      const auto& q = ws.match[i];
      m.add(model.local[i], Eigen::Vector3d(q.x, q.y, q.z));
    }
  }
  return solve_rigid(m, Scaling::none);
}

/// Point-to-point ICP creeps along smooth surfaces in one direction with shrinking steps. When
/// two plain steps in a row point the same way (within accel_alignment in the 6-D space of
/// centroid motion and rotation times the model radius), the step is extrapolated by a factor
/// that doubles each time (2, 4, ... 32), in the spirit of Besl & McKay's accelerated ICP; the
/// next pass checks the score and falls back to the plain step if it got worse.
struct IcpAcceleration {
  Eigen::Isometry3d plain;  ///< the plain step the last extrapolation started from
  double base_score = std::numeric_limits<double>::infinity();  ///< the score it started at
  bool extrapolated = false;                                    ///< the pose is extrapolated
  Vector6 previous_step = Vector6::Zero();
  int streak = 0;  ///< plain steps in a row that shared the direction

  explicit IcpAcceleration(const Eigen::Isometry3d& initial) : plain(initial) {}

  /// The pose to take after the plain step T -> next at `score`: next, or farther along.
  [[nodiscard]] Eigen::Isometry3d step(const Eigen::Isometry3d& T, const Eigen::Isometry3d& next,
                                       double score, const IcpModel& model) {
    const Vector6 step = step_vector(T, next, model);
    const double norms = step.norm() * previous_step.norm();
    const bool aligned = norms > 0.0 && step.dot(previous_step) > std::cos(accel_alignment) * norms;
    previous_step = step;
    streak = aligned ? std::min(streak + 1, 5) : 0;
    if (streak == 0)
      return next;
    plain = next;
    base_score = score;
    extrapolated = true;
    return extrapolate(T, step, static_cast<double>(1 << streak), model);
  }
};

/// What the convergence test of a run remembers between passes.
struct IcpProgress {
  double previous_rmse = std::numeric_limits<double>::quiet_NaN();
  double previous_motion = std::numeric_limits<double>::infinity();
  double motion = std::numeric_limits<double>::infinity();  ///< [m] the last step's motion
  bool reverted = false;  ///< the last pass looked at a rejected pose, not at T's parent

  /// Whether the run has converged after `pass` at `rmse`: the same pairs after a plain step
  /// (a fixed point), or the pose cannot move more than motion_tolerance in the iterations
  /// left at its recent speed (the larger of the last two steps: steps are not monotone)
  /// while the RMSE changes by at most `tolerance` of itself.
  [[nodiscard]] bool converged(const IcpParams& p, int pass, bool any_changed, int streak,
                               double rmse) const {
    if (!(p.tolerance > 0.0 && pass > 0))
      return false;
    if (!any_changed && streak == 0 && !reverted)
      return true;
    const double change = std::abs(previous_rmse - rmse);
    const double speed = std::max(motion, previous_motion);
    const double left = static_cast<double>(p.max_iterations - pass);
    return change <= p.tolerance * rmse && speed * left <= p.motion_tolerance;
  }
};

}  // namespace detail

}  // namespace handpose
