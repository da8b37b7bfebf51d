// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
// track_kinect's estimator: the templates and matching settings the options ask for.
#pragma once

#include <exception>
#include <memory>
#include <string>

#include <handpose/matching.hpp>
#include <handpose/synth.hpp>

#include "common/synthetic.hpp"
#include "track_kinect/options.hpp"

namespace track_kinect {

/// The estimator for `o`: a synthetic sequence's templates (rendered at its hand distance) and
/// settings, or the paper's three gestures for real data; --mode, --gestures and --no-planes
/// on top. A left hand's templates are rendered of a left hand. A Failure (exit_usage) with the
/// reason when the settings are refused.
inline std::unique_ptr<handpose::HandPoseEstimator> make_estimator(const Options& o) {
  namespace ex = handpose::examples;
  const bool synthetic = o.source == "synthetic";
  hs::TemplateParams tp;
  if (synthetic)
    tp.distance = o.hand_distance;
  const std::string seq = synthetic ? o.sequence : "";
  const bool every = o.mode == "grasping" || o.mode == "auto";
  const auto templates = [&](handpose::Handedness hand) {
    tp.handedness = hand;
    return ex::template_set_for(every ? "ball" : seq, hs::make_templates(tp));  // "ball": all
  };
  handpose::EstimatorParams ep = ex::estimator_params_for(seq, o.seed, o.threads);
  if (!synthetic)
    ep.matcher.gestures = {"palm", "gun", "fist"};
  if (every) {
    ep.matcher.mode =
        o.mode == "grasping" ? handpose::MatchMode::grasping : handpose::MatchMode::automatic;
  } else if (o.mode == "gestures") {
    ep.matcher.mode = handpose::MatchMode::gestures;
  }
  if (!o.gestures.empty())
    ep.matcher.gestures = o.gestures;
  if (o.no_planes)
    ep.planes.max_planes = 0;
  try {
    auto est =
        std::make_unique<handpose::HandPoseEstimator>(templates(handpose::Handedness::right), ep);
    est->set_left_templates(templates(handpose::Handedness::left));
    return est;
  } catch (const std::exception& e) {
    die(e.what());
  }
}

}  // namespace track_kinect
