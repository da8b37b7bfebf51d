// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// Point-to-point ICP, the paper's standard_ICP, and the paper's per-template error.

#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <stdexcept>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <handpose/cloud/concept.hpp>
#include <handpose/registration/icp_model.hpp>
#include <handpose/registration/icp_params.hpp>
#include <handpose/registration/icp_target.hpp>
#include <handpose/search/kdtree.hpp>

namespace handpose {

/// What icp() keeps between calls when it is given one: the model's copy, the run's
/// workspace and the target grid's memory, so calls frame after frame allocate nothing.
struct IcpScratch {
  IcpModel model;
  IcpWorkspace workspace;
  IcpTargetMemory target;
};

/// Point-to-point ICP (Besl & McKay 1992), the paper's standard_ICP: each model point pairs
/// with its nearest data point, the closed-form rigid step (estimate_rigid) is applied, until
/// max_iterations or convergence.
///
/// @param model    template points [m] in the model frame; non-finite points are skipped
/// @param data     kd-tree over the data cloud (the cluster to register onto)
/// @param initial  T_target_source to start from (maps model points into the data frame)
/// @return  T_target_source, and at that pose: rmse over the correspondences, fitness (share
///          of finite model points with a correspondence within max_correspondence_distance).
///          Status::too_few_points (fewer than 3 model points or correspondences; the last
///          pose is kept), Status::degenerate (a collinear model: the rotation is undetermined;
///          an initial pose that is not finite; or one that moves the model so far that its
///          squared distances overflow).
/// @note    Convergence: the correspondences repeat (a fixed point: every further update
///          reproduces the pose), or the RMSE changes by less than `tolerance` (relative) while
///          no model point could move more than `motion_tolerance` in the iterations left at
///          the speed of the last two steps. So a converged result is, within motion_tolerance,
///          the pose that running on to max_iterations would reach. Point-to-point ICP creeps on
///          smooth surfaces, with the error nearly flat: the error alone would stop it early.
/// @note    Exact nearest neighbours (not approximate); O(iterations * n log m). Threads split
///          the correspondence search into fixed blocks: identical results for every count.
/// @note    Memory: the search grid over the data, the model's copy and the per-point state
///          are made per call; the overload with an IcpScratch reuses them (one per thread),
///          and the one over an IcpTarget and an IcpModel reuses a target across models.
/// @code
///   const handpose::KdTree tree(scene);
///   const auto r = handpose::icp(model, tree, {.max_correspondence_distance = 0.05});
///   if (r.ok() && r.converged) use(r.T_target_source);
/// @endcode
template <point_cloud Model, point_cloud Data>
[[nodiscard]] IcpResult icp(const Model& model, const KdTree<Data>& data,
                            const IcpParams& params = {},
                            const Eigen::Isometry3d& initial = Eigen::Isometry3d::Identity()) {
  IcpScratch scratch;
  return icp(model, data, params, initial, scratch);
}

/// icp() with its memory in `scratch`, reused from call to call (one per thread).
template <point_cloud Model, point_cloud Data>
[[nodiscard]] IcpResult icp(const Model& model, const KdTree<Data>& data, const IcpParams& params,
                            const Eigen::Isometry3d& initial, IcpScratch& scratch) {
  params.validate();
  scratch.model.assign(model);
  IcpTarget<Data> target(data, std::move(scratch.target));
  const IcpResult r = target.align(scratch.model, initial, params, scratch.workspace);
  scratch.target = std::move(target).release();
  return r;
}

/// icp() of a prepared model on a prepared target, with this thread's workspace: a target
/// built once per cluster serves every template and every frame's tracking on it.
template <point_cloud Data>
[[nodiscard]] IcpResult icp(const IcpModel& model, const IcpTarget<Data>& target,
                            const IcpParams& params, const Eigen::Isometry3d& initial,
                            IcpWorkspace& workspace) {
  params.validate();
  return target.align(model, initial, params, workspace);
}

/// RMS distance [m] from the model, moved by T (model -> data), to its nearest data points:
/// the paper's per-template error. Non-finite model points are skipped; +infinity when there
/// are no finite model points or the tree is empty.
template <point_cloud Model, point_cloud Data>
[[nodiscard]] double rmse(const Model& model, const Eigen::Isometry3d& T,
                          const KdTree<Data>& data) {
  double sum = 0.0;
  std::size_t count = 0;
  const std::size_t n = point_count(model);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = point3d(model, i);
    if (!is_finite_point(p))
      continue;
    const auto hit = data.nearest(T * p);
    if (!hit)
      return std::numeric_limits<double>::infinity();
    sum += hit->squared_distance;
    ++count;
  }
  return count > 0 ? std::sqrt(sum / static_cast<double>(count))
                   : std::numeric_limits<double>::infinity();
}

/// The paper's template probabilities p_i = (1 / RMSE_i) / sum_j (1 / RMSE_j).
/// An RMSE of +infinity (no match) gets 0; if some RMSEs are exactly 0, those share the
/// probability equally; if every RMSE is infinite, all probabilities are 0.
/// @throws std::invalid_argument for a negative or NaN RMSE
[[nodiscard]] inline std::vector<double> model_probabilities(std::span<const double> rmses) {
  std::vector<double> p(rmses.size(), 0.0);
  std::size_t zeros = 0;
  for (const double e : rmses) {
    if (!(e >= 0.0))
      throw std::invalid_argument("model_probabilities: RMSE must be >= 0");
    if (e == 0.0)
      ++zeros;
  }
  if (zeros > 0) {
    for (std::size_t i = 0; i < rmses.size(); ++i) {
      if (rmses[i] == 0.0)
        p[i] = 1.0 / static_cast<double>(zeros);
    }
    return p;
  }
  double sum = 0.0;
  for (const double e : rmses)
    sum += 1.0 / e;  // 1 / inf = 0
  if (!(sum > 0.0))
    return p;
  for (std::size_t i = 0; i < rmses.size(); ++i)
    p[i] = (1.0 / rmses[i]) / sum;
  return p;
}

}  // namespace handpose