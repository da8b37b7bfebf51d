// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// The search policy: templates registered onto a cluster by tracking ICP or by the stochastic
// search, as a CandidateSet.

#include <cmath>
#include <cstdint>
#include <numbers>
#include <span>
#include <stdexcept>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <handpose/core/random.hpp>
#include <handpose/matching/clusters.hpp>
#include <handpose/matching/result.hpp>
#include <handpose/matching/scorer.hpp>
#include <handpose/registration/icp.hpp>
#include <handpose/registration/stochastic_icp.hpp>

namespace handpose {

/// The candidates of one set of templates on one cluster, and the best of them.
struct CandidateSet {
  std::vector<Candidate> fits;  ///< one per template, in the order they were run
  std::size_t best = 0;         ///< the position of the lowest score (the first of equals)

  CandidateSet() = default;
  /// Takes the fits, sets their probabilities and finds the best.
  explicit CandidateSet(std::vector<Candidate> cs) : fits(std::move(cs)) { update(); }

  [[nodiscard]] bool empty() const noexcept { return fits.empty(); }
  /// The best fit; at least one fit.
  [[nodiscard]] const Candidate& best_fit() const { return fits[best]; }

  /// Takes `other` when its best fit scores lower than this one's; returns whether it did.
  bool keep_better(CandidateSet&& other) {
    if (!(other.best_fit().score < best_fit().score))
      return false;
    *this = std::move(other);
    return true;
  }

  /// Probabilities p_i = (1/score_i) / sum_j (1/score_j) (a failed fit counts at 1e9 m) and
  /// the best, after the fits changed.
  void update() {
    std::vector<double> s;
    s.reserve(fits.size());
    for (const auto& c : fits)
      s.push_back(std::isfinite(c.score) ? c.score : failed_score);
    const auto p = model_probabilities(s);
    best = 0;
    for (std::size_t i = 0; i < fits.size(); ++i) {
      fits[i].probability = p[i];
      if (fits[i].score < fits[best].score)
        best = i;
    }
  }

  /// [m] the score a failed fit counts at in the probabilities
  static constexpr double failed_score = 1e9;
};

/// The search policy's parameters.
struct SearchParams {
  StochasticIcpParams stochastic{};  ///< the initialising search (paper: 50 x 10 + 30)
  /// The tracking ICP of a template from a pose (gestures, Algorithm 2).
  IcpParams track{.max_iterations = 30, .tolerance = 1e-4, .max_correspondence_distance = 0.05};
  /// The tracking ICP in a grasping scene (Algorithm 3), where the hand and the object hide
  /// parts of each other (and the table cuts both): pairs farther than 2 cm, and the farthest
  /// fifth of the rest, are left out, so the hidden part of a template does not drag it. It
  /// also polishes every search's fit there (the better of the two is kept).
  IcpParams contact_track{.max_iterations = 30,
                          .tolerance = 1e-4,
                          .max_correspondence_distance = 0.02,
                          .trim_fraction = 0.2};
  /// [rad] a search around a known pose (a lost track's last good one) turns the template by
  /// at most this ...
  double around_rotation = 30.0 * std::numbers::pi / 180.0;
  /// [m] ... and moves it by at most this standard deviation (or the search's, if smaller).
  double around_translation_sigma = 0.03;

  /// @throws std::invalid_argument naming the field out of its domain
  void validate() const {
    stochastic.validate();
    track.validate();
    contact_track.validate();
    if (!(around_rotation >= 0.0) || !std::isfinite(around_rotation))
      throw std::invalid_argument("SearchParams: around_rotation must be >= 0 and finite");
    if (!(around_translation_sigma >= 0.0) || !std::isfinite(around_translation_sigma))
      throw std::invalid_argument("SearchParams: around_translation_sigma must be >= 0 and finite");
  }
};

/// What one frame's searches run with besides their parameters.
struct SearchRun {
  int frame = 0;           ///< salts every search's seed
  std::uint64_t seed = 0;  ///< MatcherParams::seed
  int num_threads = 1;     ///< stochastic restarts in parallel; 0 = all cores
  /// A grasping scene: contact_track tracks, and polishes every search's fit.
  bool contact = false;
};

/// The seed of template tpl's search on frame `frame` (salt: which kind of search).
[[nodiscard]] constexpr std::uint64_t search_seed(std::uint64_t seed, int frame, std::size_t tpl,
                                                  std::uint64_t salt) noexcept {
  constexpr std::uint64_t frame_stride = 1000003u, template_stride = 7919u;  // primes
  return splitmix64(seed ^ splitmix64(static_cast<std::uint64_t>(frame) * frame_stride +
                                      tpl * template_stride + salt));
}

/// Registers templates onto the clusters of one frame (the frame's number salts the seeds).
class Searcher {
 public:
  /// `workspace`: the tracking ICP's scratch (the caller's thread's), reused run after run.
  Searcher(const SearchParams& params, SearchRun run, const TemplateScorer& scorer,
           const FrameClusters& clusters, IcpWorkspace& workspace)
      : p_(params), run_(run), scorer_(scorer), clusters_(clusters), ws_(workspace) {}

