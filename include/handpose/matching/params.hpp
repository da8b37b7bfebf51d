// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// PoseMatcher's parameters: the algorithm, the templates, and one group per part of matching.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <handpose/matching/clusters.hpp>
#include <handpose/matching/follow.hpp>
#include <handpose/matching/grasp.hpp>
#include <handpose/matching/hand_fit.hpp>
#include <handpose/matching/label_hysteresis.hpp>
#include <handpose/matching/scorer.hpp>
#include <handpose/matching/search.hpp>
#include <handpose/matching/track.hpp>

namespace handpose {

/// Which of the paper's algorithms runs.
enum class MatchMode : std::uint8_t {
  automatic,  ///< grasping when the template set holds object templates, else gestures
  gestures,   ///< Algorithm 2: static gestures
  grasping,   ///< Algorithm 3: hand and object, apart then in contact
};

/// Parameters of PoseMatcher.
struct MatcherParams {
  MatchMode mode = MatchMode::automatic;  ///< which of the paper's algorithms runs
  /// Gesture templates tried (Algorithm 2); empty = every gesture template of the set.
  std::vector<std::string> gestures;
  /// Hand templates while the hand approaches the object (Algorithm 3); those missing from
  /// the set are left out (none left: the gesture templates).
  std::vector<std::string> approach = {"approach_1", "approach_2", "approach_3"};
  std::uint64_t seed = 0;  ///< every search's seed derives from it, the frame and the template
  int num_threads = 1;     ///< stochastic restarts in parallel; 0 = all cores

  ClusterParams clusters{};  ///< which clusters can be a hand or an object (FrameClusters)
  ScoreParams scoring{};     ///< how a template's fit is scored (TemplateScorer)
  SearchParams search{};     ///< the stochastic search and the tracking ICP (Searcher)
  FollowParams follow{};     ///< how a track is followed (Follower)
  LossParams loss{};         ///< when a track is lost (LossTest)
  RecheckParams recheck{};   ///< a gesture track that fits worse than it did (recheck)
  LabelParams label{};       ///< hysteresis on the gesture label (LabelHysteresis)
  GraspParams grasp{};       ///< Algorithm 3's own (GraspTracker)
  FitStageParams fit{};      ///< the fitted hand on the hand track (HandFitStage)

  /// @throws std::invalid_argument naming the group and the field out of its domain
  void validate() const {
    if (num_threads < 0)
      throw std::invalid_argument("MatcherParams: num_threads must be >= 0");
    clusters.validate();
    scoring.validate();
    search.validate();
    follow.validate();
    loss.validate();
    recheck.validate();
    label.validate();
    grasp.validate();
    fit.validate();
  }
};

}  // namespace handpose
