// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <handpose/cloud/concept.hpp>
#include <handpose/core/status.hpp>
#include <handpose/detail/math.hpp>

namespace handpose {

/// Whether estimate_rigid also estimates a uniform scale (Umeyama 1991).
enum class Scaling : std::uint8_t { none, uniform };

struct RigidParams {
  Scaling scaling = Scaling::none;
  void validate() const {}
};

/// Result of estimate_rigid: target ~ scale * R * source + t.
struct RigidFit {
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();  ///< rotation R, t
  double scale = 1.0;                                                 ///< 1 unless Scaling::uniform
  double residual = 0.0;              ///< [m^2] sum of w |target - (s R source + t)|^2, closed form
  double rmse = 0.0;                  ///< [m] sqrt(residual / sum of weights)
  std::size_t used_pairs = 0;         ///< finite pairs with a positive weight
  std::size_t skipped_nonfinite = 0;  ///< pairs with a non-finite source or target point
  Status status = Status::too_few_points;
  [[nodiscard]] bool ok() const noexcept { return status == Status::ok; }
  /// The full similarity transform (scale * R, t).
  [[nodiscard]] Eigen::Affine3d similarity() const {
    Eigen::Affine3d A = Eigen::Affine3d::Identity();
    A.linear() = scale * T_target_source.linear();
    A.translation() = T_target_source.translation();
    return A;
  }
};

namespace detail {

/// Weighted first and second moments of point pairs (s, t), in coordinates relative to two
/// reference points chosen by the caller (near the data, to avoid cancellation).
struct RigidMoments {
  double weight = 0.0;
  std::size_t pairs = 0;
  Eigen::Vector3d sum_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_t = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum_ts = Eigen::Matrix3d::Zero();  ///< sum w t s^T
  double sum_ss = 0.0;                               ///< sum w |s|^2
  double sum_tt = 0.0;                               ///< sum w |t|^2

