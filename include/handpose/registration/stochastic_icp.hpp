// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <handpose/cloud/concept.hpp>
#include <handpose/core/random.hpp>
#include <handpose/detail/parallel.hpp>
#include <handpose/registration/icp.hpp>
#include <handpose/search/kdtree.hpp>

namespace handpose {

/// Parameters of the paper's stochastic ICP (Algorithm 1) and of what we add to it.
struct StochasticIcpParams {
  int restarts = 50;               ///< random perturbations of the model (paper: n = 50)
  int restart_iterations = 10;     ///< ICP iterations per restart (paper: 10)
  int refine_iterations = 30;      ///< ICP iterations refining the best restart (paper: 30)
  double translation_sigma = 0.1;  ///< [m] sigma of the Gaussian offset s (paper: 0.1)
  double tolerance = 1e-5;         ///< relative RMSE change that stops an ICP run (paper: 1e-5)
  std::uint64_t seed = 0;          ///< same seed + input -> same result, every thread count
  int num_threads = 1;             ///< restarts run in parallel; 0 = all cores
  /// [rad] largest rotation of a restart away from the prior; pi = uniform on SO(3) (paper).
  double max_rotation = std::numbers::pi;
  /// [m] as in IcpParams; also caps a missing correspondence's contribution to the score.
  double max_correspondence_distance = std::numeric_limits<double>::infinity();
  /// Restarts register a subsample of at most this many model points (coarse to fine); the
  /// refinement uses every point. 0 = every point everywhere (the paper exactly).
  std::size_t restart_model_points = 250;
  double motion_tolerance = 1e-5;  ///< [m] as in IcpParams
  /// Screening: all restarts run screen_iterations, and only the keep_restarts closest to the
  /// data go on to restart_iterations (hopeless ones are dropped early). 0 = keep every one,
  /// the default: screening saves time and loses a few recoveries (benchmarks/README.md).
  int keep_restarts = 0;
  int screen_iterations = 3;
  /// Accelerated ICP in restarts and refinement (see IcpParams::acceleration): point-to-point
  /// ICP creeps, and 10 + 30 plain iterations often stop short of the pose.
  bool acceleration = true;

  void validate() const {
    if (restarts < 1)
      throw std::invalid_argument("StochasticIcpParams: restarts must be >= 1");
    if (restart_iterations < 0) {
      throw std::invalid_argument("StochasticIcpParams: restart_iterations must be >= 0");
    }
    if (refine_iterations < 0) {
      throw std::invalid_argument("StochasticIcpParams: refine_iterations must be >= 0");
    }
    if (!(translation_sigma >= 0.0) || !std::isfinite(translation_sigma)) {
      throw std::invalid_argument("StochasticIcpParams: translation_sigma must be finite, >= 0");
    }
    if (!(max_rotation >= 0.0) || !std::isfinite(max_rotation)) {
      throw std::invalid_argument("StochasticIcpParams: max_rotation must be finite, >= 0");
    }
    if (num_threads < 0) {
      throw std::invalid_argument("StochasticIcpParams: num_threads must be >= 0");
    }
    if (keep_restarts < 0) {
      throw std::invalid_argument("StochasticIcpParams: keep_restarts must be >= 0");
    }
    if (screen_iterations < 1) {
      throw std::invalid_argument("StochasticIcpParams: screen_iterations must be >= 1");
    }
    // Its own names for the fields it passes on to IcpParams.
    if (!(tolerance >= 0.0) || !std::isfinite(tolerance))
      throw std::invalid_argument("StochasticIcpParams: tolerance must be >= 0 and finite");
    if (!(max_correspondence_distance > 0.0)) {
      throw std::invalid_argument("StochasticIcpParams: max_correspondence_distance must be > 0");
    }
    if (!(motion_tolerance >= 0.0) || !std::isfinite(motion_tolerance)) {
      throw std::invalid_argument("StochasticIcpParams: motion_tolerance must be >= 0 and finite");
    }
    icp_params(0).validate();
  }

