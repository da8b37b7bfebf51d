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
/// on top. Exits with the reason when the settings are refused.
inline std::unique_ptr<handpose::HandPoseEstimator> make_estimator(const Options& o) {
  namespace ex = handpose::examples;
  const bool synthetic = o.source == "synthetic";
  hs::TemplateParams tp;
  if (synthetic)
    tp.distance = o.hand_distance;
  const handpose::TemplateSet all = hs::make_templates(tp);
  const std::string seq = synthetic ? o.sequence : "";
  handpose::EstimatorParams ep = ex::estimator_params_for(seq, o.seed, o.threads);
  handpose::TemplateSet set = ex::template_set_for(seq, all);
  if (!synthetic)
    ep.matcher.gestures = {"palm", "gun", "fist"};
  if (o.mode == "grasping" || o.mode == "auto") {
    set = ex::template_set_for("ball", all);  // every template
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
    return std::make_unique<handpose::HandPoseEstimator>(std::move(set), ep);
  } catch (const std::exception& e) {
    die(e.what());
  }
}

}  // namespace track_kinect
