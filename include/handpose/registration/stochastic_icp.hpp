// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <span>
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

/// One model's stochastic ICP, split into the steps a batch of models runs in parallel
/// (stochastic_icp_each): the restarts, each on its own; under screening, the rest of the kept
/// restarts; the refinement of the best. Each step writes only its own result, so the outcome
/// does not depend on which thread runs which step, nor in what order.
template <point_cloud Data>
class StochasticSearch {
 public:
  /// Validates `params`; a model or target of fewer than 3 points has no restarts to run.
  StochasticSearch(const IcpModel& full, const IcpTarget<Data>& target,
                   const StochasticIcpParams& params, const Eigen::Isometry3d* prior)
      : full_(&full), target_(&target), p_(params) {
    p_.validate();
    failed_.skipped_nonfinite = full.skipped_nonfinite;
    if (full.local.size() < 3 || target.tree().indexed_count() < 3)
      return;
    const std::size_t cap = p_.restart_model_points;
    const std::size_t stride =
        cap > 0 && full.local.size() > cap ? (full.local.size() + cap - 1) / cap : 1;
    if (stride > 1)
      coarse_ = full.every(stride);
    use_coarse_ = stride > 1;
    // Centre of the restarts: the model's centroid placed on the data's centroid (no prior)
    // or where the prior puts it; rotations are drawn about that centroid.
    R0_ = prior ? Eigen::Matrix3d(prior->linear()) : Eigen::Matrix3d(Eigen::Matrix3d::Identity());
    c0_ = prior ? Eigen::Vector3d(*prior * full.centroid) : target.data_centroid();
    results_.resize(static_cast<std::size_t>(p_.restarts));
    // Every restart first runs screen_iterations when screening keeps only some of them.
    screening_ = p_.keep_restarts > 0 && static_cast<std::size_t>(p_.keep_restarts) < restarts() &&
                 p_.screen_iterations < p_.restart_iterations;
    first_iterations_ = screening_ ? p_.screen_iterations : p_.restart_iterations;
  }

  /// Restarts to run; 0 when the search failed before any.
  [[nodiscard]] std::size_t restarts() const noexcept { return results_.size(); }

  /// Restart r from its drawn pose (the screening's first iterations only, under screening).
  void restart(std::size_t r, IcpWorkspace& ws) {
    const Eigen::Isometry3d T0 = restart_start(p_, r, R0_, c0_, full_->centroid);
    results_[r] =
        target_->align(restart_model(), T0, p_.icp_params(first_iterations_), ws, FarQueries::tree);
  }

  /// After every restart: under screening, ranks them and drops all but the keep_restarts
  /// closest to the data (decided on all of them, so the thread count cannot change it).
  /// @return how many restarts go on with resume(); 0 without screening.
  std::size_t screen() {
    if (!screening_)
      return 0;
    order_.resize(restarts());
    for (std::size_t r = 0; r < restarts(); ++r)
      order_[r] = r;
    std::stable_sort(order_.begin(), order_.end(), [&](std::size_t a, std::size_t b) {
      return restart_score(results_[a], p_.max_correspondence_distance) <
             restart_score(results_[b], p_.max_correspondence_distance);
    });
    const auto kept = static_cast<std::size_t>(p_.keep_restarts);
    for (std::size_t k = kept; k < restarts(); ++k)
      results_[order_[k]].status = Status::too_few_points;  // dropped: never selected
    return kept;
  }

  /// The k-th kept restart runs the rest of its restart_iterations.
  void resume(std::size_t k, IcpWorkspace& ws) {
    IcpResult& r = results_[order_[k]];
    if (r.status != Status::ok)
      return;
    r = target_->align(restart_model(), r.T_target_source,
                       p_.icp_params(p_.restart_iterations - first_iterations_), ws,
                       FarQueries::tree);
  }