  /// The ICP parameters of one run.
  [[nodiscard]] IcpParams icp_params(int iterations) const {
    IcpParams p;
    p.max_iterations = iterations;
    p.tolerance = tolerance;
    p.max_correspondence_distance = max_correspondence_distance;
    p.motion_tolerance = motion_tolerance;
    p.acceleration = acceleration;
    p.num_threads = 1;
    return p;
  }
};

namespace detail {

/// Score of a restart: RMSE where a model point without a correspondence counts as being at
/// max_correspondence_distance (plain RMSE when there is no maximum).
[[nodiscard]] inline double restart_score(const IcpResult& r, double max_d) {
  if (r.status != Status::ok)
    return std::numeric_limits<double>::infinity();
  if (!std::isfinite(max_d))
    return r.rmse;
  const double f = r.fitness;
  return std::sqrt(f * r.rmse * r.rmse + (1.0 - f) * max_d * max_d);
}

/// Restart r's initial pose: a rotation drawn within max_rotation about the model's centroid,
/// which is placed at c0 with a Gaussian offset of translation_sigma, from orientation R0.
/// One stream per restart: the draws do not depend on which thread runs it.
[[nodiscard]] inline Eigen::Isometry3d restart_start(const StochasticIcpParams& params,
                                                     std::size_t r, const Eigen::Matrix3d& R0,
                                                     const Eigen::Vector3d& c0,
                                                     const Eigen::Vector3d& centroid) {
  Rng rng(splitmix64(params.seed + r));
  const Eigen::Matrix3d Rr = rng.rotation_within(params.max_rotation);
  const double sx = rng.normal();
  const double sy = rng.normal();
  const double sz = rng.normal();
  const Eigen::Vector3d s = params.translation_sigma * Eigen::Vector3d(sx, sy, sz);
  Eigen::Isometry3d T0 = Eigen::Isometry3d::Identity();
  T0.linear() = Rr * R0;
  T0.translation() = c0 + s - T0.linear() * centroid;
  return T0;
}

/// The restart closest to the data by restart_score(), ties to the lowest index, and its score.
[[nodiscard]] inline std::pair<std::size_t, double> best_restart(
    const std::vector<IcpResult>& results, double max_d) {
  std::size_t best = 0;
  double best_score = std::numeric_limits<double>::infinity();
  for (std::size_t r = 0; r < results.size(); ++r) {
    const double score = restart_score(results[r], max_d);
    if (score < best_score) {
      best_score = score;
      best = r;
    }
  }
  return {best, best_score};
}

/// Screening (beyond the paper): of the screened restarts, only the keep_restarts with the
/// lowest scores run the rest of their restart_iterations; the others are dropped. Decided
/// after all restarts are screened, so the choice does not depend on the thread count.
template <point_cloud Data>
void finish_kept_restarts(const IcpModel& model, const IcpTarget<Data>& target,
                          const StochasticIcpParams& params, int screened_iterations,
                          std::vector<IcpResult>& results) {
  const std::size_t restarts = results.size();
  std::vector<std::size_t> order(restarts);
  for (std::size_t r = 0; r < restarts; ++r)
    order[r] = r;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return restart_score(results[a], params.max_correspondence_distance) <
           restart_score(results[b], params.max_correspondence_distance);
  });
  const auto kept = static_cast<std::size_t>(params.keep_restarts);
  for (std::size_t k = kept; k < restarts; ++k)
    results[order[k]].status = Status::too_few_points;  // dropped: never selected
  const IcpParams rest = params.icp_params(params.restart_iterations - screened_iterations);
  for_each_block(
      kept, 1, params.num_threads, [&](std::size_t first, std::size_t last, std::size_t) {
        IcpWorkspace ws;
        for (std::size_t k = first; k < last; ++k) {
          const std::size_t r = order[k];
          if (results[r].status != Status::ok)
            continue;
          results[r] = target.align(model, results[r].T_target_source, rest, ws, FarQueries::tree);
        }
      });
}

template <point_cloud Data>
IcpResult stochastic_icp_impl(const IcpModel& full, const IcpTarget<Data>& target,
                              const StochasticIcpParams& params, const Eigen::Isometry3d* prior) {
  params.validate();
  IcpResult failed;
  failed.skipped_nonfinite = full.skipped_nonfinite;
  if (full.local.size() < 3 || target.tree().indexed_count() < 3)
    return failed;

  const std::size_t cap = params.restart_model_points;
  const std::size_t stride =
      cap > 0 && full.local.size() > cap ? (full.local.size() + cap - 1) / cap : 1;
  const IcpModel coarse = stride > 1 ? full.every(stride) : IcpModel{};
  const IcpModel& restart_model = stride > 1 ? coarse : full;

  // Centre of the restarts: the model's centroid placed on the data's centroid (no prior) or
  // where the prior puts it; rotations are drawn about that centroid.
  const Eigen::Matrix3d R0 =
      prior ? Eigen::Matrix3d(prior->linear()) : Eigen::Matrix3d(Eigen::Matrix3d::Identity());
  const Eigen::Vector3d c0 =
      prior ? Eigen::Vector3d(*prior * full.centroid) : target.data_centroid();

  const auto restarts = static_cast<std::size_t>(params.restarts);
  std::vector<IcpResult> results(restarts);
  // Every restart first runs screen_iterations when screening keeps only some of them.
  const bool screening = params.keep_restarts > 0 &&
                         static_cast<std::size_t>(params.keep_restarts) < restarts &&
                         params.screen_iterations < params.restart_iterations;
  const int first_iterations = screening ? params.screen_iterations : params.restart_iterations;
  const IcpParams first_params = params.icp_params(first_iterations);
  for_each_block(
      restarts, 1, params.num_threads, [&](std::size_t first, std::size_t last, std::size_t) {
        IcpWorkspace ws;
        for (std::size_t r = first; r < last; ++r) {
          const Eigen::Isometry3d T0 = restart_start(params, r, R0, c0, full.centroid);
          results[r] = target.align(restart_model, T0, first_params, ws, FarQueries::tree);
        }
      });
  if (screening)
    finish_kept_restarts(restart_model, target, params, first_iterations, results);
  const auto [best, best_score] = best_restart(results, params.max_correspondence_distance);
  if (!std::isfinite(best_score)) {
    failed.status = results[0].status;
    return failed;
  }
  IcpParams refine = params.icp_params(params.refine_iterations);
  refine.num_threads = params.num_threads;
  IcpWorkspace ws;
  IcpResult out = target.align(full, results[best].T_target_source, refine, ws, FarQueries::tree);
  out.best_restart = static_cast<int>(best);
  return out;
}

