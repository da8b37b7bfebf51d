// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// What the examples share about the synthetic sequences: which templates and estimator
// settings each one is run with, and the accuracy figures against its ground truth.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <handpose/matching.hpp>
#include <handpose/synth.hpp>

#include "clock.hpp"

namespace handpose::examples {

[[nodiscard]] inline bool is_grasping(const std::string& sequence) {
  return sequence == "ball" || sequence == "bottle";
}

/// The paper's sets: palm, gun and fist for `static` and `rotate`; every gesture for
/// `gestures` (and for a sensor, `sequence` empty); objects, approach poses and interactions
/// for the grasping sequences.
[[nodiscard]] inline TemplateSet template_set_for(const std::string& sequence,
                                                  const TemplateSet& all) {
  TemplateSet set;
  for (const auto& t : all.templates) {
    if (is_grasping(sequence) || t.kind == TemplateKind::gesture)
      set.add(t);
  }
  return set;
}

[[nodiscard]] inline EstimatorParams estimator_params_for(const std::string& sequence,
                                                          std::uint64_t seed, int threads) {
  EstimatorParams ep;
  ep.clock = steady_ms;
  ep.matcher.num_threads = threads;
  ep.matcher.seed = seed;
  ep.matcher.mode = is_grasping(sequence) ? MatchMode::grasping : MatchMode::gestures;
  if (sequence == "static" || sequence == "rotate")
    ep.matcher.gestures = {"palm", "gun", "fist"};
  return ep;
}

[[nodiscard]] inline double percentile(std::vector<double> v, double q) {
  if (v.empty())
    return std::nan("");
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

[[nodiscard]] inline double angle_deg(const Eigen::Matrix3d& R) {
  return std::acos(std::clamp((R.trace() - 1.0) / 2.0, -1.0, 1.0)) * 180.0 / std::numbers::pi;
}

/// Accuracy of a run against the ground truth, frame by frame.
struct Accuracy {
  int frames = 0, correct = 0, touching = 0, interaction_chosen = 0;
  /// Frames whose true gesture finger states can name (has_gesture_rule), and those whose
  /// fitted hand read as it: the fit's gesture accuracy whichever label the track reports.
  int fit_frames = 0, fit_correct = 0;
  /// Frames with a fitted hand, and those whose handedness is the truth's.
  int handed_frames = 0, handed_right = 0;
  bool object_identified = false;
  std::vector<double> rot_deg, trans_mm, object_mm, rmse_mm;
  std::vector<double> keypoint_mm;  ///< per fitted frame, the mean of the 21 keypoints' errors

  void add(const FrameResult& res, const synth::FrameTruth& truth) {
    const bool first = frames == 0;
    ++frames;
    const Track* hand = res.track("hand");
    const std::string got = hand != nullptr ? hand->template_name : "";
    const std::string expected = truth.touching ? "hand_" + truth.object : truth.gesture;
    correct += got == expected ? 1 : 0;
    if (truth.touching) {
      ++touching;
      interaction_chosen += got == expected ? 1 : 0;
    }
    if (hand != nullptr) {
      rot_deg.push_back(
          angle_deg(truth.T_camera_hand.linear().transpose() * hand->T_camera_model.linear()));
      trans_mm.push_back(
          (hand->T_camera_model.translation() - truth.T_camera_hand.translation()).norm() * 1e3);
      rmse_mm.push_back(hand->rmse * 1e3);
    }
    add_fit(hand, truth);
    const Track* object = res.track("object");
    if (!truth.object.empty() && object != nullptr) {
      if (first)
        object_identified = object->template_name == truth.object;
      object_mm.push_back(
          (object->T_camera_model.translation() - truth.T_camera_object.translation()).norm() *
          1e3);
    }
  }
  void add_fit(const Track* hand, const synth::FrameTruth& truth) {
    const bool nameable = !truth.touching && has_gesture_rule(truth.gesture);
    fit_frames += nameable ? 1 : 0;
    if (hand == nullptr || !hand->hand)
      return;
    fit_correct += nameable && hand->hand->gesture == truth.gesture ? 1 : 0;
    ++handed_frames;
    handed_right += hand->hand->fit.handedness == truth.handedness ? 1 : 0;
    const auto want = truth.joints.keypoints();
    double sum = 0.0;
    for (std::size_t k = 0; k < want.size(); ++k)
      sum += (hand->hand->fit.keypoints[k] - want[k]).norm();
    keypoint_mm.push_back(sum / static_cast<double>(want.size()) * 1e3);
  }
  [[nodiscard]] double fit_accuracy() const {
    return fit_frames > 0 ? static_cast<double>(fit_correct) / fit_frames : std::nan("");
  }
  [[nodiscard]] double handedness_share() const {
    return handed_frames > 0 ? static_cast<double>(handed_right) / handed_frames : std::nan("");
  }
  [[nodiscard]] double gesture_accuracy() const {
    return frames > 0 ? static_cast<double>(correct) / frames : 0.0;
  }
};

}  // namespace handpose::examples