  /// The best restart refined on every model point, its ICP's passes on num_threads.
  [[nodiscard]] IcpResult refine(int num_threads) const {
    if (restarts() == 0)
      return failed_;
    const auto [best, best_score] = best_restart(results_, p_.max_correspondence_distance);
    if (!std::isfinite(best_score)) {
      IcpResult failed = failed_;
      failed.status = results_[0].status;
      return failed;
    }
    IcpParams refine = p_.icp_params(p_.refine_iterations);
    refine.num_threads = num_threads;
    IcpWorkspace ws;
    IcpResult out =
        target_->align(*full_, results_[best].T_target_source, refine, ws, FarQueries::tree);
    out.best_restart = static_cast<int>(best);
    return out;
  }

 private:
  [[nodiscard]] const IcpModel& restart_model() const { return use_coarse_ ? coarse_ : *full_; }

  const IcpModel* full_;
  const IcpTarget<Data>* target_;
  StochasticIcpParams p_;
  IcpResult failed_;
  IcpModel coarse_;  // the restarts' subsample, when use_coarse_
  bool use_coarse_ = false;
  Eigen::Matrix3d R0_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d c0_ = Eigen::Vector3d::Zero();
  bool screening_ = false;
  int first_iterations_ = 0;
  std::vector<IcpResult> results_;
  std::vector<std::size_t> order_;  // restarts by score, under screening
};

/// Calls step(searches[i], k, workspace) for k < count(i) of every search i, as one parallel
/// loop: a worker done with one search's steps goes on with the next search's.
template <class Search, class Count, class Step>
void for_each_step(std::vector<Search>& searches, const Count& count, int num_threads,
                   const Step& step) {
  std::vector<std::size_t> first(searches.size() + 1, 0);  // search i's steps start here
  for (std::size_t i = 0; i < searches.size(); ++i)
    first[i + 1] = first[i] + count(i);
  for_each_block(first.back(), 1, num_threads, [&](std::size_t j, std::size_t, std::size_t) {
    const auto i =
        static_cast<std::size_t>(std::upper_bound(first.begin(), first.end(), j) - first.begin()) -
        1;
    IcpWorkspace ws;
    step(searches[i], j - first[i], ws);
  });
}

/// stochastic_icp() of every models[i] with params[i] on one target (around `prior` if not
/// null): every model's restarts share one parallel loop of num_threads, and so do the
/// refinements, so the threads do not wait at each model's end. results[i] is exactly what
/// stochastic_icp(*models[i], target, params[i]) returns.
template <point_cloud Data>
[[nodiscard]] std::vector<IcpResult> stochastic_icp_each(
    std::span<const IcpModel* const> models, const IcpTarget<Data>& target,
    std::span<const StochasticIcpParams> params, const Eigen::Isometry3d* prior, int num_threads) {
  if (models.size() != params.size())
    throw std::invalid_argument("stochastic_icp_each: one StochasticIcpParams per model");
  std::vector<StochasticSearch<Data>> searches;
  searches.reserve(models.size());
  for (std::size_t i = 0; i < models.size(); ++i)
    searches.emplace_back(*models[i], target, params[i], prior);
  for_each_step(
      searches, [&](std::size_t i) { return searches[i].restarts(); }, num_threads,
      [](auto& s, std::size_t r, IcpWorkspace& ws) { s.restart(r, ws); });
  std::vector<std::size_t> kept(searches.size());
  for (std::size_t i = 0; i < searches.size(); ++i)
    kept[i] = searches[i].screen();
  for_each_step(
      searches, [&](std::size_t i) { return kept[i]; }, num_threads,
      [](auto& s, std::size_t k, IcpWorkspace& ws) { s.resume(k, ws); });
  std::vector<IcpResult> out(searches.size());
  if (searches.size() == 1) {
    out[0] = searches[0].refine(num_threads);  // one model: its ICP's passes in parallel
    return out;
  }
  for_each_block(searches.size(), 1, num_threads,
                 [&](std::size_t i, std::size_t, std::size_t) { out[i] = searches[i].refine(1); });
  return out;
}

template <point_cloud Data>
IcpResult stochastic_icp_impl(const IcpModel& full, const IcpTarget<Data>& target,
                              const StochasticIcpParams& params, const Eigen::Isometry3d* prior) {
  const IcpModel* model = &full;
  return stochastic_icp_each<Data>(std::span(&model, 1), target, std::span(&params, 1), prior,
                                   params.num_threads)[0];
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