  /// Template tpl on cluster k by tracking ICP from `from`.
  [[nodiscard]] Candidate track(std::size_t tpl, int k, const Eigen::Isometry3d& from) const {
    IcpParams ip = run_.contact ? p_.contact_track : p_.track;
    ip.num_threads = 1;
    const ClusterCloud& cc = clusters_.at(k);
    return scorer_.judge(tpl, cc, cc.target->align(scorer_[tpl].model, from, ip, ws_));
  }
  /// `track` of every template of `tpls`.
  [[nodiscard]] CandidateSet track_all(std::span<const std::size_t> tpls, int k,
                                       const Eigen::Isometry3d& from) const {
    return each(tpls, [&](std::size_t t) { return track(t, k, from); });
  }
  /// `track` of the templates of `tpls` that `run(t)` names; the others are not run this
  /// frame and stand at `from` with no fit (an infinite score, probability about 0).
  template <class Pick>
  [[nodiscard]] CandidateSet track_some(std::span<const std::size_t> tpls, int k,
                                        const Eigen::Isometry3d& from, Pick&& run) const {
    return each(tpls, [&](std::size_t t) { return run(t) ? track(t, k, from) : not_run(t, from); });
  }
  /// Every template of `tpls` on cluster k by the full stochastic search (their restarts
  /// share the threads).
  [[nodiscard]] CandidateSet search_all(std::span<const std::size_t> tpls, int k) const {
    return search_each(tpls, k, nullptr);
  }
  /// Every template of `tpls` on cluster k by a stochastic search around `prior` (their
  /// restarts share the threads).
  [[nodiscard]] CandidateSet search_all_around(std::span<const std::size_t> tpls, int k,
                                               const Eigen::Isometry3d& prior) const {
    return search_each(tpls, k, &prior);
  }

  [[nodiscard]] const TemplateScorer& scorer() const noexcept { return scorer_; }
  [[nodiscard]] const FrameClusters& clusters() const noexcept { return clusters_; }

 private:
  // The stochastic search (around `prior` if not null) of every template of tpls, one batch.
  [[nodiscard]] CandidateSet search_each(std::span<const std::size_t> tpls, int k,
                                         const Eigen::Isometry3d* prior) const {
    std::vector<const IcpModel*> models;
    std::vector<StochasticIcpParams> params;
    for (const std::size_t t : tpls) {
      models.push_back(&scorer_[t].model);
      params.push_back(prior ? around_params(t) : search_params(t, 0));
    }
    const std::vector<IcpResult> rs = detail::stochastic_icp_each(
        std::span<const IcpModel* const>(models), *clusters_.at(k).target,
        std::span<const StochasticIcpParams>(params), prior, run_.num_threads);
    std::vector<Candidate> cs;
    cs.reserve(tpls.size());
    for (std::size_t i = 0; i < tpls.size(); ++i)
      cs.push_back(polished(tpls[i], k, rs[i]));
    return CandidateSet(std::move(cs));
  }

  [[nodiscard]] StochasticIcpParams around_params(std::size_t tpl) const {
    StochasticIcpParams sp = search_params(tpl, 1);
    sp.max_rotation = p_.around_rotation;
    sp.translation_sigma = std::min(sp.translation_sigma, p_.around_translation_sigma);
    return sp;
  }

  [[nodiscard]] StochasticIcpParams search_params(std::size_t tpl, std::uint64_t salt) const {
    StochasticIcpParams sp = p_.stochastic;
    sp.seed = search_seed(run_.seed, run_.frame, tpl, salt);
    sp.num_threads = run_.num_threads;
    return sp;
  }

  [[nodiscard]] Candidate not_run(std::size_t tpl, const Eigen::Isometry3d& at) const {
    Candidate c;
    c.template_name = scorer_[tpl].source->name;
    c.T_camera_model = at;
    return c;
  }

  [[nodiscard]] Candidate polished(std::size_t tpl, int k, const IcpResult& r) const {
    Candidate c = scorer_.judge(tpl, clusters_.at(k), r);
    if (run_.contact && std::isfinite(c.score)) {
      Candidate p = track(tpl, k, c.T_camera_model);
      if (p.score < c.score)
        c = std::move(p);
    }
    return c;
  }

  template <class Fit>
  [[nodiscard]] static CandidateSet each(std::span<const std::size_t> tpls, Fit&& fit) {
    std::vector<Candidate> cs;
    cs.reserve(tpls.size());
    for (const std::size_t t : tpls)
      cs.push_back(fit(t));
    return CandidateSet(std::move(cs));
  }

  const SearchParams& p_;
  SearchRun run_;
  const TemplateScorer& scorer_;
  const FrameClusters& clusters_;
  IcpWorkspace& ws_;
};

}  // namespace handpose