  [[gnu::always_inline]] inline void add(const Eigen::Vector3d& s, const Eigen::Vector3d& t,
                                         double w = 1.0) {
    weight += w;
    ++pairs;
    sum_s += w * s;
    sum_t += w * t;
    sum_ts.noalias() += (w * t) * s.transpose();
    sum_ss += w * s.squaredNorm();
    sum_tt += w * t.squaredNorm();
  }
  void merge(const RigidMoments& o) {
    weight += o.weight;
    pairs += o.pairs;
    sum_s += o.sum_s;
    sum_t += o.sum_t;
    sum_ts += o.sum_ts;
    sum_ss += o.sum_ss;
    sum_tt += o.sum_tt;
  }
};

/// Closed-form solution from moments (Kabsch with the reflection fix; Umeyama's scale).
/// The transform maps the caller's source-relative frame to its target-relative frame.
[[nodiscard]] inline RigidFit solve_rigid(const RigidMoments& m, Scaling scaling) {
  RigidFit fit;
  fit.used_pairs = m.pairs;
  if (m.pairs < 3 || !(m.weight > 0.0)) {
    fit.status = Status::too_few_points;
    return fit;
  }
  const Eigen::Vector3d mu_s = m.sum_s / m.weight;
  const Eigen::Vector3d mu_t = m.sum_t / m.weight;
  // N = sum w t' s'^T, the paper's sum p'_i m'_i^T.
  const Eigen::Matrix3d N = m.sum_ts - m.weight * mu_t * mu_s.transpose();
  const double ss = std::max(0.0, m.sum_ss - m.weight * mu_s.squaredNorm());
  const double tt = std::max(0.0, m.sum_tt - m.weight * mu_t.squaredNorm());
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(N, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d& sigma = svd.singularValues();
  if (!(ss > 0.0) || !(tt > 0.0) || !(sigma(0) > 1e-12 * std::sqrt(ss * tt)) ||
      !(sigma(1) > rank_tolerance * sigma(0))) {
    fit.status = Status::degenerate;  // coincident or collinear: rotation not determined
    return fit;
  }
  const Eigen::Matrix3d& U = svd.matrixU();
  const Eigen::Matrix3d& V = svd.matrixV();
  // Reflection fix: R = U diag(1, 1, det(U V^T)) V^T; the smallest singular value flips sign.
  const double d = (U * V.transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  Eigen::Vector3d D(1.0, 1.0, d);
  const Eigen::Matrix3d R = U * D.asDiagonal() * V.transpose();
  const double trace = sigma(0) + sigma(1) + d * sigma(2);
  double s = 1.0;
  double residual = 0.0;
  if (scaling == Scaling::uniform) {
    s = trace / ss;
    residual = tt - trace * trace / ss;
  } else {
    // The paper's minimal error: sum(|p'|^2 + |m'|^2) - 2 (s1 + s2 + s3).
    residual = ss + tt - 2.0 * trace;
  }
  fit.scale = s;
  fit.residual = std::max(0.0, residual);
  fit.rmse = std::sqrt(fit.residual / m.weight);
  fit.T_target_source.linear() = R;
  fit.T_target_source.translation() = mu_t - s * R * mu_s;
  fit.status = Status::ok;
  return fit;
}

template <class Source, class Target, class WeightFn>
RigidFit estimate_rigid_impl(const Source& source, const Target& target, const WeightFn& weight,
                             const RigidParams& params) {
  params.validate();
  const std::size_t n = point_count(source);
  if (point_count(target) != n) {
    throw std::invalid_argument("estimate_rigid: source and target must have the same size");
  }
  // One pass, in coordinates relative to the first usable pair (the shifted-data form of the
  // moments): the sums then hold deviations of the cloud's own size, not of its distance
  // from the origin, so clouds far from the origin lose no precision.
  RigidMoments m;
  std::size_t skipped = 0;
  bool have_shift = false;
  Eigen::Vector3d cs = Eigen::Vector3d::Zero();
  Eigen::Vector3d ct = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d s = point3d(source, i);
    const Eigen::Vector3d t = point3d(target, i);
    if (!is_finite_point(s) || !is_finite_point(t)) {
      ++skipped;
      continue;
    }
    const double w = weight(i);
    if (!(w > 0.0))
      continue;
    if (!have_shift) {
      cs = s;
      ct = t;
      have_shift = true;
    }
    m.add(s - cs, t - ct, w);
  }
  RigidFit fit = solve_rigid(m, params.scaling);
  fit.skipped_nonfinite = skipped;
  if (fit.ok()) {
    // Undo the shift: t' = ct + t_rel - s R cs.
    const Eigen::Vector3d t_rel = fit.T_target_source.translation();
    fit.T_target_source.translation() = ct + t_rel - fit.scale * fit.T_target_source.linear() * cs;
  }
  return fit;
}

}  // namespace detail

/// Least-squares rigid (or similarity) transform between paired points: source[i] pairs with
/// target[i]. Kabsch via the SVD of the 3x3 cross-covariance with the reflection fix
/// (R = U diag(1, 1, det(U V^T)) V^T), Umeyama's uniform scale on request.
///
/// @param source, target  paired points [m], same size; a pair with a non-finite point is
///                        skipped and counted in skipped_nonfinite
/// @return  T_target_source (target ~ scale * R * source + t), the closed-form residual of the
///          paper, Status::too_few_points (< 3 usable pairs) or Status::degenerate (coincident
///          or collinear points: the rotation is not determined, none is made up)
/// @throws  std::invalid_argument when the sizes differ
/// @note    O(n), one pass, accumulation in double.
/// @code
///   const auto fit = handpose::estimate_rigid(model_points, scene_points);
///   if (fit.ok()) use(fit.T_target_source);
/// @endcode
template <point_cloud Source, point_cloud Target>
[[nodiscard]] RigidFit estimate_rigid(const Source& source, const Target& target,
                                      const RigidParams& params = {}) {
  return detail::estimate_rigid_impl(
      source, target, [](std::size_t) { return 1.0; }, params);
}

/// Weighted form: pair i counts with weights[i] >= 0 (a zero weight drops the pair).
/// @throws std::invalid_argument when the sizes differ or a weight is negative or not finite
template <point_cloud Source, point_cloud Target>
[[nodiscard]] RigidFit estimate_rigid(const Source& source, const Target& target,
                                      std::span<const double> weights,
                                      const RigidParams& params = {}) {
  if (weights.size() != point_count(source)) {
    throw std::invalid_argument("estimate_rigid: weights must have one entry per pair");
  }
  for (const double w : weights) {
    if (!(w >= 0.0) || !std::isfinite(w)) {
      throw std::invalid_argument("estimate_rigid: weights must be finite and >= 0");
    }
  }
  return detail::estimate_rigid_impl(
      source, target, [&](std::size_t i) { return weights[i]; }, params);
}

}  // namespace handpose