template <point_cloud Model, point_cloud Data>
IcpResult stochastic_icp_scratch(const Model& model, const KdTree<Data>& data,
                                 const StochasticIcpParams& params, const Eigen::Isometry3d* prior,
                                 IcpScratch& scratch) {
  scratch.model.assign(model);
  IcpTarget<Data> target(data, std::move(scratch.target));
  const IcpResult r = stochastic_icp_impl(scratch.model, target, params, prior);
  scratch.target = std::move(target).release();
  return r;
}

}  // namespace detail

/// The paper's stochastic ICP (Algorithm 1): `restarts` perturbed copies of the model, each a
/// random rotation (uniform on SO(3), Arvo 1992; or within max_rotation of a prior) about the
/// model's centroid placed on the data's centroid plus a Gaussian offset s ~ N(0, sigma^2 I)
/// (one offset per restart), each run for restart_iterations of ICP; the restart closest to
/// the data (lowest RMSE) is refined by refine_iterations more.
///
/// Beyond the paper: restarts register a subsample of restart_model_points points (coarse to
/// fine; 0 turns it off), run in parallel (num_threads), and may be confined around a prior.
/// @return as icp(), with best_restart set; deterministic for a seed and every thread count.
/// @code
///   const handpose::KdTree tree(cluster);
///   const auto r = handpose::stochastic_icp(palm_template, tree, {.seed = 7, .num_threads = 2});
/// @endcode
template <point_cloud Model, point_cloud Data>
[[nodiscard]] IcpResult stochastic_icp(const Model& model, const KdTree<Data>& data,
                                       const StochasticIcpParams& params = {}) {
  const IcpTarget<Data> target(data);
  return detail::stochastic_icp_impl(IcpModel::from(model), target, params, nullptr);
}

/// Stochastic ICP around a prior pose (model -> data): restarts rotate within
/// params.max_rotation of prior.linear() about where the prior puts the model's centroid, plus
/// the Gaussian offset. This re-initialises a track that was lost near a known pose.
template <point_cloud Model, point_cloud Data>
[[nodiscard]] IcpResult stochastic_icp(const Model& model, const KdTree<Data>& data,
                                       const StochasticIcpParams& params,
                                       const Eigen::Isometry3d& prior) {
  const IcpTarget<Data> target(data);
  return detail::stochastic_icp_impl(IcpModel::from(model), target, params, &prior);
}

/// stochastic_icp() with its memory in `scratch` (the model's copy and the target's grid),
/// reused from call to call (one per thread).
template <point_cloud Model, point_cloud Data>
[[nodiscard]] IcpResult stochastic_icp(const Model& model, const KdTree<Data>& data,
                                       const StochasticIcpParams& params, IcpScratch& scratch) {
  return detail::stochastic_icp_scratch(model, data, params, nullptr, scratch);
}

/// stochastic_icp() around a prior pose, with its memory in `scratch`.
template <point_cloud Model, point_cloud Data>
[[nodiscard]] IcpResult stochastic_icp(const Model& model, const KdTree<Data>& data,
                                       const StochasticIcpParams& params,
                                       const Eigen::Isometry3d& prior, IcpScratch& scratch) {
  return detail::stochastic_icp_scratch(model, data, params, &prior, scratch);
}

/// stochastic_icp() of a prepared model on a prepared target (built once per cluster, reused
/// by every template's search and the tracking ICP on it).
template <point_cloud Data>
[[nodiscard]] IcpResult stochastic_icp(const IcpModel& model, const IcpTarget<Data>& target,
                                       const StochasticIcpParams& params = {}) {
  return detail::stochastic_icp_impl(model, target, params, nullptr);
}

/// stochastic_icp() around a prior pose, of a prepared model on a prepared target.
template <point_cloud Data>
[[nodiscard]] IcpResult stochastic_icp(const IcpModel& model, const IcpTarget<Data>& target,
                                       const StochasticIcpParams& params,
                                       const Eigen::Isometry3d& prior) {
  return detail::stochastic_icp_impl(model, target, params, &prior);
}

}  // namespace handpose
