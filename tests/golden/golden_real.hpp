// SPDX-License-Identifier: BSD-3-Clause
// Copyright (c) 2026 the handpose authors
#pragma once
// The golden trace on real sensor frames (../shared/data/real, see SOURCES.md): each frame
// through a fresh HandPoseEstimator with the paper's gestures, as track_kinect runs a sensor's
// frame. It covers what the synthetic sequences do not: no plane to remove, the fronts of a
// wide cluster, crops of a real hand. Lines as golden_line(), the frame's name for the
// sequence and 0 for the seed.
#include <functional>
#include <string>
#include <vector>

#include <common/manifest.hpp>
#include <io/depth.hpp>

#include "golden/golden_trace.hpp"

namespace handpose::test {

/// Runs every real frame of the trace from `real_dir` and hands each line to `sink`.
inline void golden_real_trace(const std::string& real_dir, const TemplateSet& all,
                              const std::function<void(std::string)>& sink) {
  TemplateSet paper;
  for (const auto& t : all.templates) {
    if (t.name == "palm" || t.name == "gun" || t.name == "fist")
      paper.add(t);
  }
  const auto run = [&](const std::string& name, const std::vector<Eigen::Vector3f>& points,
                       bool planes) {
    EstimatorParams ep = examples::estimator_params_for("", 1, golden_threads);
    if (!planes)
      ep.planes.max_planes = 0;  // no wall or table in view
    HandPoseEstimator est(paper, ep);
    sink(golden_line(name, 0, 0, est.process(points)));
  };
  // NYU: a Kinect v1 frame of a hand before the body, its background clipped at 2 m.
  io::DepthParams nyu;
  nyu.encoding = io::DepthEncoding::nyu;
  nyu.intrinsics = {588.036865, 587.075073, 320.0, 240.0};
  nyu.max_depth = 2.0;
  run("nyu_1_0000001",
      io::depth_to_cloud(io::read_png(real_dir + "/nyu_hand/depth_1_0000001.png"), nyu).points,
      false);
  // SR305: a coded-light sensor 0.5-0.6 m from the person, the hand and the body one cluster.
  io::DepthParams sr;
  sr.scale = 0.000125;
  sr.intrinsics = {476.007, 476.007, 313.683, 242.755};
  for (const int f : {30, 50, 70, 90, 110, 130, 150, 170}) {
    const std::string file = real_dir + "/sr305_gestures/20210326-230536/" + std::to_string(f);
    run("sr305_" + std::to_string(f), io::depth_to_cloud(io::read_png(file + ".png"), sr).points,
        false);
  }
  // The ASL development set: Kinect v1 crops of one person's hand (manifest.tsv).
  for (const auto& e : examples::read_manifest(real_dir + "/asl_kinect_dev/manifest.tsv"))
    run("asl_" + e.name, io::depth_to_cloud(io::read_png(e.path), e.depth).points, true);
}

}  // namespace handpose::test
