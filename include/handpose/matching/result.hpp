// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// What matching reports for a frame: the state, the tracks and their candidates.

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>
#include <handpose/fitting/finger_states.hpp>
#include <handpose/fitting/hand_fitter.hpp>

namespace handpose {

/// What the matcher is doing (FrameResult::state).
enum class TrackState : std::uint8_t {
  empty,        ///< no usable cluster in the frame, or none a hand was found on (the fit's
                ///< FitStageParams::min_inlier_share): nothing tracked
  searching,    ///< a full stochastic search ran this frame (first frame, or after a loss)
                ///< and started the track (the searches that confirm or recheck a running
                ///< track, FollowParams::confirm_searches and the recheck, report `tracking`)
  tracking,     ///< standard ICP from the previous (predicted) pose
  interaction,  ///< the hand holds the object: one interaction template tracks both
  lost,         ///< the track was lost this frame and could not be re-initialised yet
};

[[nodiscard]] inline const char* state_name(TrackState s) noexcept {
  switch (s) {
    case TrackState::searching:
      return "searching";
    case TrackState::tracking:
      return "tracking";
    case TrackState::interaction:
      return "interaction";
    case TrackState::lost:
      return "lost";
    case TrackState::empty:
      break;
  }
  return "empty";
}

/// One candidate template's fit in a frame.
struct Candidate {
  std::string template_name;
  double rmse = std::numeric_limits<double>::infinity();   ///< [m] template -> data (paper)
  double score = std::numeric_limits<double>::infinity();  ///< [m] what decides (MatchScore)
  double probability = 0.0;  ///< p_i = (1/score_i) / sum_j (1/score_j) (the paper's form)
  double fitness = 0.0;      ///< share of template points with a correspondence, in [0, 1]
  Eigen::Isometry3d T_camera_model = Eigen::Isometry3d::Identity();
};

/// The hand track's fitted hand (HandFitStage).
struct FittedHand {
  /// The fit: joint angles, the rigid pose and scale, handedness, residuals, and the 21
  /// keypoints [m] in the camera frame.
  HandFit fit;
  FingerStates fingers;  ///< what each finger does in the fitted pose
  /// The gesture the finger states read as among the matcher's gestures, after the
  /// hysteresis (FitStageParams::label_frames); "other" when none fits.
  std::string gesture;
};

/// A tracked thing: the hand, or the object.
struct Track {
  std::string role;  ///< "hand" or "object"
  /// What names it: by default (LabelSource::fitted) a gesture track's fitted gesture where
  /// the fit succeeded and the finger states can name every gesture matched, else the chosen
  /// template (matched_template).
  std::string template_name;
  std::string matched_template;  ///< the chosen template, whichever label is reported
  Eigen::Isometry3d T_camera_model = Eigen::Isometry3d::Identity();
  double rmse = std::numeric_limits<double>::infinity();   ///< [m] the chosen template's
  double score = std::numeric_limits<double>::infinity();  ///< [m] the chosen template's
  double fitness = 0.0;                                    ///< the chosen template's
  /// Every template of the track's set; one not run this frame (a tracked fitted hand,
  /// FitStageParams::templates_by_fit) has no fit: an infinite score, probability about 0.
  std::vector<Candidate> candidates;
  int cluster = -1;                ///< the cluster (Clustering id) it was matched to
  std::optional<FittedHand> hand;  ///< the fitted hand (the hand track, when fitted)
};

/// Per-stage times of a frame [ms], by EstimatorParams::clock (0 without one).
struct StageTimings {
  double planes = 0.0, clusters = 0.0, matching = 0.0, total = 0.0;
};

/// The result of a frame.
struct FrameResult {
  int frame = 0;  ///< frames since the matcher started (or was reset)
  TrackState state = TrackState::empty;
  std::vector<Track> tracks;      ///< empty when nothing is tracked
  std::size_t cluster_count = 0;  ///< clusters that could be a hand or an object
  StageTimings timings_ms;
  /// The track of a role, or nullptr.
  [[nodiscard]] const Track* track(std::string_view role) const {
    for (const auto& t : tracks) {
      if (t.role == role)
        return &t;
    }
    return nullptr;
  }
};

}  // namespace handpose
